"""Declarative map descriptions: a junction centre and the arms (roads) leaving it.

A map is a square of side ``size`` metres centred at the origin.  Every arm is a two-way road
that starts at the junction centre and runs to the map boundary, optionally through ``via``
points (curved or offset roads).  Everything else in the square is building.  This is the
paper's map family (crossroads and T/Y junctions, 8-16 m roads) and covers the test layouts
(offset, skewed, five-arm, curved) without special cases.
"""
from __future__ import annotations

import hashlib
import json
import math
from dataclasses import asdict, dataclass, field

from .errors import MapSpecError


@dataclass(frozen=True)
class Arm:
    """One two-way road from the junction centre to the map edge.

    heading_deg: direction in which the arm leaves the last ``via`` point (or the centre),
        degrees counter-clockwise from east (+x).
    width: total paved width of the road, metres (both directions together).
    lanes: lanes per direction; each lane is ``width / (2 * lanes)`` wide.
    via: intermediate centre-line points (x, y) in metres, from the junction outwards.
    """

    heading_deg: float
    width: float
    lanes: int = 1
    via: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class MapSpec:
    """A whole map: name, family (``crossroad``/``junction``/...), junction centre and arms.

    corner_radius: radius (m) netconvert uses to round the junction's corners.
    size: side of the square map, metres.
    """

    name: str
    family: str
    arms: tuple[Arm, ...]
    center: tuple[float, float] = (0.0, 0.0)
    corner_radius: float = 2.0
    size: float = 40.0
    notes: str = field(default="", compare=False)

    @classmethod
    def from_dict(cls, data: dict) -> "MapSpec":
        """Build and validate a spec from its JSON form (see ``sumo_scenarios/maps/*.json``);
        a missing or malformed field is an error that names it (and its arm)."""
        name = data.get("name", "?") if isinstance(data, dict) else "?"

        def field_of(where: dict, key: str, convert, what: str, default=None):
            if key not in where:
                if default is None:
                    raise MapSpecError(f"map description {name!r}: {what} has no {key!r}")
                return default
            try:
                return convert(where[key])
            except (TypeError, ValueError, IndexError):
                raise MapSpecError(f"map description {name!r}: {what} {key!r} is malformed: {where[key]!r}") from None

        if not isinstance(data, dict) or not isinstance(data.get("arms"), list):
            raise MapSpecError(f"map description {name!r}: needs a 'name' and a list of 'arms'")
        arms = []
        for i, a in enumerate(data["arms"]):
            what = f"arm {i}"
            if not isinstance(a, dict):
                raise MapSpecError(f"map description {name!r}: {what} is not an object")
            arms.append(Arm(
                heading_deg=field_of(a, "heading_deg", float, what),
                width=field_of(a, "width", float, what),
                lanes=field_of(a, "lanes", int, what, 1),
                via=field_of(a, "via", lambda v: tuple((float(p[0]), float(p[1])) for p in v), what, ()),
            ))
        point = lambda v: (float(v[0]), float(v[1]))  # noqa: E731
        spec = cls(
            name=field_of(data, "name", str, "the map"),
            family=field_of(data, "family", str, "the map", "custom"),
            arms=tuple(arms),
            center=field_of(data, "center", point, "the map", (0.0, 0.0)),
            corner_radius=field_of(data, "corner_radius", float, "the map", 2.0),
            size=field_of(data, "size", float, "the map", 40.0),
            notes=field_of(data, "notes", str, "the map", ""),
        )
        spec.validate()
        return spec

    def to_dict(self) -> dict:
        d = asdict(self)
        d["arms"] = [dict(a, via=[list(p) for p in a["via"]]) for a in d["arms"]]
        d["center"] = list(self.center)
        return d

    def digest(self) -> str:
        """Content hash used to cache generated files; changes whenever the geometry changes."""
        d = self.to_dict()
        d.pop("notes")
        return hashlib.sha1(json.dumps(d, sort_keys=True).encode()).hexdigest()[:12]

    @property
    def half(self) -> float:
        return self.size / 2.0

    def validate(self) -> None:
        """Raise :class:`MapSpecError` naming the first problem found."""
        h = self.half
        if not self.name or any(c in self.name for c in "/\\ "):
            raise MapSpecError(f"map name {self.name!r} must be non-empty without spaces or slashes")
        if self.size <= 0:
            raise MapSpecError(f"map {self.name}: size must be positive, got {self.size}")
        if len(self.arms) < 2:
            raise MapSpecError(f"map {self.name}: needs at least 2 arms, got {len(self.arms)}")
        cx, cy = self.center
        if not (-h < cx < h and -h < cy < h):
            raise MapSpecError(f"map {self.name}: centre {self.center} lies outside the {self.size} m map")
        if self.corner_radius < 0:
            raise MapSpecError(f"map {self.name}: corner_radius must be >= 0")
        for i, arm in enumerate(self.arms):
            if not 2.0 <= arm.width <= self.size / 2:
                raise MapSpecError(
                    f"map {self.name}: arm {i} is {arm.width} m wide; road widths must lie in "
                    f"[2, {self.size / 2}] m for a {self.size} m map"
                )
            if arm.lanes < 1:
                raise MapSpecError(f"map {self.name}: arm {i} needs at least one lane per direction")
            for p in arm.via:
                if not (-h < p[0] < h and -h < p[1] < h):
                    raise MapSpecError(f"map {self.name}: arm {i} via point {p} lies outside the map")
        headings = sorted(arm.heading_deg % 360 for arm in self.arms)
        gaps = [(headings[(i + 1) % len(headings)] - headings[i]) % 360 for i in range(len(headings))]
        if min(gaps) < 25:
            raise MapSpecError(f"map {self.name}: arms must leave at least 25 degrees apart at the map edge")


def ray_to_boundary(x0: float, y0: float, dx: float, dy: float, half: float) -> tuple[float, float]:
    """Where the ray from (x0, y0) along the unit (dx, dy) leaves the square [-half, half]^2."""
    ts = [((half if d > 0 else -half) - p) / d for d, p in ((dx, x0), (dy, y0)) if abs(d) > 1e-12]
    t = min(t for t in ts if t > 0)
    return x0 + t * dx, y0 + t * dy


def arm_polyline(spec: MapSpec, i: int) -> list[tuple[float, float]]:
    """Centre line of arm ``i`` from the junction centre to its end on the map boundary (m)."""
    arm = spec.arms[i]
    pts = [spec.center, *arm.via]
    a = math.radians(arm.heading_deg)
    pts.append(ray_to_boundary(*pts[-1], math.cos(a), math.sin(a), spec.half))
    return pts
