"""Our planners in SUMO studies nobody here wrote: the wheel's Braunschweig crossing and
netgenerate / sumolib networks with randomTrips walkers, all real SUMO through libsumo."""
import json

import libsumo
import numpy as np
import pytest

from letsdrive_plugin.driving.belief import CrowdBelief
from letsdrive_plugin.studies import (
    LetsDriveController,
    StudySettings,
    scenario_from_net,
)
from letsdrive_plugin.studies.attach import attach
from sumo_scenarios import NetworkError
from sumo_scenarios.example_studies import example_study
from sumo_scenarios.window import read_net

MOVING = ("move", "set", "add", "append", "remove", "replace", "reroute")


class Recording:
    """A connection that passes every call on and records the person domain's calls."""

    def __init__(self, conn):
        self._conn, self.person_calls = conn, []
        outer = self

        class Person:
            def __getattr__(self, name):
                outer.person_calls.append(name)
                return getattr(conn.person, name)

        self.person = Person()

    def __getattr__(self, name):
        return getattr(self._conn, name)


def test_a_window_of_a_generated_grid_has_lanes_walkways_and_goals():
    cfg = example_study("grid")
    sc = scenario_from_net(cfg.parent / "grid.net.xml", (60.0, 60.0), 40.0)
    assert sc.half == 20.0 and sc.origin == (60.0, 60.0) and sc.spec is None
    assert sc.clearance_at(1.6, -10.0) > 0.5  # a lane south of the junction's centre
    assert sc.clearance_at(-15.0, -15.0) == 0.0  # a block between the streets
    # Walkways leave the square on all four sides, two sidewalks each.
    assert len(sc.ped_goals) == 8 and np.all(np.abs(sc.ped_goals).max(axis=1) > 19.0)
    assert len(sc.ego_starts) == 4 and len(sc.ego_goals) == 4
    # Every goal can be reached on the roadmap.
    goals = [sc.goal_node(g) for g in range(len(sc.ped_goals))]
    assert np.isfinite(sc.waypoint_dist[np.ix_(goals, goals)]).all()


def test_windows_refuse_bad_networks_in_one_line(tmp_path):
    broken = tmp_path / "broken.net.xml"
    broken.write_text("<net><edge id=")
    with pytest.raises(NetworkError, match="cannot read SUMO network"):
        read_net(broken)
    with pytest.raises(NetworkError, match="no SUMO network"):
        read_net(tmp_path / "missing.net.xml")
    with pytest.raises(NetworkError, match="no lane for vClass"):
        scenario_from_net(example_study("grid").parent / "grid.net.xml", (900.0, 900.0), 40.0)


def test_the_belief_follows_pedestrians_by_id():
    sc = scenario_from_net(example_study("grid").parent / "grid.net.xml", (60.0, 60.0), 40.0)
    belief = CrowdBelief(sc)
    car = np.array([0.0, -15.0, np.pi / 2, 0.0])
    pos = np.array([[-4.0, -10.0], [4.0, 10.0]])
    vel = np.array([[0.0, 1.0], [0.0, -1.0]])
    belief.update(0.0, car, pos, vel, np.array(["a", "b"]))
    for t in range(1, 6):
        pos = pos + vel * 0.3
        belief.update(0.3 * t, car, pos, vel, np.array(["a", "b"]))
    learnt_b = belief.probs[1].copy()
    # "a" leaves the view and "c" enters: b's belief is carried over untouched by the reorder,
    # and c starts uniform.
    belief.update(1.8, car, np.array([[-4.0, 0.0], pos[1] + vel[1] * 0.3]), np.zeros((2, 2)), np.array(["c", "b"]))
    assert not np.allclose(learnt_b, belief.probs[0])  # not uniform
    assert np.allclose(belief.probs[0], 1.0 / belief.probs[0].size)
    assert belief.probs[1].argmax() == learnt_b.argmax()


@pytest.mark.parametrize("planner, options", [("nh-porca", {}), ("decoupled-pomdp", {"trials": 30})])
def test_the_controller_drives_a_grid_vehicle_through_its_window_and_hands_it_back(planner, options):
    cfg = example_study("grid")
    libsumo.start(["sumo", "-c", str(cfg), "--no-step-log", "--no-warnings"])
    conn = Recording(libsumo)
    vid = "42"  # departs at 168 s, among the walkers, and turns left at the window's junction
    try:
        controller = LetsDriveController(vid, planner, conn, max_speed=6.0, seed=1, **options)
        arrived, states = False, set()
        while libsumo.simulation.getTime() < 600 and not arrived:
            libsumo.simulationStep()
            states.add(controller.step())
            if controller.status == "driving":
                assert libsumo.vehicle.getSpeedMode(vid) == 0
            arrived = vid in libsumo.simulation.getArrivedIDList()
        row = controller.row()
    finally:
        libsumo.close()
    assert states == {"waiting", "driving", "released"}
    assert row["outcome"] == "success" and row["planner"] == planner and row["mean_peds_near"] > 0
    assert arrived  # SUMO took the vehicle on to its destination after the hand-back
    assert conn.person_calls and not [c for c in conn.person_calls if c.startswith(MOVING)]


def test_attach_drives_the_braunschweig_crossing_with_its_own_demand():
    cfg = example_study("fokr")
    row = attach(cfg, "1695567622040022", "nh-porca", until=54400, settings=StudySettings(size=60.0), max_speed=8.0)
    assert row["outcome"] == "success" and row["arrived"] and row["step_length"] == 0.05
    assert row["max_speed"] == 8.0 and row["window"][2] == 60.0


def test_attach_refuses_bad_input_in_one_line(cli, tmp_path):
    grid = str(example_study("grid"))
    broken = tmp_path / "broken.sumocfg"
    broken.write_text("<configuration><input>")
    cases = [
        (["--sumocfg", str(tmp_path / "none.sumocfg"), "--vehicle", "1"], "no SUMO configuration"),
        (["--sumocfg", str(broken), "--vehicle", "1"], "cannot read SUMO configuration"),
        (["--sumocfg", grid, "--vehicle", "nobody"], "no vehicle 'nobody'"),
        (["--sumocfg", grid, "--vehicle", "140", "--until", "20"], "never departed"),
        (["--sumocfg", grid, "--vehicle", "3", "--center", "900,900", "--until", "60"], "no lane for vClass"),
        (["--sumocfg", grid, "--vehicle", "3", "--center", "nowhere"], "--center takes X,Y"),
    ]
    for args, message in cases:
        proc = cli("attach", *args)
        assert proc.returncode == 2, (args, proc.stderr)
        assert message in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr


def test_attach_prints_the_drive_row(cli):
    proc = cli("attach", "--sumocfg", str(example_study("rilsa")), "--vehicle", "40", "--max-speed", "6")
    assert proc.returncode == 0, proc.stderr
    row = json.loads(proc.stdout)
    assert {"outcome", "time", "decelerations", "red_light_violations", "vehicle_collisions", "arrived"} <= set(row)


def test_a_red_light_holds_the_car_at_its_stop_line():
    # Vehicle 41 of the RiLSA study reaches the signalised junction on red.
    row = attach(example_study("rilsa"), "41", "nh-porca", max_speed=6.0)
    assert row["outcome"] == "success" and row["red_light_violations"] == 0
    assert row["time"] > 15.0  # it waited for green: the crossing alone takes about 5 s


def test_the_controller_takes_a_traci_connection_and_one_second_steps():
    import sumolib
    import traci

    label = "study-traci"
    traci.start([sumolib.checkBinary("sumo"), "-c", str(example_study("grid")), "--step-length", "1",
                 "--no-step-log", "--no-warnings"], label=label)
    conn = traci.getConnection(label)
    try:
        controller = LetsDriveController("42", "nh-porca", conn, max_speed=6.0)
        while conn.simulation.getTime() < 400 and controller.step() != "released":
            conn.simulationStep()
        row = controller.row()
        assert conn.simulation.getDeltaT() == 1.0  # the user's step length, untouched
    finally:
        conn.close()
    assert row["outcome"] == "success" and row["step_length"] == 1.0 and row["decisions"] >= 3


def test_evaluate_study_checks_the_planner_options_as_evaluate_does(cli, tmp_path):
    grid = str(example_study("grid"))
    cases = [(["--planners", "nobody"], "unknown planner 'nobody'"),
             (["--planners", "lets-drive", "--checkpoint", str(tmp_path / "none")], "no manifest.json"),
             (["--planners", "nh-porca", "--trials", "5"], "--trials applies to the search planners")]
    for args, message in cases:
        proc = cli("evaluate", "--study", grid, "--vehicles", "40", *args, "--out", str(tmp_path / "run"))
        assert proc.returncode == 2 and message in proc.stderr, proc.stderr
