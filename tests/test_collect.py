"""Expert data collection: labels match the drive, shards resume safely, the committed sample loads."""
import json
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import kill_when_rows

from letsdrive_plugin.driving.rewards import Rewards
from letsdrive_plugin.features.raster import HistoryRaster, history_window
from letsdrive_plugin.nets.heads import steer_bins
from letsdrive_plugin.runs.jobs import EpisodeJob
from sumo_scenarios import UserError, get_map, load_scenario
from training.collect import drive_samples, returns
from training.dataset import dataset_layout, drives_of, load_manifest, load_samples
from training.train import dataset_hash, split_by_drive

SAMPLE = Path(__file__).parent / "data" / "expert-sample"


def test_returns_and_steering_bins():
    assert returns(np.array([-0.1, -0.1, -0.2]), 1.0) == pytest.approx([-0.4, -0.3, -0.2])
    assert returns(np.array([-0.1, -0.1, -0.2]), 0.5) == pytest.approx([-0.1 - 0.05 - 0.05, -0.1 - 0.1, -0.2])
    max_steer = np.radians(35)
    assert list(steer_bins(np.radians([-35, -30.01, 0.0, 34.9, 35]), max_steer)) == [0, 0, 7, 13, 13]


def test_committed_sample_dataset_loads():
    manifest = load_manifest(SAMPLE)
    data = load_samples(SAMPLE)
    n = len(data["step"])
    assert 200 <= n <= 1000 and manifest["planner"] == "decoupled-pomdp"
    assert data["images"].shape == (n, 9, 32, 32)
    assert len(data["path_offsets"]) == n + 1 and data["path_offsets"][-1] == len(data["path"])
    assert set(np.unique(data["acc_id"])) <= {0, 1, 2}
    assert np.all(data["value"] <= data["value_discounted"] + 1e-4)  # rewards are <= 0
    assert len(set(data["map"])) == 12  # every training map


def test_several_datasets_train_as_their_union_with_drives_kept_apart(tmp_path):
    copy = tmp_path / "copy"
    shutil.copytree(SAMPLE, copy)
    one, both = load_samples(SAMPLE), load_samples([SAMPLE, copy])
    n, off = len(one["step"]), both["path_offsets"]
    assert len(both["step"]) == 2 * n and off[-1] == len(both["path"]) == 2 * len(one["path"])
    assert np.array_equal(both["path"][off[n]:off[n + 1]], one["path"][:one["path_offsets"][1]])
    drives = drives_of(both)  # the same map and seed in two folders are two drives
    assert len(set(drives)) == 2 * len(set(drives_of(one)))
    train, val = split_by_drive(drives, 0.5, seed=0)
    assert not {drives[i] for i in train} & {drives[i] for i in val}
    assert dataset_hash([SAMPLE]) == dataset_hash(SAMPLE) != dataset_hash([SAMPLE, copy])
    manifest = json.loads((copy / "manifest.json").read_text())
    manifest["layout"]["size"] = 64
    (copy / "manifest.json").write_text(json.dumps(manifest))
    with pytest.raises(UserError, match="different layouts"):
        dataset_layout([SAMPLE, copy])


def test_a_stored_sample_matches_the_drive_that_produced_it():
    manifest = load_manifest(SAMPLE)
    rows = [json.loads(line) for line in (SAMPLE / "episodes.jsonl").read_text().splitlines()]
    row = min(rows, key=lambda r: r["time"])  # the shortest drive replays fastest
    with np.load(SAMPLE / row["shard"]) as z:
        shard = {k: z[k] for k in z.files}
    job = EpisodeJob(get_map(row["map"]), row["planner"], row["seed"], mirror="none", n_peds=manifest["peds"],
                     max_time=manifest["max_time"], planner_config=tuple(sorted(manifest["planner_config"].items())))
    result = job.run(log_decisions=True)
    assert result.row()["time"] == row["time"] and result.outcome == row["outcome"]
    steps = shard["step"]
    assert np.array_equal(shard["steer"], np.array([result.log[k].steer for k in steps], np.float32))
    assert np.array_equal(shard["accel"], np.array([result.log[k].accel for k in steps], np.float32))
    again = drive_samples(result, manifest["samples_per_drive"], manifest["gamma"])
    for key in ("images", "value", "value_discounted", "path", "car_hist"):
        assert np.array_equal(again[key], shard[key]), key
    # The image is the raster of the drive's own history at that decision.
    raster = HistoryRaster(load_scenario(row["map"]))
    cars = np.stack([d.obs.car for d in result.log])
    peds = np.stack([d.obs.ped_pos for d in result.log])
    k = int(steps[len(steps) // 2])
    c, p = history_window(cars, peds, k, 4)
    i = len(steps) // 2
    path = shard["path"][shard["path_offsets"][i]:shard["path_offsets"][i + 1]]
    assert np.abs(raster.image(c, p, path) - shard["images"][i].astype(np.float32)).max() < 1e-3


def test_a_timed_out_drive_is_charged_its_time_again():
    job = EpisodeJob(get_map("cross-10"), "decoupled-pomdp", 0, mirror="none", max_time=3.0,
                     planner_config=(("trials", 3),))
    result = job.run(log_decisions=True)
    assert result.outcome == "timeout"
    data = drive_samples(result, 1000, 0.9)
    n = len(result.log)
    paid = returns(np.array([Rewards().of_step(d.accel, d.crash_speed) for d in result.log]), 1.0)
    # Every label pays the time limit again: none looks nearly there, the last decision least of all.
    assert data["value"] == pytest.approx(paid - 0.1 * n, abs=1e-4)
    assert data["value"].max() < -0.1 * n
    assert data["value_discounted"][-1] == pytest.approx(paid[-1] - 0.9 * 0.1 * n, abs=1e-4)


def _collect(out, *extra):
    return [sys.executable, "-m", "letsdrive_plugin.cli", "collect", "--maps", "t-12,cross-10", "--episodes", "6",
            "--trials", "3", "--max-time", "6", "--mirror", "none", "--workers", "2", "--out", str(out),
            "--no-progress", *extra]


def test_killed_collection_resumes_without_duplicates(tmp_path):
    out = tmp_path / "data"
    log = out / "episodes.jsonl"
    before = kill_when_rows(_collect(out), log)
    assert 2 <= len(before) < 6
    done = subprocess.run(_collect(out), capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    rows = [json.loads(line) for line in log.read_text().splitlines()]
    assert sorted(r["seed"] for r in rows) == list(range(6))
    for old in before:
        assert old in rows
    assert len(list((out / "shards").rglob("*.npz"))) == 6
    assert not list((out / "shards").rglob("*.tmp.npz"))
    data = load_samples(out)
    assert len(data["step"]) == sum(r["samples"] for r in rows)
    assert json.loads(done.stdout)["samples_per_core_hour"] > 0
    # Other settings in the same folder are refused, in one line.
    bad = subprocess.run(_collect(out, "--samples", "5"), capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "other settings (samples_per_drive: 20 there, 5 now)" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
