"""Three SUMO studies nobody here wrote, built with SUMO's own tools, to drive our planners in.

- ``fokr``: the Braunschweig research crossing that ships with the eclipse-sumo wheel
  (``tools/game/fokr_bs_demo``), its own network, signal plans and demand (step 0.05 s);
- ``rilsa``: sumolib's signalised ``RiLSA1BothTLS`` junction with ``randomTrips.py`` cars and
  pedestrians;
- ``grid``: a ``netgenerate --grid`` net with guessed sidewalks, crossings and walkingareas,
  ``randomTrips.py`` cars and pedestrians.

:func:`example_study` returns the study's ``.sumocfg`` (built on first use under the cache).
"""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import sumo
import sumolib

from .errors import NetworkError, UserError
from .netbuild import cache_root

EXAMPLE_STUDIES = ("fokr", "rilsa", "grid")
TOOLS = Path(sumo.SUMO_HOME) / "tools"
DEMAND_END = 600  # s of random demand in the generated studies


def _run(cmd: list[str], cwd: Path | None = None) -> None:
    done = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)
    if done.returncode != 0:
        raise NetworkError(f"{Path(cmd[0]).name} {' '.join(cmd[1:3])}... failed: {done.stderr.strip()[-300:]}")


def _random_demand(folder: Path, net: str, seed: int, car_period: float, ped_period: float) -> list[str]:
    trips = [sys.executable, str(TOOLS / "randomTrips.py"), "-n", net, "-e", str(DEMAND_END), "--seed", str(seed)]
    # randomTrips writes helper files into its working folder: keep them in the study's.
    _run([*trips, "-p", str(car_period), "--fringe-factor", "10", "--min-distance", "60", "--validate",
          "-o", str(folder / "cars.rou.xml"), "-r", str(folder / "cars.routes.xml")], cwd=folder)
    _run([*trips, "--pedestrians", "-p", str(ped_period), "-o", str(folder / "persons.rou.xml"), "--prefix", "p"],
         cwd=folder)
    return ["cars.routes.xml", "persons.rou.xml"]


def _sumocfg(folder: Path, net: str, routes: list[str], extra: str = "") -> Path:
    cfg = folder / "study.sumocfg"
    cfg.write_text(f"""<configuration>
    <input>
        <net-file value="{net}"/>
        <route-files value="{','.join(routes)}"/>{extra}
    </input>
    <time>
        <step-length value="0.1"/>
    </time>
</configuration>
""")
    return cfg


def _build(name: str, folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    if name == "fokr":
        shutil.copytree(TOOLS / "game" / "fokr_bs_demo", folder / "fokr_bs_demo", dirs_exist_ok=True)
        shutil.copy(TOOLS / "game" / "fokr_bs_demo.sumocfg", folder / "study.sumocfg")
        return folder / "study.sumocfg"
    if name == "rilsa":
        source = TOOLS / "sumolib" / "scenario" / "scenarios" / "RiLSA1BothTLS" / "rilsa1both.net.xml"
        shutil.copy(source, folder / f"{name}.net.xml")
    else:
        _run([sumolib.checkBinary("netgenerate"), "--grid", "--grid.number", "3", "--grid.length", "60",
              "--sidewalks.guess", "--crossings.guess", "--walkingareas", "--seed", "1",
              "-o", str(folder / f"{name}.net.xml")])
    routes = _random_demand(folder, str(folder / f"{name}.net.xml"), seed=1, car_period=4.0, ped_period=1.0)
    return _sumocfg(folder, f"{name}.net.xml", routes)


def example_study(name: str) -> Path:
    """The ``.sumocfg`` of example study ``name`` (one of :data:`EXAMPLE_STUDIES`)."""
    if name not in EXAMPLE_STUDIES:
        raise UserError(f"unknown example study {name!r}; known: {', '.join(EXAMPLE_STUDIES)}")
    folder = cache_root() / "studies" / name
    cfg = folder / "study.sumocfg"
    if not cfg.is_file():
        tmp = folder.with_name(f"{name}.tmp{os.getpid()}")
        shutil.rmtree(tmp, ignore_errors=True)
        _build(name, tmp)
        shutil.rmtree(folder, ignore_errors=True)
        os.replace(tmp, folder)  # atomic: parallel test workers never see half a study
    return cfg
