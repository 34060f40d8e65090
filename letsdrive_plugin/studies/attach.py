"""A user's whole study run headless with one vehicle driven by a planner (``letsdrive attach``).

The study runs exactly as its ``.sumocfg`` says (its step length, collision settings, demand);
we only add quiet logging and, if asked, SUMO's own FCD output.  After the controller hands the
vehicle back, the study runs on until the vehicle arrives (or ``until``), so the row says whether
SUMO took it to its destination.
"""
from __future__ import annotations

import gzip
import re
import xml.etree.ElementTree as ET
from pathlib import Path

from sumo_scenarios import UserError

from ..planners import Planner
from .controller import RELEASED, WAITING, LetsDriveController, StudySettings

AFTER_RELEASE = 600.0  # s of simulated time to wait for the vehicle's arrival after the hand-back
VEHICLE_TAGS = ("vehicle", "trip", "flow")


def _xml_root(path: Path, what: str) -> ET.Element:
    if not path.is_file():
        raise UserError(f"no {what} at {path}")
    try:
        opener = gzip.open if path.suffix == ".gz" else open
        with opener(path, "rb") as f:
            return ET.parse(f).getroot()
    except (ET.ParseError, OSError, EOFError) as exc:
        raise UserError(f"cannot read {what} {path}: {exc}") from None


def study_files(sumocfg: str | Path) -> dict[str, list[Path]]:
    """The configuration's input files by option (net-file, route-files, additional-files),
    resolved against its folder; one clear error if it is missing or malformed."""
    cfg = Path(sumocfg)
    root = _xml_root(cfg, "SUMO configuration")
    files: dict[str, list[Path]] = {}
    for option in ("net-file", "route-files", "additional-files"):
        node = root.find(f".//{option}")
        if node is not None and node.get("value"):
            files[option] = [(cfg.parent / v.strip()) for v in node.get("value").split(",") if v.strip()]
    if "net-file" not in files:
        raise UserError(f"{cfg} names no net-file")
    for option, paths in files.items():
        for path in paths:
            if not path.is_file():
                raise UserError(f"{cfg}: its {option} {path} does not exist")
    return files


def resolve_study(study: str | Path) -> Path:
    """A study's ``.sumocfg``: the path itself (checked), or the one of an example study by name."""
    from sumo_scenarios.example_studies import EXAMPLE_STUDIES, example_study

    if str(study) in EXAMPLE_STUDIES:
        return example_study(str(study))
    study_files(study)
    return Path(study)


def study_vehicles(sumocfg: str | Path) -> list[str]:
    """Ids of the vehicles, trips and flows the study's route files define (flows as their id;
    their vehicles are ``ID.N``)."""
    ids = []
    for path in study_files(sumocfg).get("route-files", []):
        for node in _xml_root(path, "route file").iter():
            if node.tag in VEHICLE_TAGS and node.get("id") is not None:
                ids.append(node.get("id"))
    return ids


def _check_vehicle(sumocfg: str | Path, vehicle_id: str) -> None:
    ids = study_vehicles(sumocfg)
    flow = re.sub(r"\.\d+$", "", vehicle_id)
    if ids and vehicle_id not in ids and flow not in ids:
        raise UserError(f"no vehicle {vehicle_id!r} in the route files of {sumocfg} "
                        f"({len(ids)} defined, e.g. {', '.join(ids[:5])})")


def attach(sumocfg: str | Path, vehicle_id: str, planner: str | Planner = "nh-porca", until: float | None = None,
           fcd: str | Path | None = None, settings: StudySettings = StudySettings(), max_speed: float | None = None,
           seed: int = 0, max_accel: float | None = None, **planner_config) -> dict:
    """Run the study with ``vehicle_id`` driven by ``planner`` through its window; the drive's
    row (:meth:`LetsDriveController.row`) plus ``arrived`` (SUMO took the vehicle to its
    destination after the hand-back).  ``until``: s of simulated time to stop at."""
    import libsumo

    sumocfg = resolve_study(sumocfg)
    _check_vehicle(sumocfg, vehicle_id)
    cmd = ["sumo", "-c", str(sumocfg), "--no-step-log", "--duration-log.disable", "--no-warnings", "--seed", str(seed)]
    if fcd is not None:
        cmd += ["--fcd-output", str(fcd)]
    try:
        libsumo.start(cmd)
    except libsumo.TraCIException as exc:
        raise UserError(f"SUMO could not load {sumocfg} ({exc}); run `sumo -c {sumocfg}` to see why") from None
    try:
        controller = LetsDriveController(vehicle_id, planner, libsumo, settings, max_speed=max_speed, seed=seed,
                                         max_accel=max_accel, **planner_config)
        seen, arrived, released_at = False, False, None
        while libsumo.simulation.getMinExpectedNumber() > 0:
            now = libsumo.simulation.getTime()
            if (until is not None and now >= until) or (released_at is not None and now - released_at > AFTER_RELEASE):
                break
            libsumo.simulationStep()
            seen = seen or vehicle_id in libsumo.vehicle.getIDList()
            if controller.step() == RELEASED and released_at is None:
                released_at = libsumo.simulation.getTime()
            if vehicle_id in libsumo.simulation.getArrivedIDList():
                arrived = True
                if controller.status != RELEASED:
                    controller.release()
                break
        if controller.status == WAITING:
            end = libsumo.simulation.getTime()
            if not seen:
                raise UserError(f"vehicle {vehicle_id!r} never departed before t = {end:g} s")
            raise UserError(f"vehicle {vehicle_id!r} never entered the {settings.size:g} m window"
                            f"{'' if settings.center is None else f' around {settings.center}'} before t = {end:g} s")
        controller.release()
        return {**controller.row(), "arrived": arrived}
    finally:
        libsumo.close()
