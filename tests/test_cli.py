"""Bad input: one clear error line and a non-zero exit, never a traceback."""
import json
import os

import pytest


def one_error_line(proc):
    lines = [l for l in proc.stderr.splitlines() if l.strip()]
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1 and "error" in lines[0] and "Traceback" not in proc.stderr, proc.stderr
    return lines[0]


@pytest.mark.parametrize("args, needle", [
    (["drive", "--map", "atlantis"], "unknown map"),
    (["drive", "--planner", "autopilot"], "unknown planner"),
    (["drive", "--mirror", "traci"], "mirror"),
    (["drive", "--peds", "-1"], "n_peds"),
    (["drive", "--crowd", "wings=2"], "not a crowd setting"),
    (["evaluate", "--crowd", "walk_round_car=maybe", "--out", "x"], "walk_round_car must be true or false"),
    (["drive", "--render", "out.avi"], ".gif or .mp4"),
    (["evaluate", "--planners", "nh-porca,autopilot", "--out", "x"], "unknown planner"),
    (["evaluate", "--episodes", "0", "--out", "x"], "episodes"),
    (["evaluate", "--planners", "nh-porca", "--search", "eager", "--out", "x"], "--search applies"),
    (["collect", "--planner", "autopilot", "--out", "x"], "unknown planner"),
    (["collect", "--gamma", "1.5", "--out", "x"], "--gamma"),
    (["collect", "--maps", "atlantis", "--out", "x"], "unknown map"),
    (["collect", "--planner", "nh-porca", "--trials", "5", "--out", "x"], "--trials"),
    (["collect", "--planner", "joint-pomdp", "--set", "reverse=true", "--out", "x"], "drop reverse=true"),
    (["drive", "--planner", "lets-drive", "--set", "reverse=maybe"], "reverse must be true or false"),
    (["drive", "--planner", "joint-pomdp", "--set", "belief_smoothing=2"], "belief_smoothing must be a probability"),
    (["drive", "--planner", "lets-drive", "--set", "expert_turn=-5"], "expert_turn must be an angle"),
    (["evaluate", "--turns", "sideways", "--out", "x"], "--turns takes"),
    (["bench", "env", "--steps", "0"], "steps"),
    (["maps", "render", "atlantis"], "unknown map"),
    (["bench", "porca", "--agents", "0"], "agents"),
    (["fly"], "unknown command"),
    (["drive", "--render", "no/such/folder/x.gif"], "does not exist"),
    (["drive", "--planner", "nh-porca", "--checkpoint", "x"], "--checkpoint applies"),
    (["drive", "--planner", "nh-porca", "--motion", "goal"], "--motion apply"),
    (["drive", "--planner", "nh-porca", "--set", "puct=1"], "bad configuration for planner nh-porca"),
    (["evaluate", "--planners", "joint-pomdp", "--set", "puct=-1", "--out", "x"], "puct"),
    (["evaluate", "--planners", "joint-pomdp", "--set", "trials=3", "--trials", "4", "--out", "x"], "--set trials"),
    (["evaluate", "--planners", "joint-pomdp", "--set", "trials", "--out", "x"], "NAME=VALUE"),
    (["evaluate", "--planners", "nh-porca", "--motion", "goal", "--out", "x"], "--motion applies"),
    (["train", "--data", "no-such-dataset", "--out", "x"], "not an expert dataset"),
    (["score", "--data", "no-such-dataset"], "not an expert dataset"),
    (["score", "--data", "tests/data/expert-sample", "--checkpoint", "no-such-ckpt"], "no-such-ckpt"),
])
def test_bad_input_gives_one_error_line(cli, args, needle):
    assert needle in one_error_line(cli(*args))


def test_invalid_map_description(cli, tmp_path):
    bad = tmp_path / "wide.json"
    bad.write_text(json.dumps({"name": "wide", "arms": [{"heading_deg": 0, "width": 50}, {"heading_deg": 180, "width": 8}]}))
    assert "wide" in one_error_line(cli("drive", "--map", str(bad), "--mirror", "none"))
    broken = tmp_path / "broken.json"
    broken.write_text("{not json")
    assert "not valid JSON" in one_error_line(cli("maps", "render", str(broken)))


def test_unwritable_output_directory(cli, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert "cannot write" in one_error_line(cli("evaluate", "--maps", "cross-10", "--out", blocker / "sub"))


def test_maps_json_and_render(cli, tmp_path):
    out = json.loads(cli("maps", "--json").stdout)
    assert set(out) == {"train", "test"} and len(out["train"]) == 12
    png = tmp_path / "map.png"
    assert cli("maps", "render", "y-12", "-o", png).returncode == 0
    import cv2

    img = cv2.imread(str(png))
    assert img.shape[0] == img.shape[1] == 480 and len(set(map(tuple, img.reshape(-1, 3)[::97]))) > 3


def test_drive_renders_an_animation(cli, tmp_path):
    gif = tmp_path / "drive.gif"
    proc = cli("drive", "--map", "cross-10", "--seed", "2", "--max-time", "8", "--render", gif)
    assert proc.returncode == 0, proc.stderr
    row = json.loads(proc.stdout)  # stdout is the JSON row and nothing else
    assert row["map"] == "cross-10" and row["seed"] == 2 and str(gif) in proc.stderr
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames >= 70


def test_bench_porca_json(cli):
    out = json.loads(cli("bench", "porca", "--agents", "20", "--steps", "20", "--json").stdout)
    assert (out["agents"], out["steps"], out["map"]) == (20, 20, "cross-10")
    # The timed steps moved a walking crowd (1.2 m/s preferred, at most PORCA's 2.5 m/s).
    assert 0.6 < out["mean_speed"] <= 2.5 and 0 < out["us_per_step"] < 1e6
    bad = cli("bench", "porca", "--agents", "0")
    assert bad.returncode == 2 and len(bad.stderr.strip().splitlines()) == 1


def test_bench_porca_beside_rvo2(cli):
    import importlib.util

    proc = cli("bench", "porca", "--agents", "20", "--steps", "20", "--vs-rvo2", "--json")
    if importlib.util.find_spec("pyrvo") is None:  # the optional [rvo2] extra
        assert proc.returncode == 2 and "pip install pyrvo" in proc.stderr
        return
    out = json.loads(proc.stdout)
    assert out["rvo2_us_per_step"] > 0 and out["ratio_to_rvo2"] == pytest.approx(out["us_per_step"] / out["rvo2_us_per_step"])


def test_bench_nets_json(cli):
    out = json.loads(cli("bench", "nets", "--arch", "tiny", "--json").stdout)
    assert (out["arch"], out["threads"], out["batch"]) == ("tiny", 1, 20)
    assert 2e6 < out["macs"] < 3e6 and 0 < out["ms_per_batch20"] < 1e4
    bad = cli("bench", "nets", "--arch", "resnet-50")
    assert bad.returncode == 2 and "choose from tiny" in bad.stderr


def test_version_and_defaults_in_help(cli):
    assert cli("--version").stdout.startswith("letsdrive ")
    evaluate, porca = (" ".join(cli(*a).stdout.split()) for a in (("evaluate", "-h"), ("bench", "porca", "-h")))
    assert "cycling over the maps (default: 12)" in evaluate and "(one SUMO each) (default: 1)" in evaluate
    assert "pedestrians in the crowd (default: 20)" in porca


def test_a_map_description_missing_a_field_names_the_arm(cli, tmp_path):
    m = tmp_path / "m.json"
    m.write_text(json.dumps({"name": "mine", "arms": [{"heading_deg": 0, "width": 8}, {"heading_deg": 90}]}))
    assert "arm 1 has no 'width'" in one_error_line(cli("drive", "--map", m, "--mirror", "none"))


def test_an_evaluation_folder_holds_one_map_set_and_one_run_at_a_time(cli, tmp_path):
    from letsdrive_plugin.runs.records import RunLock

    out = tmp_path / "run"
    args = ("evaluate", "--maps", "cross-10", "--episodes", "1", "--max-time", "3", "--mirror", "none",
            "--no-progress", "--out", out)
    assert cli(*args).returncode == 0
    assert (out / "summary.png").stat().st_size > 1000 and (out / "summary-maps.png").exists()
    other = list(args)
    other[2] = "t-12"
    assert "other settings (maps: ['cross-10'] there, ['t-12'] now)" in one_error_line(cli(*other))
    with RunLock(out, "a test"):
        assert "in use by a test" in one_error_line(cli(*args))
    assert cli(*args).returncode == 0  # the lock went with its holder


def test_sumo_writes_the_drive_in_its_own_formats(cli, tmp_path):
    import sumolib

    fcd, trip = tmp_path / "fcd.xml", tmp_path / "trip.xml"
    proc = cli("drive", "--map", "t-12", "--max-time", "3", "--peds", "5", "--fcd", fcd, "--tripinfo", trip)
    assert proc.returncode == 0, proc.stderr
    times = [float(t.time) for t in sumolib.xml.parse(str(fcd), "timestep")]
    assert len(times) >= 30 and times == sorted(times)
    last = list(sumolib.xml.parse(str(fcd), "timestep"))[-1]
    assert [v.id for v in last.vehicle] == ["ego"] and len(last.person) == 5
    assert trip.stat().st_size > 0
    paths = json.loads(cli("maps", "path", "t-12", "--json").stdout)
    assert paths["sumocfg"].endswith("t-12.sumocfg") and os.path.exists(paths["net"])


def test_watching_in_sumo_gui_needs_a_display(cli):
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY")}
    assert "sumo-gui needs a display" in one_error_line(cli("drive", "--gui", "--max-time", "1", env=env))
