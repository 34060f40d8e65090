"""The libsumo mirror: our crowd and car, pushed into a real SUMO simulation every 0.1 s step.

Our state is the source of truth; SUMO mirrors it (for its outputs, its GUI-free tools and
users' own SUMO studies).  Poses are pushed with ``moveToXY(keepRoute=2)``, which places an
agent exactly at (x, y), on or off its lane, during the next ``simulationStep``.  SUMO takes a
vehicle's *front-bumper centre* and a *navigational* angle (degrees, 0 = north, clockwise).

libsumo holds one simulation per process and silently replaces the first on a second
``start``.  :class:`SumoMirror` therefore runs the first simulation of a process in libsumo
(in-process, fast) and, with ``backend="auto"``, any further one as a SUMO child process over
TraCI (same API, slower per call); ``backend="libsumo"`` refuses a second one instead;
``backend="gui"`` runs sumo-gui over TraCI, to watch a drive live (it needs a display).
"""
from __future__ import annotations

import contextlib
import io
import itertools
import math
import os
from pathlib import Path

import libsumo

from sumo_scenarios import UserError

EGO_ID = "ego"
EGO_TYPE = "letsdrive_ego"

BACKENDS = ("auto", "libsumo", "traci", "gui")

_active: "SumoMirror | None" = None  # the simulation that holds libsumo
_labels = itertools.count()


class SimulationRunning(UserError):
    """A second SUMO simulation was requested in a process that already runs one."""


def navigational_angle(yaw: float) -> float:
    """SUMO's angle (deg, 0 = north, clockwise) for a yaw (rad, CCW from east)."""
    return (90.0 - math.degrees(yaw)) % 360.0


def yaw_of(angle: float) -> float:
    """The yaw (rad, CCW from east) of SUMO's navigational ``angle`` (deg, 0 = north, clockwise)."""
    return math.radians(90.0 - angle)


def front_bumper(x: float, y: float, yaw: float, front: float) -> tuple[float, float]:
    """The front-bumper centre of a car whose rear axle is at (x, y)."""
    return x + front * math.cos(yaw), y + front * math.sin(yaw)


class SumoMirror:
    """One SUMO simulation mirroring a car (footprint ``front`` + ``rear`` long) and ``n_peds``
    persons.  Use as a context manager, or call :meth:`close`."""

    def __init__(self, sumocfg: Path, n_peds: int, seed: int, front: float, rear: float, width: float,
                 step_length: float = 0.1, extra_args: tuple[str, ...] = (), backend: str = "auto"):
        global _active
        if backend not in BACKENDS:
            raise UserError(f"SUMO backend must be one of {', '.join(BACKENDS)}, got {backend!r}")
        if backend == "libsumo" and _active is not None:
            raise SimulationRunning(
                "a SUMO simulation is already running in this process (libsumo allows one); "
                "close it first, run the second one in another process, or use backend='auto'"
            )
        cmd = [
            "sumo", "-c", str(sumocfg), "--step-length", str(step_length), "--seed", str(int(seed)),
            "--no-step-log", "--no-warnings", "--duration-log.disable",
            "--collision.action", "none", "--intermodal-collision.action", "none", *extra_args,
        ]
        if backend == "gui" and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
            raise UserError("sumo-gui needs a display (DISPLAY is not set); run headless and write the drive "
                            "with --fcd FILE, or --render a GIF/MP4")
        if backend in ("traci", "gui") or (backend == "auto" and _active is not None):
            import sumolib
            import traci

            self.label = f"letsdrive-{next(_labels)}"
            binary = [sumolib.checkBinary("sumo-gui"), "--start", "--quit-on-end", "--delay",
                      str(int(1000 * step_length))] if backend == "gui" else [sumolib.checkBinary("sumo")]
            with contextlib.redirect_stdout(io.StringIO()):  # traci prints its connection retries
                traci.start([*binary, *cmd[1:]], label=self.label)
            self.sim = traci.getConnection(self.label)
        else:
            libsumo.start(cmd)
            _active, self.label, self.sim = self, None, libsumo
        sim = self.sim
        self.front = front
        self.n_peds = n_peds
        edge = next(e for e in sim.edge.getIDList() if not e.startswith(":"))
        sim.vehicletype.copy("DEFAULT_VEHTYPE", EGO_TYPE)
        sim.vehicletype.setLength(EGO_TYPE, front + rear)
        sim.vehicletype.setWidth(EGO_TYPE, width)
        sim.route.add("ego_route", [edge])
        sim.vehicle.add(EGO_ID, "ego_route", typeID=EGO_TYPE)
        self.ped_ids = [f"ped{i}" for i in range(n_peds)]
        for pid in self.ped_ids:
            sim.person.add(pid, edge, 0.0)
            sim.person.appendWaitingStage(pid, 1e7)
        sim.simulationStep()

    @property
    def backend(self) -> str:
        return "libsumo" if self.label is None else "traci"

    def push(self, car_x: float, car_y: float, car_yaw: float, ped_pos) -> None:
        """Place the car (rear-axle pose) and the persons, then advance SUMO by one step."""
        sim = self.sim
        fx, fy = front_bumper(car_x, car_y, car_yaw, self.front)
        sim.vehicle.moveToXY(EGO_ID, "", 0, fx, fy, angle=navigational_angle(car_yaw), keepRoute=2)
        for pid, (x, y) in zip(self.ped_ids, ped_pos):
            sim.person.moveToXY(pid, "", float(x), float(y), keepRoute=2)
        sim.simulationStep()

    def read_back(self) -> tuple[tuple[float, float, float], list[tuple[float, float]]]:
        """SUMO's view: the car's front bumper (x, y, navigational angle) and person positions."""
        x, y = self.sim.vehicle.getPosition(EGO_ID)
        return (x, y, self.sim.vehicle.getAngle(EGO_ID)), [self.sim.person.getPosition(p) for p in self.ped_ids]

    @property
    def time(self) -> float:
        return self.sim.simulation.getTime()

    def close(self) -> None:
        global _active
        if self.sim is None:
            return
        if self.label is not None:
            self.sim.close()
        elif _active is self:
            libsumo.close()
            _active = None
        self.sim = None

    def __enter__(self) -> "SumoMirror":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
