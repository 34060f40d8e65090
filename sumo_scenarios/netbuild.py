"""SUMO network generation: plain node/edge XML from a :class:`MapSpec`, then netconvert.

The networks are *shared space*: every lane allows pedestrians, and there are no sidewalks,
crossings or walkingareas (``person.moveToXY`` onto a walkingarea crashes SUMO 1.28,
upstream sumo#17257).  They are also built without internal junction lanes: on curved
internal lanes SUMO re-projects a remote-controlled person up to ~1 m away from the
commanded point, while without them every placement is exact (measured: 0 of 10,000 off by
more than 1 mm), so SUMO's copy of our crowd is faithful.
"""
from __future__ import annotations

import json
import math
import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import sumolib

from .errors import NetworkError
from .spec import MapSpec, arm_polyline

SUMO_VERSION = "1.28.0"
GENERATOR_VERSION = "5"
NETCONVERT_OPTIONS = (
    "--no-turnarounds",
    "--offset.disable-normalization",
    "--no-internal-links",
    "--junctions.corner-detail", "8",
)


def cache_root() -> Path:
    """Where generated networks live: ``$LETSDRIVE_CACHE`` or ``~/.cache/letsdrive``."""
    return Path(os.environ.get("LETSDRIVE_CACHE", Path.home() / ".cache" / "letsdrive"))


def _fmt(p: tuple[float, float]) -> str:
    return f"{p[0]:.3f},{p[1]:.3f}"


def plain_xml(spec: MapSpec) -> tuple[str, str]:
    """The ``.nod.xml`` and ``.edg.xml`` texts for ``spec``: a centre node ``C``, a node per via
    point and a dead end ``A<i>`` per arm; per straight segment an in- and an out-edge with
    ``lanes`` lanes of ``width / (2 lanes)`` metres (``A<i>_in``/``A<i>_out`` at the map edge)."""
    nodes = [
        f'  <node id="C" x="{spec.center[0]:.3f}" y="{spec.center[1]:.3f}" type="priority" '
        f'radius="{spec.corner_radius:.3f}"/>'
    ]
    edges = []
    for i, arm in enumerate(spec.arms):
        # One straight edge pair per polyline segment: SUMO re-projects remote-controlled
        # persons on multi-segment lanes inexactly, on straight ones exactly.
        line = arm_polyline(spec, i)
        # Run the road one width past the map edge: clipped to the square, an oblique arm then
        # ends along the edge instead of in a square cap that leaves a corner unpaved.
        (x0, y0), (x1, y1) = line[-2], line[-1]
        seg = math.hypot(x1 - x0, y1 - y0)
        line[-1] = (x1 + (x1 - x0) / seg * arm.width, y1 + (y1 - y0) / seg * arm.width)
        ids = ["C"] + [f"A{i}v{k}" for k in range(len(line) - 2)] + [f"A{i}"]
        for node, (x, y) in zip(ids[1:], line[1:]):
            kind = "dead_end" if node == ids[-1] else "priority"
            nodes.append(f'  <node id="{node}" x="{x:.3f}" y="{y:.3f}" type="{kind}"/>')
        lane_width = arm.width / (2 * arm.lanes)
        common = f'numLanes="{arm.lanes}" width="{lane_width:.3f}" speed="13.9"'
        for k in range(len(ids) - 1):
            inner, outer = ids[k], ids[k + 1]
            suffix = "" if outer == ids[-1] else str(k)
            edges.append(f'  <edge id="A{i}_in{suffix}" from="{outer}" to="{inner}" {common}/>')
            edges.append(f'  <edge id="A{i}_out{suffix}" from="{inner}" to="{outer}" {common}/>')
    return ("<nodes>\n" + "\n".join(nodes) + "\n</nodes>\n", "<edges>\n" + "\n".join(edges) + "\n</edges>\n")


def sumocfg_xml(net_name: str, view_name: str) -> str:
    return (
        "<configuration>\n"
        f'  <input><net-file value="{net_name}"/></input>\n'
        '  <time><step-length value="0.1"/></time>\n'
        '  <processing><collision.action value="none"/>'
        '<intermodal-collision.action value="none"/></processing>\n'
        f'  <gui_only><gui-settings-file value="{view_name}"/></gui_only>\n'
        "</configuration>\n"
    )


def view_xml() -> str:
    """sumo-gui's view of a map: the square centred on the origin (zoom 100 fits the network),
    real-world colours, 100 ms between steps so a 0.1 s drive plays at about real time."""
    return (
        "<viewsettings>\n"
        '  <scheme name="real world"/>\n'
        '  <viewport zoom="100" x="0.00" y="0.00"/>\n'
        '  <delay value="100"/>\n'
        "</viewsettings>\n"
    )


def build_network(spec: MapSpec, root: Path | None = None) -> Path:
    """Generate (or reuse) the files of ``spec`` and return their folder.

    The folder name carries the spec's digest, so a changed description gets fresh files; a
    build goes to a temporary folder that is renamed into place, so parallel workers never
    see half-written networks.
    """
    root = Path(root or cache_root()) / "maps"
    out = root / f"{spec.name}-{spec.digest()}-g{GENERATOR_VERSION}"
    if (out / f"{spec.name}.net.xml").exists():
        return out
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{spec.name}-", dir=root))
    try:
        nod, edg = plain_xml(spec)
        (tmp / f"{spec.name}.nod.xml").write_text(nod)
        (tmp / f"{spec.name}.edg.xml").write_text(edg)
        net = tmp / f"{spec.name}.net.xml"
        cmd = [
            sumolib.checkBinary("netconvert"),
            "-n", str(tmp / f"{spec.name}.nod.xml"),
            "-e", str(tmp / f"{spec.name}.edg.xml"),
            "-o", str(net), *NETCONVERT_OPTIONS, "--no-warnings",
        ]
        proc = subprocess.run(cmd, capture_output=True, text=True)
        if proc.returncode != 0 or not net.exists():
            last = (proc.stderr.strip().splitlines() or ["no output"])[-1]
            raise NetworkError(f"netconvert failed for map {spec.name}: {last}")
        (tmp / f"{spec.name}.view.xml").write_text(view_xml())
        (tmp / f"{spec.name}.sumocfg").write_text(sumocfg_xml(net.name, f"{spec.name}.view.xml"))
        (tmp / "spec.json").write_text(json.dumps(spec.to_dict(), indent=1))
        try:
            tmp.rename(out)
        except OSError:  # another process won the race; its files are identical
            shutil.rmtree(tmp, ignore_errors=True)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return out
