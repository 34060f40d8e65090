"""Top-down animation of a recorded drive (GIF through Pillow, MP4 through OpenCV)."""
from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
from PIL import Image

from sumo_scenarios import Scenario, UserError
from sumo_scenarios.errors import check_writable
from sumo_scenarios.render import Canvas, draw_map

from ..physics.vehicle import VehicleParams
from .drive import DriveResult, Frame

CAR = (40, 160, 40)
CAR_HIT = (30, 30, 230)
PATH = (60, 200, 60)
STOPPED = (120, 120, 120)
ACCELERATING, HOLDING, BRAKING = (40, 170, 40), (110, 110, 110), (40, 40, 220)


def _goal_colours(n: int) -> np.ndarray:
    hues = np.linspace(0, 150, n, endpoint=False).astype(np.uint8)
    hsv = np.stack([hues, np.full(n, 200, np.uint8), np.full(n, 220, np.uint8)], 1)[None]
    return cv2.cvtColor(hsv, cv2.COLOR_HSV2BGR)[0]


class TopDownView:
    """Draws the world from above: map, pedestrians coloured by hidden goal (grey = stop) with
    a faint line to it, the car's footprint (red while colliding), its trail and its goal; with
    a planner's belief, a ring round each pedestrian in the colour of the goal it believes most
    likely, the wider the surer; the executed command as an arrow from the front bumper along
    the front wheels (green: accelerating, grey: holding, red: braking) and in the caption."""

    def __init__(self, scenario: Scenario, vehicle: VehicleParams = VehicleParams(), px_per_m: float = 10.0,
                 ped_radius: float = 0.25):
        self.scenario, self.ped_radius = scenario, ped_radius
        self.canvas = Canvas(scenario, px_per_m)
        self.base = draw_map(scenario, self.canvas, annotate=False)
        self.colours = [tuple(int(v) for v in c) for c in _goal_colours(len(scenario.ped_goals))]
        self.front = vehicle.front
        self.corners = np.array([[vehicle.front, vehicle.half_width], [-vehicle.rear, vehicle.half_width],
                                 [-vehicle.rear, -vehicle.half_width], [vehicle.front, -vehicle.half_width]])

    def draw(self, frame: Frame, goal: np.ndarray, trail: list | np.ndarray, caption: str = "") -> np.ndarray:
        """An RGB image (H, W, 3) uint8 of ``frame``; ``trail`` (T, 2) m: the car's path so far."""
        canvas, sc, img = self.canvas, self.scenario, self.base.copy()
        for g, c in zip(sc.ped_goals, self.colours):
            canvas.circle(img, g, 0.4, c)
        canvas.circle(img, goal, 2.0, CAR, thickness=2)
        if len(trail) > 1:
            pts = np.round(canvas.px(np.asarray(trail))).astype(np.int32)
            cv2.polylines(img, [pts], False, PATH, 2, cv2.LINE_AA)
        for p, it in zip(frame.ped_pos, frame.intention):
            if not np.all(np.isfinite(p)):
                continue
            walking = it < len(self.colours)
            if walking:
                a, b = canvas.px(p), canvas.px(sc.ped_goals[it])
                cv2.line(img, tuple(int(v) for v in a), tuple(int(v) for v in b), (215, 215, 215), 1, cv2.LINE_AA)
            canvas.circle(img, p, self.ped_radius, self.colours[it] if walking else STOPPED)
        if frame.believed is not None:
            goals, probs = frame.believed
            for p, g, pr in zip(frame.ped_pos, goals, probs):
                if np.all(np.isfinite(p)):
                    colour = self.colours[g] if g < len(self.colours) else STOPPED
                    canvas.circle(img, p, self.ped_radius + 0.15 + 0.6 * float(pr), colour, thickness=1)
        x, y, yaw, v = frame.car
        rot = np.array([[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]])
        canvas.poly(img, self.corners @ rot.T + (x, y), CAR_HIT if frame.colliding else CAR)
        text = f"{caption}  t={frame.t:5.1f}s v={v:.2f}m/s"
        if frame.command is not None:
            steer, accel = frame.command
            colour = ACCELERATING if accel > 0.05 else (BRAKING if accel < -0.05 else HOLDING)
            front = np.array([x, y]) + self.front * np.array([math.cos(yaw), math.sin(yaw)])
            tip = front + 2.0 * np.array([math.cos(yaw + steer), math.sin(yaw + steer)])
            a, b = (tuple(int(round(c)) for c in canvas.px(q)) for q in (front, tip))
            cv2.arrowedLine(img, a, b, colour, 2, cv2.LINE_AA, tipLength=0.35)
            text += f" steer={math.degrees(steer):+4.0f}deg a={accel:+.1f}"
        cv2.putText(img, text, (6, 16), cv2.FONT_HERSHEY_SIMPLEX, 0.42, (0, 0, 0), 1, cv2.LINE_AA)
        return cv2.cvtColor(img, cv2.COLOR_BGR2RGB)


def animation_frames(scenario: Scenario, frames: list[Frame], goal_arm: int, caption: str,
                     vehicle: VehicleParams = VehicleParams(), px_per_m: float = 10.0, every: int = 2) -> list[np.ndarray]:
    """RGB images of recorded ``frames``, every ``every``-th step and the last."""
    if not frames:
        raise UserError("this drive was not recorded; run it with record=True")
    view = TopDownView(scenario, vehicle, px_per_m)
    goal = scenario.ego_goals[goal_arm]
    trail, out = [], []
    for k, f in enumerate(frames):
        trail.append(f.car[:2])
        if k % every == 0 or k == len(frames) - 1:
            out.append(view.draw(f, goal, trail, caption))
    return out


MAX_GIF_FRAMES = 300  # a GIF of a long dense drive stays a few MB; an MP4 keeps every frame


def animation_fps(path: str | Path, frames: list[Frame], fps: float) -> float:
    """The frame rate to animate ``frames`` at: ``fps``, except that a GIF of a long drive keeps at
    most ``MAX_GIF_FRAMES`` frames (a 120 s dense drive at 10 fps was 21 MB); it still plays in
    real time, in coarser steps."""
    if Path(path).suffix.lower() != ".gif" or len(frames) < 2:
        return fps
    duration = frames[-1].t - frames[0].t
    return min(fps, MAX_GIF_FRAMES / max(duration, 1e-9))


def every_for(frames: list[Frame], fps: float) -> int:
    """Which recorded steps an animation at ``fps`` frames per second keeps: every k-th."""
    dt = frames[1].t - frames[0].t if len(frames) > 1 else 0.1
    return max(1, int(round(1.0 / (fps * dt))))


def drive_frames(result: DriveResult, vehicle: VehicleParams = VehicleParams(), px_per_m: float = 10.0,
                 every: int = 2) -> list[np.ndarray]:
    """RGB images of a drive run with ``record=True``."""
    return animation_frames(result.scenario, result.frames, result.goal_arm,
                            f"{result.map} {result.planner} seed {result.seed}", vehicle, px_per_m, every)


def check_animation_path(path: str | Path) -> Path:
    """The animation file ``path`` if it can be written (a .gif or .mp4 in an existing,
    writable folder); else a :class:`UserError` saying why, before any work is done."""
    return check_writable(path, (".gif", ".mp4"))


def _palette(frames: list[np.ndarray], colours: int = 128) -> Image.Image:
    """One GIF palette for a whole animation, from eight of its frames and a swatch of the
    marks' colours (so a collision's red survives even if the sampled frames lack it).  One
    shared palette makes the GIF about a third smaller and ten times faster to write than
    per-frame RGB."""
    picks = [frames[i] for i in np.linspace(0, len(frames) - 1, min(8, len(frames))).astype(int)]
    marks = [CAR, CAR_HIT, PATH, STOPPED, ACCELERATING, HOLDING, BRAKING, (0, 0, 0), (255, 255, 255)]
    swatch = np.zeros((8, picks[0].shape[1], 3), np.uint8)
    for k, bgr in enumerate(marks):
        swatch[:, k * 8:(k + 1) * 8] = bgr[::-1]  # the marks are OpenCV (BGR) colours
    return Image.fromarray(np.concatenate([*picks, swatch])).quantize(colors=colours, method=Image.Quantize.MEDIANCUT)


def write_animation(frames: list[np.ndarray], path: Path, fps: float = 5.0) -> Path:
    """Write ``frames`` (RGB) to a .gif or .mp4 file."""
    path = check_animation_path(path)
    try:
        if path.suffix.lower() == ".gif":
            palette = _palette(frames)
            images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
            images[0].save(path, save_all=True, append_images=images[1:], duration=int(1000 / fps), loop=0, optimize=False)
        else:
            h, w = frames[0].shape[:2]
            writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"mp4v"), fps, (w, h))
            for f in frames:
                writer.write(cv2.cvtColor(f, cv2.COLOR_RGB2BGR))
            writer.release()
    except OSError as exc:
        raise UserError(f"cannot write {path}: {exc.strerror or exc}") from None
    return path
