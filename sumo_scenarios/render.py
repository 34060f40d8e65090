"""Top-down pictures of a map (OpenCV, no display needed): roads, buildings, goals, starts."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np

from .scenario import Scenario

ROAD = (235, 235, 235)
BUILDING = (70, 70, 70)
GOAL = (40, 140, 230)
START = (60, 170, 60)
EGO_GOAL = (40, 40, 220)


class Canvas:
    """Maps world metres to pixels of a square image (y up in the world, down in the image)."""

    def __init__(self, scenario: Scenario, px_per_m: float = 12.0):
        self.half = scenario.half
        self.k = px_per_m
        self.size = int(round(2 * self.half * px_per_m))

    def px(self, xy) -> np.ndarray:
        xy = np.asarray(xy, np.float64)
        return np.stack(((xy[..., 0] + self.half) * self.k, (self.half - xy[..., 1]) * self.k), -1)

    def poly(self, img, coords, color, filled=True, thickness=1):
        pts = np.round(self.px(np.asarray(coords)) * 16).astype(np.int32)
        if filled:
            cv2.fillPoly(img, [pts], color, lineType=cv2.LINE_AA, shift=4)
        else:
            cv2.polylines(img, [pts], True, color, thickness, cv2.LINE_AA, shift=4)

    def circle(self, img, xy, radius_m, color, thickness=-1):
        c = tuple(int(v) for v in np.round(self.px(xy) * 16))
        cv2.circle(img, c, max(int(round(radius_m * self.k * 16)), 16), color, thickness, cv2.LINE_AA, shift=4)


def draw_map(scenario: Scenario, canvas: Canvas, annotate: bool = True) -> np.ndarray:
    """BGR image of ``scenario``: road light grey, buildings dark; optionally the pedestrian
    goals (orange), ego start candidates with heading (green) and ego goals (red)."""
    img = np.full((canvas.size, canvas.size, 3), ROAD, np.uint8)
    for b in scenario.buildings:
        canvas.poly(img, b.exterior.coords, BUILDING)
    if annotate:
        for g in scenario.ped_goals:
            canvas.circle(img, g, 0.5, GOAL)
        for x, y, yaw in scenario.ego_starts:
            canvas.circle(img, (x, y), 0.6, START)
            tip = canvas.px((x + 2.0 * np.cos(yaw), y + 2.0 * np.sin(yaw)))
            cv2.arrowedLine(img, tuple(int(v) for v in canvas.px((x, y))), tuple(int(v) for v in tip), START, 2, cv2.LINE_AA)
        for g in scenario.ego_goals:
            canvas.circle(img, g, 0.6, EGO_GOAL, thickness=2)
    return img


def render_map(scenario: Scenario, out: Path, px_per_m: float = 12.0) -> Path:
    """Write a PNG of the map with its name; returns the path written."""
    canvas = Canvas(scenario, px_per_m)
    img = draw_map(scenario, canvas)
    cv2.putText(img, scenario.name, (8, 22), cv2.FONT_HERSHEY_SIMPLEX, 0.6, (0, 0, 0), 1, cv2.LINE_AA)
    out = Path(out)
    if out.parent and not out.parent.exists():
        out.parent.mkdir(parents=True, exist_ok=True)
    if not cv2.imwrite(str(out), img):
        from .errors import UserError

        raise UserError(f"cannot write image {out}: unsupported extension or unwritable folder")
    return out
