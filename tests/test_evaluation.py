import json
import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import kill_when_rows

from evaluation.metrics import summarize
from letsdrive_plugin.runs.executors import LocalPoolExecutor, WorkerDied
from letsdrive_plugin.runs.records import EpisodeStore

ROW = {"map": "m", "planner": "p", "seed": 0, "settings": "s", "success": True, "collision": False,
       "time_to_goal": 20.0, "decelerations": 3, "decision_ms_mean": 1.0, "decision_ms_p95": 2.0}


def test_store_drops_a_torn_last_line_and_never_double_counts(tmp_path):
    store = EpisodeStore(tmp_path / "episodes.jsonl")
    store.append(ROW)
    store.append(dict(ROW, seed=1))
    store.append(dict(ROW, seed=1, success=False))  # a duplicate of seed 1: the first one counts
    with open(store.path, "a") as f:
        f.write('{"map": "m", "planner": "p", "se')  # killed mid-write
    rows = store.load()
    assert sorted(k[2] for k in rows) == [0, 1] and rows[("m", "p", 1, "s")]["success"]
    assert store.path.read_text().endswith("}\n")  # repaired
    store.append(dict(ROW, seed=2))
    assert len(store.load()) == 3


def test_metrics_follow_the_paper_definitions():
    rows = [dict(ROW, seed=i, success=i % 4 != 0, collision=i % 5 == 0, time_to_goal=10.0 + i if i % 4 else None)
            for i in range(20)]
    s = summarize(rows)
    assert s["success_rate"].mean == pytest.approx(15 / 20) and s["collision_rate"].mean == pytest.approx(4 / 20)
    assert s["time_to_goal"].n == 15  # over successful drives only
    assert s["success_rate"].se == pytest.approx((0.75 * 0.25 / 20) ** 0.5)


def test_the_summary_splits_each_map_set_by_the_drives_turn(tmp_path):
    from evaluation.report import turn_of, write_summary

    turns = (-110.0, -30.0, 0.0, 85.0)
    rows = [dict(ROW, map="test-five-arm", seed=i, turn_deg=turns[i % 4], success=i % 4 != 0,
                 outcome="timeout" if i % 4 == 0 else "success", time_to_goal=None if i % 4 == 0 else 20.0,
                 time=120.0, building_collisions=0, ped_collisions=0) for i in range(8)]
    assert [turn_of(r) for r in rows[:4]] == ["right", "ahead", "ahead", "left"]
    md = write_summary(rows, tmp_path)[0].read_text()
    per_turn = md.split("## Per turn")[1]
    assert "| test, right | p | s | 2 | 0.000 ± 0.000 | 0.000 ± 0.000 |" in per_turn
    assert "| test, ahead | p | s | 4 |" in per_turn and "| test, left | p | s | 2 |" in per_turn
    old = [{k: v for k, v in r.items() if k != "turn_deg"} for r in rows]  # rows from before turn_deg
    assert turn_of(old[0]) is None and "## Per turn" not in write_summary(old, tmp_path)[0].read_text()


def test_turns_keeps_the_first_drives_that_turn_so():
    import argparse
    import math

    from letsdrive_plugin.runs.options import add_batch_arguments, batch_jobs
    from letsdrive_plugin.sim.world import World
    from sumo_scenarios import load_scenario

    def jobs(*argv):
        p = argparse.ArgumentParser()
        add_batch_arguments(p)
        return batch_jobs(p.parse_args(["--maps", "train", *argv]), ["nh-porca"], None)

    right = jobs("--episodes", "6", "--turns", "right")
    assert len(right) == 6
    for job in right:  # the drive itself turns right
        world = World(load_scenario(job.spec), job.seed, mirror="none")
        assert math.degrees(world.turn) < -40.0
        world.close()
    every = jobs("--episodes", str(right[-1].seed + 1))
    others = jobs("--episodes", "20", "--turns", "ahead,left")
    assert {j.seed for j in right}.isdisjoint(j.seed for j in others)
    assert {j.seed for j in right} | {j.seed for j in others if j.seed <= right[-1].seed} == {j.seed for j in every}


def test_the_paper_claims_compare_planners_on_the_drives_they_share():
    """LeTS-Drive against the expert on four shared drives (and one only it ran): safer, 0.75 x
    the expert's time where both arrived, fewer brakes; a trial-budget row does not count."""
    from evaluation.claims import check_claims

    def drive(planner, seed, collision=False, time=20.0, decel=3, **extra):
        return dict(ROW, map="cross-10", planner=planner, seed=seed, collision=collision, success=True,
                    time_to_goal=time, decelerations=decel, **extra)

    rows = [drive("lets-drive", s, time=15.0, decel=1) for s in range(5)]
    rows += [drive("decoupled-pomdp", s, collision=s == 0) for s in range(4)]
    rows += [drive("decoupled-pomdp", 9, planner_config={"trials": 10})]
    claims = {c.text.split(" (")[0]: c for c in check_claims(rows, "train")}
    assert claims["LeTS-Drive is as safe as the Decoupled expert"].verdict == "holds"
    assert claims["LeTS-Drive is as safe as the Decoupled expert"].ours.endswith("0.250 ± 0.217 (n = 4)")
    ratio = claims["LeTS-Drive reaches the goal in <= 0.8 x the Decoupled expert's time"]
    assert ratio.verdict == "holds" and ratio.ours.startswith("0.75") and ratio.paper == "0.69"
    assert claims["LeTS-Drive collision rate <= 0.01"].verdict == "holds"
    assert claims["LeTS-Drive is safer and arrives as often as LeTS-Drive-Imitation"].verdict == "not run"
    rows += [drive("lets-drive-prior", 0, collision=True), drive("lets-drive-value", 1)]
    claims = {c.text.split(" (")[0]: c for c in check_claims(rows, "train")}
    prior = claims["LeTS-Drive is safer and arrives as often as its prior-only ablation"]
    assert (prior.verdict, prior.paper) == ("holds", "-") and "0.000 ± 0.000 vs 1.000 ± 0.000 (n = 1)" in prior.ours
    assert claims["LeTS-Drive is safer and arrives as often as its value-only ablation"].verdict == "holds"
    rows.append(drive("lets-drive", 5, collision=True))
    assert {c.text: c.verdict for c in check_claims(rows, "train")}["LeTS-Drive collision rate <= 0.01"] == "fails"


def die_once(job):
    """Kills its worker the first time it sees job 3 (a marker file remembers)."""
    marker, value = job
    if value == 3 and not os.path.exists(marker):
        open(marker, "w").close()
        os._exit(1)
    return value * 10


def always_die(job):
    os._exit(1)


def test_pool_survives_a_killed_worker(tmp_path):
    marker = str(tmp_path / "died")
    jobs = [(marker, v) for v in range(6)]
    results = dict(LocalPoolExecutor(workers=2).imap_unordered(die_once, jobs))
    assert {job[1]: r for job, r in results.items()} == {v: v * 10 for v in range(6)}
    assert os.path.exists(marker)


def test_a_job_that_always_kills_its_worker_is_reported(tmp_path):
    out = list(LocalPoolExecutor(workers=1, retries=1).imap_unordered(always_die, [1]))
    assert len(out) == 1 and isinstance(out[0][1], WorkerDied)


def drive_or_break_sumo(job):
    """A drive whose SUMO refuses to start for seed 1 (libsumo fails inside the worker)."""
    from evaluation.runner import run_episode

    if job.seed == 1:
        return job.row(job.run(sumo_args=("--no-such-option", "1")))
    return run_episode(job)


def test_a_sumo_failure_inside_a_worker_fails_that_drive_with_its_reason(tmp_path, capsys):
    from letsdrive_plugin.runs.jobs import make_jobs, run_jobs
    from sumo_scenarios import get_map

    jobs = make_jobs([get_map("cross-10")], ["nh-porca"], 3, max_time=2.0)
    store = EpisodeStore(tmp_path / "episodes.jsonl")
    rows = run_jobs(jobs, drive_or_break_sumo, store, workers=2, progress=False)
    assert sorted(r["seed"] for r in rows) == [0, 2]  # the others finished; the batch did not hang
    err = capsys.readouterr().err
    assert "failed: map=cross-10 planner=nh-porca seed=1" in err and "TraCIException" in err
    # Not stored, so a rerun drives it again (here: with SUMO working).
    from evaluation.runner import run_episode

    assert sorted(r["seed"] for r in run_jobs(jobs, run_episode, store, progress=False)) == [0, 1, 2]


def test_killed_evaluation_resumes_without_losing_or_repeating_drives(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "letsdrive_plugin.cli", "evaluate", "--maps", "cross-10,t-08", "--episodes", "8",
           "--workers", "2", "--mirror", "none", "--out", str(out), "--no-progress"]
    log = out / "episodes.jsonl"
    before = kill_when_rows(cmd, log)
    assert 2 <= len(before) < 8
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = [json.loads(l) for l in log.read_text().splitlines()]
    assert sorted(r["seed"] for r in rows) == list(range(8))  # each drive exactly once
    for old in before:  # finished drives were kept, not rerun
        assert old in rows
    assert "| train | nh-porca | peds=30,max_time=120 | 8 |" in (out / "summary.md").read_text()
    # Any row is reproduced by a single drive with its seed.
    from letsdrive_plugin.sim.drive import DriveConfig, run_drive

    row = rows[3]
    again = run_drive(DriveConfig(map=row["map"], planner=row["planner"], seed=row["seed"], mirror="none")).row()
    for key in ("outcome", "time", "decelerations", "ped_collisions", "path_length", "start_arm", "goal_arm"):
        assert again[key] == row[key]


def test_trajectory_files_hold_the_recorded_drive(cli, tmp_path):
    import numpy as np

    proc = cli("evaluate", "--maps", "t-08", "--episodes", "1", "--max-time", "5", "--mirror", "none",
               "--trajectories", "--no-progress", "--out", tmp_path)
    assert proc.returncode == 0, proc.stderr
    row = json.loads((tmp_path / "episodes.jsonl").read_text())
    data = np.load(row["trajectory"])
    assert data["car"].shape == (len(data["t"]), 4) and data["ped_pos"].shape[1:] == (30, 2)
    assert data["t"][-1] == pytest.approx(row["time"])
    # ... and animate without driving again.
    gif = tmp_path / "again.gif"
    proc = cli("render", tmp_path, "--seed", "0", "-o", gif, "--fps", "5")
    assert proc.returncode == 0 and proc.stdout == "", proc.stderr
    from PIL import Image

    with Image.open(gif) as im:
        assert im.n_frames == len(range(0, len(data["t"]), 2)) + (len(data["t"]) - 1) % 2
    missing = cli("render", tmp_path, "--seed", "7", "-o", gif)
    assert missing.returncode == 2 and "no drive with seed 7" in missing.stderr


def _children(pid: int) -> set[int]:
    out = set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as f:
                    if int(f.read().rsplit(")", 1)[1].split()[1]) == pid:
                        out.add(int(entry))
            except (OSError, IndexError, ValueError):
                pass
    return out


def _alive(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc and PR_SET_PDEATHSIG")
def test_killing_the_runner_leaves_no_orphaned_workers(tmp_path):
    cmd = [sys.executable, "-m", "letsdrive_plugin.cli", "evaluate", "--maps", "cross-10", "--episodes", "8",
           "--workers", "2", "--mirror", "none", "--out", str(tmp_path), "--no-progress"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    workers: set[int] = set()
    while time.time() < deadline and len(workers) < 2:
        workers = {c for c in _children(proc.pid) if "spawn_main" in open(f"/proc/{c}/cmdline").read()}
        time.sleep(0.05)
    assert len(workers) >= 2
    os.kill(proc.pid, signal.SIGKILL)  # only the runner
    proc.wait()
    deadline = time.time() + 20
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.1)
    assert not any(_alive(w) for w in workers)


def test_ctrl_c_stops_an_evaluation_in_one_line_and_it_resumes(tmp_path):
    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "letsdrive_plugin.cli", "evaluate", "--maps", "cross-10", "--workers", "2",
           "--max-time", "60", "--mirror", "none", "--no-progress", "--out", str(out), "--episodes"]
    # A terminal's foreground command takes SIGINT; a test run started in the background of a
    # non-interactive shell (as CI may be) inherits SIGINT ignored, so give the command the default.
    proc = subprocess.Popen(cmd + ["400"], start_new_session=True, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    time.sleep(1.5)  # the workers are starting up (importing numpy, numba, SUMO)
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C sends: the whole foreground group
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and "Traceback" not in err, err
    assert "interrupted; rerun the same command to resume" in err
    done = subprocess.run(cmd + ["6"], capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    seeds = [json.loads(line)["seed"] for line in (out / "episodes.jsonl").read_text().splitlines()]
    assert len(seeds) == len(set(seeds)) and set(range(6)) <= set(seeds) and len(seeds) < 400


def test_a_report_compares_runs_beside_the_paper(cli, tmp_path):
    out = tmp_path / "report.md"
    proc = cli("report", "results/train-table", "results/nh-porca-train-dense", "-o", out)
    assert proc.returncode == 0, proc.stderr
    text = out.read_text()
    assert "| train | decoupled-pomdp | peds=30,max_time=120,trials=100 | 100 | 0.010 ± 0.010 | 1.000 ± 0.000 |" in text
    assert "| lets-drive | 0.002 | 0.998 | 29.6 ± 0.41 | 18.2 ± 0.54 |" in text and "Table II, test Map 3" in text
    assert "train-table/summary.png" in text
    assert "| map set, turn | planner |" in text and "| train, right | decoupled-pomdp | peds=30,max_time=120,trials=100 |" in text
    bad = cli("report", tmp_path / "nothing", "-o", out)
    assert bad.returncode == 2 and "not an evaluation folder" in bad.stderr


def test_search_option_sets_the_search_planners_bounds():
    from letsdrive_plugin.planners import make_planner
    from letsdrive_plugin.runs.options import search_modes

    assert search_modes("eager", ["nh-porca", "joint-pomdp"]) == {"joint-pomdp": {"lazy": False}}
    assert search_modes(None, ["joint-pomdp"]) == {}
    assert make_planner("joint-pomdp").config.search.lazy
    assert not make_planner("joint-pomdp", **search_modes("eager", ["joint-pomdp"])["joint-pomdp"]).config.search.lazy


def test_motion_option_sets_the_pedestrians_motion_in_the_tree():
    from letsdrive_plugin.planners import make_planner, planner_options
    from letsdrive_plugin.runs.options import in_tree_motions

    assert in_tree_motions("goal", ["nh-porca", "joint-pomdp"]) == {"joint-pomdp": {"motion_model": "goal"}}
    assert in_tree_motions(None, ["joint-pomdp"]) == {}
    assert make_planner("joint-pomdp").config.motion_model == "porca"
    assert make_planner("joint-pomdp", **planner_options("joint-pomdp", motion="goal")).config.motion_model == "goal"


def test_set_option_reaches_every_planner_of_the_run_and_its_rows():
    import argparse

    from letsdrive_plugin.planners import make_planner
    from letsdrive_plugin.runs.jobs import make_jobs
    from letsdrive_plugin.runs.options import add_batch_arguments, planner_configs
    from sumo_scenarios import resolve_maps

    parser = argparse.ArgumentParser()
    add_batch_arguments(parser)
    args = parser.parse_args(["--set", "puct=0.5,depth=12,lazy=false"])
    configs = planner_configs(args, ["joint-pomdp", "decoupled-pomdp"])
    assert configs["joint-pomdp"] == configs["decoupled-pomdp"] == {"puct": 0.5, "depth": 12, "lazy": False}
    search = make_planner("joint-pomdp", **configs["joint-pomdp"]).config.search
    assert (search.puct, search.depth, search.lazy) == (0.5, 12, False)
    job, = make_jobs(resolve_maps("cross-10"), ["joint-pomdp"], 1, 0, configs)
    assert job.settings.endswith(",depth=12,lazy=0,puct=0.5")  # a row of its own, not the default's


def test_crowd_option_reaches_the_jobs_their_rows_and_replays():
    import argparse

    from evaluation.report import replay_command
    from letsdrive_plugin.runs.options import add_batch_arguments, batch_jobs

    parser = argparse.ArgumentParser()
    add_batch_arguments(parser)
    job, = batch_jobs(parser.parse_args(["--maps", "cross-10", "--episodes", "1", "--crowd", "walk_round_car=true"]),
                      ["nh-porca"], None)
    assert job.crowd == (("walk_round_car", True),)
    assert job.settings == "peds=30,max_time=120,crowd.walk_round_car=1"  # a row of its own
    row = {"map": "cross-10", "planner": "nh-porca", "seed": 0, "settings": job.settings,
           "crowd_config": dict(job.crowd), "planner_config": {}}
    assert replay_command(row) == "letsdrive drive --map cross-10 --planner nh-porca --seed 0 --crowd walk_round_car=true"


def test_value_depth_option_reaches_only_the_planners_with_a_value_net():
    from letsdrive_plugin.runs.options import value_depths
    from sumo_scenarios import UserError

    assert value_depths(5, ["nh-porca", "lets-drive", "lets-drive-prior"]) == {"lets-drive": {"value_depth": 5}}
    assert value_depths(None, ["lets-drive"]) == {}
    for depth, planners in ((5, ["joint-pomdp"]), (-1, ["lets-drive"])):
        with pytest.raises(UserError, match="--value-depth"):
            value_depths(depth, planners)


def test_failures_list_each_failed_drive_with_where_it_ended_and_its_replay():
    from evaluation.report import failures_markdown

    base = {"planner": "lets-drive", "map": "test-five-arm", "settings": "peds=30,max_time=120,wall_front=3.7",
            "planner_config": {"wall_front": 3.7}, "building_collisions": 0, "ped_collisions": 0, "time": 120.0}
    rows = [{**base, "seed": 1, "success": True, "collision": False, "outcome": "success"},
            {**base, "seed": 2, "success": False, "collision": False, "outcome": "timeout",
             "end_goal_m": 9.25, "end_still_s": 85.0, "end_ped_m": 3.0},
            {**base, "seed": 3, "success": True, "collision": True, "outcome": "success", "ped_collisions": 1,
             "time": 31.0, "settings": "peds=20,max_time=60", "planner_config": {},
             "ped_contacts": [{"time": 12.3, "car_speed": 0.42, "side": "left", "ped_speed": 1.2,
                               "ped_closing": 1.1, "car_closing": 0.05}]}]
    lines = [line for line in failures_markdown(rows) if line.startswith("| lets-drive")]
    assert len(lines) == 2 and "2 of 3 drives" in "\n".join(failures_markdown(rows))
    assert "| 2 | timeout | 0 / 0 | 120.0 | 9.2 | 85.0 | 3.0 |" in lines[1]
    assert "`letsdrive drive --map test-five-arm --planner lets-drive --seed 2 --set wall_front=3.7`" in lines[1]
    assert "| 3.0 | - | `letsdrive" in lines[1]
    assert "| left, car 0.4 m/s; closing: car 0.1, pedestrian 1.1 m/s |" in lines[0]
    assert "| - | - | - |" in lines[0] and "--seed 3 --peds 20 --max-time 60`" in lines[0]
