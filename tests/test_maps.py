import json
import math

import numpy as np
import pytest
import sumolib
from shapely.geometry import LineString, Point

from sumo_scenarios import MapSpecError, get_map, load_scenario, map_sets, resolve_maps
from sumo_scenarios.netbuild import build_network
from sumo_scenarios.spec import arm_polyline

ALL = [m for names in map_sets().values() for m in names]


def test_the_paper_map_sets():
    sets = map_sets()
    assert len(sets["train"]) == 12 and len(sets["test"]) == 3
    train = [get_map(m) for m in sets["train"]]
    assert sum(m.family == "crossroad" for m in train) == 6
    assert sum(m.family == "junction" for m in train) == 6
    widths = [a.width for m in train for a in m.arms]
    assert min(widths) == 8 and max(widths) == 16
    train_layouts = {(m.center, tuple(a.heading_deg for a in m.arms)) for m in train}
    for name in sets["test"]:
        spec = get_map(name)
        assert (spec.center, tuple(a.heading_deg for a in spec.arms)) not in train_layouts


@pytest.mark.parametrize("name", ALL)
def test_map_builds_with_the_declared_road_widths(name):
    sc = load_scenario(name)
    spec = sc.spec
    net = sumolib.net.readNet(str(sc.net_file), withInternal=True)
    assert not [e for e in net.getEdges(withInternal=True) if e.getFunction() in ("walkingarea", "crossing")]
    for i, arm in enumerate(spec.arms):
        lanes = net.getEdge(f"A{i}_in").getLanes() + net.getEdge(f"A{i}_out").getLanes()
        assert sum(l.getWidth() for l in lanes) == pytest.approx(arm.width, abs=1e-3)
        assert all(l.allows("pedestrian") and l.allows("passenger") for l in lanes)  # shared space
        # The road surface across the arm, 5 m in from the map edge, is as wide as declared.
        (x1, y1), (x0, y0) = arm_polyline(spec, i)[-1], arm_polyline(spec, i)[-2]
        ux, uy = (x0 - x1) / math.hypot(x0 - x1, y0 - y1), (y0 - y1) / math.hypot(x0 - x1, y0 - y1)
        cx, cy = x1 + 5 * ux, y1 + 5 * uy
        cut = LineString([(cx - 30 * uy, cy + 30 * ux), (cx + 30 * uy, cy - 30 * ux)]).intersection(sc.road)
        pieces = list(getattr(cut, "geoms", [cut]))
        across = next(p for p in pieces if p.distance(Point(cx, cy)) < 1e-6)
        assert across.length == pytest.approx(arm.width, abs=0.05)
    assert len(sc.ped_goals) == 2 * len(spec.arms) and sc.n_intentions == len(sc.ped_goals) + 1
    for x, y, _ in sc.ego_starts:
        assert sc.clearance_at(x, y) > 1.5
    for x, y in sc.ego_goals:
        assert sc.clearance_at(x, y) > 1.5
    assert np.all(np.isfinite(sc.waypoint_dist))  # every goal reachable from every node


def test_generated_files_are_cached_and_rebuilt_on_change(tmp_path):
    spec = get_map("cross-10")
    a = build_network(spec, tmp_path)
    assert build_network(spec, tmp_path) == a
    data = spec.to_dict()
    data["arms"][0]["width"] = 11.0
    from sumo_scenarios import MapSpec

    b = build_network(MapSpec.from_dict(data), tmp_path)
    assert b != a and (b / "cross-10.net.xml").exists()


@pytest.mark.parametrize("change, message", [
    (lambda d: d["arms"][0].update(width=30.0), "wide"),
    (lambda d: d.update(arms=d["arms"][:1]), "at least 2 arms"),
    (lambda d: d.update(center=[25.0, 0.0]), "outside"),
    (lambda d: d["arms"][1].update(heading_deg=5.0), "25 degrees"),
    (lambda d: d["arms"][0].pop("width"), "arm 0 has no .width."),
    (lambda d: d["arms"][1].update(width="wide"), "arm 1 .width. is malformed"),
])
def test_invalid_descriptions_are_rejected(change, message):
    from sumo_scenarios import MapSpec

    data = json.loads(json.dumps(get_map("cross-10").to_dict()))
    change(data)
    with pytest.raises(MapSpecError, match=message):
        MapSpec.from_dict(data)


def test_map_selectors():
    assert [m.name for m in resolve_maps("test")] == map_sets()["test"]
    assert len(resolve_maps("all")) == 15
    assert [m.name for m in resolve_maps("t-08, y-12")] == ["t-08", "y-12"]
    with pytest.raises(MapSpecError, match="unknown map"):
        resolve_maps("t-08,nowhere")


def test_user_map_from_json(tmp_path):
    data = get_map("t-12").to_dict()
    data["name"] = "my-t"
    path = tmp_path / "my-t.json"
    path.write_text(json.dumps(data))
    assert load_scenario(str(path)).name == "my-t"


def test_the_generated_sumocfg_opens_with_the_maps_view():
    import xml.etree.ElementTree as ET

    sc = load_scenario("t-12")
    cfg = ET.parse(sc.sumocfg).getroot()
    view = sc.sumocfg.parent / cfg.find("gui_only/gui-settings-file").get("value")
    viewport = ET.parse(view).getroot().find("viewport")
    assert (float(viewport.get("x")), float(viewport.get("y"))) == (0.0, 0.0)  # the map square's centre
    assert cfg.find("input/net-file").get("value") == sc.net_file.name
