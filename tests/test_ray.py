"""Batch runs on Ray give the rows the local pool gives, for the same seeds."""
import json

import pytest

pytest.importorskip("ray")

TIMING = ("decision_ms_mean", "decision_ms_p95", "wall_s", "cpu_s")


def _rows(path):
    rows = [json.loads(line) for line in path.read_text().splitlines()]
    return sorted(({k: v for k, v in r.items() if k not in TIMING} for r in rows), key=lambda r: r["seed"])


def test_an_evaluation_on_a_local_ray_matches_the_local_pool(cli, tmp_path):
    args = ["evaluate", "--maps", "cross-10,t-08", "--episodes", "2", "--max-time", "5", "--mirror", "none",
            "--workers", "2", "--no-progress"]
    local = cli(*args, "--out", str(tmp_path / "local"))
    on_ray = cli(*args, "--executor", "ray", "--out", str(tmp_path / "ray"))
    assert local.returncode == 0 and on_ray.returncode == 0, on_ray.stderr
    assert _rows(tmp_path / "ray" / "episodes.jsonl") == _rows(tmp_path / "local" / "episodes.jsonl")


def test_a_bad_executor_is_one_error_line(cli, tmp_path):
    proc = cli("evaluate", "--episodes", "1", "--executor", "spark", "--out", str(tmp_path / "x"))
    assert proc.returncode == 2 and "--executor must be" in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
