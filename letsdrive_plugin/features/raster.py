"""History images: the networks' inputs H = (H_e, H_c) and I (paper §IV-B) as 9 x 32 x 32 images.

Channel layout (the authors' RSS code, ``authors-code-facts.md`` §3.1), for a world-fixed
40 m x 40 m window (the map square; row 0 at the top, +y up in the world):

==========  ==========================================================================
0 .. 3      pedestrians at t, t-1, t-2, t-3 (one pixel each at the fine resolution),
            normalised to max 1, merged by pixel-wise max with the static map
            (buildings = 1)
4           the intended path still ahead of the car (the Hybrid A* path from the car's
            nearest path point on), normalised to max 1
5 .. 8      the car's footprint outline (rear -0.8 m, front +3.6 m, +-0.95 m) at t .. t-3,
            each normalised to max 1
==========  ==========================================================================

Frames are ``frame_dt`` apart (a decision step, 0.3 s).  A history shorter than four frames
repeats its oldest frame.

``HistoryLayout.anchor`` says what holds the window still.  ``"world"`` is the RSS paper's: the
map square, world-fixed.  ``"ego"`` is the authors' later code's: the car's pose at t, its heading
up (:meth:`HistoryLayout.ego`: 30 m ahead, 10 m behind); the pictures then do not depend on where
a junction lies or which way its roads run, only on what the car meets, so a net can carry what
it learned to junctions it never saw and to networks larger than 40 m.  Every point is mapped
into the window's frame on the way to its pixel, so one drawing code serves both; the static map
(drawn once per map, world-fixed, at the output resolution) is resampled into each ego window
bilinearly.

What the paper builds — draw at 1024 x 1024 (0.039 m/px), then five Gaussian pyramid-down
halvings — is :meth:`HistoryRaster.reference` (OpenCV).  :meth:`HistoryRaster.image` gives the
same numbers without the 1024-pixel image: a pyramid-down is linear, so five of them are one
32 x 1024 matrix ``A`` and a fine pixel (r, c) adds ``A[:, r] A[:, c]^T``, whose columns have at
most 4 non-zeros each.  Drawing is then a few thousand 4 x 4 updates: points for pedestrians,
8-connected lines (OpenCV's ``LINE_8`` rule, pixel for pixel) for the path and the outlines.
The results equal the reference to float rounding (~1e-7), except where a line crosses
itself (OpenCV sets such a pixel once, we add it twice) or leaves the window (OpenCV clips the
segment first, which can shift its last pixels; up to 5% of that channel's maximum, at the
border only).

One function serves the simulator's tracked history and a search node's history (from its
ancestors, batched by :meth:`HistoryRaster.images`), so the networks see the same pictures in
training and in the tree.
"""
from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, fields
from typing import NamedTuple

import cv2
import numpy as np
from numba import njit

from sumo_scenarios import Scenario

from ..physics.vehicle import VehicleParams

PED_CHANNELS, PATH_CHANNEL, CAR_CHANNELS = (0, 1, 2, 3), 4, (5, 6, 7, 8)
_BINOMIAL = np.array([1.0, 4.0, 6.0, 4.0, 1.0]) / 16.0
ANCHORS = ("world", "ego")


@dataclass(frozen=True)
class HistoryLayout:
    """frames: history length.  size: output pixels per side.  levels: pyramid halvings
    (fine resolution = size * 2**levels).  extent: m per side of the window, centred on
    ``centre`` (m).  frame_dt: s between frames.  anchor: ``"world"`` (``centre`` in world
    coordinates) or ``"ego"`` (``centre`` in the car's frame at t: m to its right, m ahead)."""

    frames: int = 4
    size: int = 32
    levels: int = 5
    extent: float = 40.0
    centre: tuple[float, float] = (0.0, 0.0)
    frame_dt: float = 0.3
    anchor: str = "world"

    def __post_init__(self):
        if self.frames < 1 or self.size < 1 or self.levels < 0 or self.extent <= 0:
            raise ValueError("HistoryLayout: frames, size >= 1, levels >= 0, extent > 0")
        if self.anchor not in ANCHORS:
            raise ValueError(f"HistoryLayout: anchor {self.anchor!r}, expected one of {', '.join(ANCHORS)}")

    @classmethod
    def ego(cls, **fields) -> "HistoryLayout":
        """The car-anchored window: the car 10 m above the bottom edge, 30 m of road ahead."""
        return cls(**{"anchor": "ego", "centre": (0.0, 10.0), **fields})

    @classmethod
    def from_record(cls, record: dict) -> "HistoryLayout":
        """The layout a manifest recorded (lists back to tuples, derived entries such as
        ``channels`` ignored, a record older than ``anchor`` read as world-anchored)."""
        names = {f.name for f in fields(cls)}
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in record.items() if k in names})

    @property
    def fine(self) -> int:
        return self.size << self.levels

    @property
    def channels(self) -> int:
        return 2 * self.frames + 1

    def channel_names(self) -> list[str]:
        lag = ["t"] + [f"t-{k}" for k in range(1, self.frames)]
        return [f"peds+map@{s}" for s in lag] + ["path"] + [f"car@{s}" for s in lag]

    @property
    def frame(self) -> np.ndarray:
        """(x0, y1, 1/res): the window's left edge and top edge (m) and fine pixels per m."""
        return np.array([self.centre[0] - self.extent / 2, self.centre[1] + self.extent / 2, self.fine / self.extent])

    def to_fine(self, xy: np.ndarray) -> np.ndarray:
        """Integer fine-pixel (row, col) of world points (..., 2) m; -1 for non-finite points."""
        x0, y1, inv = self.frame
        xy = np.asarray(xy, np.float64)
        with np.errstate(invalid="ignore"):
            rc = np.stack(((y1 - xy[..., 1]) * inv, (xy[..., 0] - x0) * inv), -1)
            return np.where(np.isfinite(rc), np.floor(rc), -1).astype(np.int64)


def pyramid_operator(fine: int, levels: int) -> np.ndarray:
    """The (fine >> levels, fine) matrix of ``levels`` OpenCV pyrDown calls (5-tap binomial,
    reflect-101 border, keep even samples)."""
    op = np.eye(fine)
    n = fine
    for _ in range(levels):
        m = np.zeros((n // 2, n))
        for i in range(n // 2):
            for k, w in zip(range(-2, 3), _BINOMIAL):
                j = 2 * i + k
                j = -j if j < 0 else (2 * n - 2 - j if j >= n else j)
                m[i, j] += w
        op = m @ op
        n //= 2
    return op


BAND = 4  # non-zeros per column of the pyramid matrix, for any size and number of levels


class PyramidOperator(NamedTuple):
    """The pyramid matrix A, compactly: column p of A is ``w[p]`` (BAND,) placed at rows
    ``start[p] .. start[p] + BAND - 1``."""

    start: np.ndarray
    w: np.ndarray


def compact_operator(op: np.ndarray) -> PyramidOperator:
    nz = op > 0
    first = nz.argmax(0)
    last = op.shape[0] - 1 - nz[::-1].argmax(0)
    if int((last - first).max()) + 1 > BAND or op.shape[0] < BAND:
        raise ValueError(f"pyramid bands wider than {BAND} or fewer than {BAND} output pixels")
    start = np.minimum(first, op.shape[0] - BAND)
    w = np.stack([op[start + k, np.arange(op.shape[1])] for k in range(BAND)], 1)
    return PyramidOperator(start.astype(np.int64), w)


@njit(cache=True, inline="always")
def _pixel(x, y, frame):
    """Fine (row, col) of world (x, y); (-1, -1) for absent (non-finite) points.
    frame = (x0, y1, 1/res, ox, oy, cos, sin): the window's left and top edges and fine pixels
    per m in its own frame (:attr:`HistoryLayout.frame`), which is the world's turned by
    (cos, sin) about (ox, oy) (:meth:`HistoryRaster.frames`)."""
    if not (math.isfinite(x) and math.isfinite(y)):
        return -1, -1
    dx, dy = x - frame[3], y - frame[4]
    u, v = frame[5] * dx - frame[6] * dy, frame[6] * dx + frame[5] * dy
    return int(math.floor((frame[1] - v) * frame[2])), int(math.floor((u - frame[0]) * frame[2]))


@njit(cache=True, inline="always")
def _accumulate(acc, w, r, c):
    """acc += outer(w[r], w[c]), unrolled so that the local ``acc`` stays in registers (3x
    faster than a loop)."""
    u0, u1, u2, u3 = w[r, 0], w[r, 1], w[r, 2], w[r, 3]
    v0, v1, v2, v3 = w[c, 0], w[c, 1], w[c, 2], w[c, 3]
    acc[0] += u0 * v0; acc[1] += u0 * v1; acc[2] += u0 * v2; acc[3] += u0 * v3  # noqa: E702
    acc[4] += u1 * v0; acc[5] += u1 * v1; acc[6] += u1 * v2; acc[7] += u1 * v3  # noqa: E702
    acc[8] += u2 * v0; acc[9] += u2 * v1; acc[10] += u2 * v2; acc[11] += u2 * v3  # noqa: E702
    acc[12] += u3 * v0; acc[13] += u3 * v1; acc[14] += u3 * v2; acc[15] += u3 * v3  # noqa: E702


@njit(cache=True, inline="always")
def _flush(img, acc, br, bc):
    for a in range(BAND):
        for b in range(BAND):
            img[br + a, bc + b] += acc[BAND * a + b]
            acc[BAND * a + b] = 0.0


@njit(cache=True)
def _stamp(img, px, n, start, w):
    """img += sum of A[:, r] A[:, c]^T over the fine pixels px[:n] = (r, c) inside the image.
    Consecutive pixels whose bands start at the same output cell are summed first and
    written once."""
    fine = start.shape[0]
    acc = np.zeros(BAND * BAND)
    br, bc = 0, 0
    for i in range(n):
        r, c = px[i, 0], px[i, 1]
        if r < 0 or c < 0 or r >= fine or c >= fine:
            continue
        if start[r] != br or start[c] != bc:
            _flush(img, acc, br, bc)
            br, bc = start[r], start[c]
        _accumulate(acc, w, r, c)
    _flush(img, acc, br, bc)


@njit(cache=True)
def _line(r0, c0, r1, c1, skip_first, skip_last, px, n):
    """Append OpenCV's LINE_8 pixels of (r0, c0)-(r1, c1) (drawn left to right) to px from
    row n; skipped end points belong to a neighbouring segment.  Returns the new n."""
    if c1 < c0:
        r0, c0, r1, c1 = r1, c1, r0, c0
        skip_first, skip_last = skip_last, skip_first
    dx, dy = c1 - c0, r1 - r0
    sy = 1 if dy >= 0 else -1
    dy = abs(dy)
    steep = dy > dx
    major, minor = (dy, dx) if steep else (dx, dy)
    err = major - 2 * minor
    r, c = r0, c0
    for k in range(major + 1):
        if not ((k == 0 and skip_first) or (k == major and skip_last)):
            px[n, 0], px[n, 1] = r, c
            n += 1
        step_minor = err < 0
        err += -2 * minor + (2 * major if step_minor else 0)
        if steep:
            r += sy
            if step_minor:
                c += 1
        else:
            c += 1
            if step_minor:
                r += sy
    return n


@njit(cache=True)
def _polyline(img, xy, closed, frame, start, w):
    """Draw the segments through world points ``xy`` (M, >=2); shared vertices once."""
    m = xy.shape[0]
    ends = np.empty((m, 2), np.int64)
    for i in range(m):
        ends[i, 0], ends[i, 1] = _pixel(xy[i, 0], xy[i, 1], frame)
    n_seg = m if closed else m - 1
    total = 1
    for i in range(n_seg):
        j = (i + 1) % m
        total += max(abs(ends[j, 0] - ends[i, 0]), abs(ends[j, 1] - ends[i, 1])) + 1
    px = np.empty((total, 2), np.int64)
    n = int(0)  # int(), bool() below: no literal specialisations (see physics.compiled)
    for i in range(n_seg):
        a, b = ends[i], ends[(i + 1) % m]
        if a[0] == b[0] and a[1] == b[1]:
            continue
        n = _line(a[0], a[1], b[0], b[1], n > 0, closed and i == n_seg - 1, px, n)
    if n == 0 and m > 0:
        px[0] = ends[0]
        n = 1
    _stamp(img, px, n, start, w)


@njit(cache=True)
def _normalise(img):
    top = img.max()
    if top > 0:
        img /= top


@njit(cache=True)
def _outline(x, y, yaw, corners):
    c, s = math.cos(yaw), math.sin(yaw)
    out = np.empty((corners.shape[0], 2))
    for k in range(corners.shape[0]):
        out[k, 0] = x + corners[k, 0] * c - corners[k, 1] * s
        out[k, 1] = y + corners[k, 0] * s + corners[k, 1] * c
    return out


@njit(cache=True)
def _rasterise(out, static, car_hist, ped_hist, path, corners, frame, start, w):
    """out (2T+1, S, S); car_hist (T, >=3); ped_hist (T, N, 2); path (P, >=2) world m."""
    t_len = car_hist.shape[0]
    out[:] = 0.0
    for t in range(t_len):
        peds = out[t]
        px = np.empty((ped_hist.shape[1], 2), np.int64)
        for j in range(ped_hist.shape[1]):
            px[j, 0], px[j, 1] = _pixel(ped_hist[t, j, 0], ped_hist[t, j, 1], frame)
        _stamp(peds, px, ped_hist.shape[1], start, w)
        _normalise(peds)
        for i in range(peds.shape[0]):
            for k in range(peds.shape[1]):
                peds[i, k] = max(peds[i, k], static[i, k])
        car = out[t_len + 1 + t]
        _polyline(car, _outline(car_hist[t, 0], car_hist[t, 1], car_hist[t, 2], corners), bool(True), frame, start, w)
        _normalise(car)
    if path.shape[0] > 0:
        _polyline(out[t_len], path, bool(False), frame, start, w)
        _normalise(out[t_len])


@njit(cache=True)
def _rasterise_batch(out, statics, car_hist, ped_hist, path, path_start, corners, frames, start, w):
    """statics (B or 1, S, S); frames (B, 7) as :func:`_pixel` takes them."""
    for b in range(out.shape[0]):
        _rasterise(out[b], statics[min(b, statics.shape[0] - 1)], car_hist[b], ped_hist[b], path[path_start[b]:],
                   corners, frames[b], start, w)


@njit(cache=True)
def _resample(out, world, world_frame, frames, window):
    """out (B, S, S): the world-fixed static image ``world`` (``world_frame`` = (x0, y1, 1/res,
    o): pixel (r, c) stands for the point (c + o, r + o) pixels from the top-left corner) read
    bilinearly at the points that each window's pixels stand for (``window`` = (x0, y1, res,
    o) in the window's frame, placed by ``frames`` (B, 7)); 0 outside.  A pyramid's output
    pixel stands for the point 0.5 / 2**levels of a pixel in from its corner (pyrDown keeps
    the even samples), not for its centre."""
    n_r, n_c = world.shape
    for b in range(out.shape[0]):
        ox, oy, c, s = frames[b, 3], frames[b, 4], frames[b, 5], frames[b, 6]
        for i in range(out.shape[1]):
            v = window[1] - (i + window[3]) * window[2]
            for j in range(out.shape[2]):
                u = window[0] + (j + window[3]) * window[2]
                x, y = ox + c * u + s * v, oy - s * u + c * v
                r = (world_frame[1] - y) * world_frame[2] - world_frame[3]
                q = (x - world_frame[0]) * world_frame[2] - world_frame[3]
                r0, q0 = int(math.floor(r)), int(math.floor(q))
                fr, fq = r - r0, q - q0
                acc = 0.0
                for a, wr in ((r0, 1.0 - fr), (r0 + 1, fr)):
                    if 0 <= a < n_r:
                        for e, wq in ((q0, 1.0 - fq), (q0 + 1, fq)):
                            if 0 <= e < n_c:
                                acc += wr * wq * world[a, e]
                out[b, i, j] = acc


class HistoryRaster:
    """History images on one map (the static channel is drawn once, here)."""

    def __init__(self, scenario: Scenario, layout: HistoryLayout = HistoryLayout(),
                 vehicle: VehicleParams = VehicleParams()):
        self.layout, self.vehicle = layout, vehicle
        self.op = compact_operator(pyramid_operator(layout.fine, layout.levels))
        self._frame = np.concatenate((layout.frame, (0.0, 0.0, 1.0, 0.0)))  # the world's own frame
        if layout.anchor == "world":
            self.static = self._static(scenario, layout)
        else:
            self._world = self._world_static(scenario)
        self._corners = np.array([[vehicle.front, vehicle.half_width], [-vehicle.rear, vehicle.half_width],
                                  [-vehicle.rear, -vehicle.half_width], [vehicle.front, -vehicle.half_width]])

    def _static(self, scenario: Scenario, layout: HistoryLayout) -> np.ndarray:
        """The buildings of a world-fixed window: filled at the fine resolution, pyramided,
        normalised to max 1."""
        fine = np.zeros((layout.fine, layout.fine), np.float32)
        for b in scenario.buildings:
            cv2.fillPoly(fine, [self._cv_points(np.asarray(b.exterior.coords)[:, :2], layout)], 1.0)
        static = self._pyramid(fine, layout.levels)
        return static / static.max() if static.max() > 0 else static

    def _world_static(self, scenario: Scenario) -> tuple[np.ndarray, np.ndarray]:
        """The buildings over their whole extent at the output resolution (drawn at 8x and
        pyramided, so a large network stays a few MB), for ego windows to resample, and that
        image's frame (x0, y1, 1/res)."""
        res = self.layout.extent / self.layout.size
        if not scenario.buildings:
            return np.zeros((1, 1)), np.array([0.0, 0.0, 1.0 / res, 0.5])
        x0, y0, x1, y1 = np.array([b.bounds for b in scenario.buildings]).T
        x0, y0, x1, y1 = x0.min() - 4 * res, y0.min() - 4 * res, x1.max() + 4 * res, y1.max() + 4 * res
        levels = min(3, self.layout.levels)
        side = int(np.ceil(max(x1 - x0, y1 - y0) / res)) << levels
        world = HistoryLayout(size=side >> levels, levels=levels, extent=side * res / (1 << levels),
                              centre=(x0 + side * res / (2 << levels), y1 - side * res / (2 << levels)))
        return self._static(scenario, world), np.append(world.frame / (1.0, 1.0, 1 << levels), 0.5 / (1 << levels))

    def _pyramid(self, img: np.ndarray, levels: int) -> np.ndarray:
        for _ in range(levels):
            img = cv2.pyrDown(img)
        return img

    def _cv_points(self, xy: np.ndarray, layout: HistoryLayout | None = None) -> np.ndarray:
        rc = (layout or self.layout).to_fine(xy)
        return np.ascontiguousarray(rc[..., ::-1]).astype(np.int32)

    def frames(self, car_hist: np.ndarray) -> np.ndarray:
        """(B, 7) window frames of histories (B, T, >=3), as :func:`_pixel` takes them: the
        world's own for a world-anchored layout; for an ego-anchored one the world turned by
        pi/2 - yaw about the car at t, so that its heading points up."""
        frames = np.tile(self._frame, (len(car_hist), 1))
        if self.layout.anchor == "ego":
            turn = np.pi / 2 - car_hist[:, 0, 2]
            frames[:, 3:5] = car_hist[:, 0, :2]
            frames[:, 5], frames[:, 6] = np.cos(turn), np.sin(turn)
        return frames

    def statics(self, frames: np.ndarray) -> np.ndarray:
        """(B or 1, S, S) static channels of the windows ``frames`` (B, 7)."""
        if self.layout.anchor == "world":
            return self.static[None]
        layout = self.layout
        x0, y1, _ = layout.frame
        out = np.empty((len(frames), layout.size, layout.size), np.float32)
        window = np.array([x0, y1, layout.extent / layout.size, 0.5 / (1 << layout.levels)])
        _resample(out, *self._world, frames, window)
        return out

    def outline(self, car: np.ndarray) -> np.ndarray:
        """World corners (..., 4, 2) of the car footprint for poses (..., >=3) (rear axle x, y, yaw)."""
        car = np.asarray(car, np.float64)
        c, s = np.cos(car[..., 2])[..., None], np.sin(car[..., 2])[..., None]
        lon, lat = self._corners[:, 0], self._corners[:, 1]
        return np.stack((car[..., 0:1] + lon * c - lat * s, car[..., 1:2] + lon * s + lat * c), -1)

    def image(self, car_hist: np.ndarray, ped_hist: np.ndarray, path: np.ndarray,
              out: np.ndarray | None = None) -> np.ndarray:
        """(2T+1, S, S) float32 in [0, 1].  car_hist (T, >=3) rear-axle x, y (m), yaw (rad),
        newest first; ped_hist (T, N, 2) m, newest first (non-finite = absent); path (P, >=2) m,
        the path still ahead."""
        layout = self.layout
        out = np.empty((layout.channels, layout.size, layout.size), np.float32) if out is None else out
        # A batch of one: numba then compiles the drawing for one set of argument types only.
        self._draw(out[None], np.asarray(car_hist, np.float64)[None], np.asarray(ped_hist, np.float64)[None], path,
                   np.zeros(1, np.int64))
        return out

    def images(self, car_hist: np.ndarray, ped_hist: np.ndarray, path: np.ndarray,
               path_start: np.ndarray) -> np.ndarray:
        """A batch (B, 2T+1, S, S): car_hist (B, T, >=3), ped_hist (B, T, N, 2), one path
        (P, >=2) shared by the batch and each image's first path point ``path_start`` (B,)."""
        layout = self.layout
        out = np.empty((len(car_hist), layout.channels, layout.size, layout.size), np.float32)
        self._draw(out, car_hist, ped_hist, path, path_start)
        return out

    def _draw(self, out: np.ndarray, car_hist: np.ndarray, ped_hist: np.ndarray, path: np.ndarray,
              path_start: np.ndarray) -> None:
        car_hist = np.ascontiguousarray(car_hist, np.float64)
        frames = self.frames(car_hist)
        _rasterise_batch(out, self.statics(frames), car_hist, np.ascontiguousarray(ped_hist, np.float64),
                         np.ascontiguousarray(path, np.float64), np.asarray(path_start, np.int64), self._corners,
                         frames, *self.op)

    def reference(self, car_hist: np.ndarray, ped_hist: np.ndarray, path: np.ndarray) -> np.ndarray:
        """The paper's construction, slowly: draw each channel at the fine resolution with
        OpenCV, pyrDown ``levels`` times, normalise, merge the static map (world-anchored
        layouts)."""
        layout = self.layout
        if layout.anchor != "world":
            raise ValueError("HistoryRaster.reference draws world-anchored layouts only")
        out = np.zeros((layout.channels, layout.size, layout.size), np.float32)

        def down(fine):
            img = self._pyramid(fine, layout.levels)
            return img / img.max() if img.max() > 0 else img

        t_len = len(car_hist)
        for t in range(t_len):
            fine = np.zeros((layout.fine, layout.fine), np.float32)
            for r, c in layout.to_fine(ped_hist[t]):
                if 0 <= r < layout.fine and 0 <= c < layout.fine:
                    fine[r, c] = 1.0
            out[t] = np.maximum(down(fine), self.static)
            fine = np.zeros((layout.fine, layout.fine), np.float32)
            cv2.polylines(fine, [self._cv_points(self.outline(car_hist[t]))], True, 1.0, 1, cv2.LINE_8)
            out[t_len + 1 + t] = down(fine)
        fine = np.zeros((layout.fine, layout.fine), np.float32)
        if len(path):
            cv2.polylines(fine, [self._cv_points(np.asarray(path)[:, :2])], False, 1.0, 1, cv2.LINE_8)
        out[t_len] = down(fine)
        return out


class History:
    """The tracked history of a drive: the newest ``frames`` snapshots of the car pose and the
    pedestrian positions, taken once per decision."""

    def __init__(self, frames: int = 4):
        self.length = frames
        self.cars: deque = deque(maxlen=frames)
        self.peds: deque = deque(maxlen=frames)

    def push(self, car: np.ndarray, ped_pos: np.ndarray) -> None:
        self.cars.append(np.array(car[:3], np.float64))
        self.peds.append(np.array(ped_pos, np.float64))

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """(T, 3) car poses and (T, N, 2) pedestrians, newest first (:func:`history_window`)."""
        if not self.cars:
            raise ValueError("History.arrays() before the first push()")
        return history_window(np.stack(self.cars), np.stack(self.peds), len(self.cars) - 1, self.length)


def history_window(cars: np.ndarray, peds: np.ndarray, k: int, frames: int) -> tuple[np.ndarray, np.ndarray]:
    """The history at step ``k`` of a recorded sequence (cars (K, >=3), peds (K, N, 2),
    oldest first): steps k, k-1, ..., newest first, step 0 repeated before the start."""
    idx = np.maximum(k - np.arange(frames), 0)
    return np.asarray(cars)[idx, :3], np.asarray(peds)[idx]
