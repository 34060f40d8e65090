"""``letsdrive score``: how well a checkpoint imitates the expert on drives it did not train on.

Training reports one number per head on its validation drives; this asks where those numbers
come from.  The held-out drives are the checkpoint's own validation split when it was trained
on this dataset (same hash: the split is rebuilt from the seed and fraction in its manifest),
else every drive.  Scores are given per band of the car's speed at the decision (a net that
cannot tell the car's heading or motion from its images would lose steering at a standstill)
and, apart, on the decisions whose car was off its path (the states a search's swerves reach),
with steering within one 5-degree bin beside the exact class (a neighbouring bin steers 5
degrees off), and, apart, the value on the drives with a collision, which training
leaves out of the value labels as the authors did: a search that bounds its new nodes with a
value net learned from safe drives alone is told nothing of a crash beyond its leaves.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from .dataset import dataset_layout, drives_of, images_in, load_samples
from .train import dataset_hash, split_by_drive

SPEED_BANDS = ((0.0, 0.05), (0.05, 0.5), (0.5, 1.0), (1.0, float("inf")))  # m/s; [lo, hi)
OFF_PATH = 0.5  # m from the intended path; the expert's drives stay within about 0.3 m
CHUNK = 2048  # samples per forward pass (9 x 32 x 32 float32 images: 75 MB)


def held_out(samples: dict[str, np.ndarray], manifest: dict, same_data: bool) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices of the held-out collision-free drives and of the drives with a
    collision: the checkpoint's validation split of the drives it trained on when
    ``same_data``, else every drive."""
    collided = samples["collision"]
    if not same_data:
        return np.flatnonzero(~collided), np.flatnonzero(collided)
    trained_on = ~collided if manifest["dataset"].get("collision_free", True) else np.ones_like(collided)
    subset = np.flatnonzero(trained_on)
    training = manifest["training"]
    drives = drives_of(samples)
    _, val = split_by_drive([drives[i] for i in subset], training["val_fraction"], training["seed"])
    held = np.zeros_like(collided)
    held[subset[val]] = True
    held |= ~trained_on
    return np.flatnonzero(held & ~collided), np.flatnonzero(held & collided)


def predict(net, samples: dict[str, np.ndarray], idx: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Steering class, acceleration class and value (reward units) of samples ``idx``."""
    import torch

    from letsdrive_plugin.nets.heads import VALUE_SCALE

    out = [], [], []
    with torch.no_grad():
        for i in range(0, len(idx), CHUNK):
            b = idx[i:i + CHUNK]
            s, a, v = net(torch.from_numpy(samples["images"][b].astype(np.float32)),
                          torch.from_numpy(samples["speed"][b].astype(np.float32)))
            for part, x in zip(out, (s.argmax(1), a.argmax(1), v * VALUE_SCALE)):
                part.append(x.numpy())
    return tuple(np.concatenate(p) if p else np.zeros(0) for p in out)


def path_offsets(samples: dict[str, np.ndarray]) -> np.ndarray:
    """(n,) m from each sample's car (rear axle) to the nearest point of its intended path."""
    car, path, cuts = samples["car_hist"][:, 0, :2], samples["path"], samples["path_offsets"]
    return np.array([np.hypot(*(path[a:b] - xy).T).min() if b > a else 0.0
                     for xy, a, b in zip(car, cuts[:-1], cuts[1:])])


def _scores(samples, idx, steer, accel, value) -> dict:
    if not len(idx):
        return {"samples": 0, **dict.fromkeys(("steer_top1", "steer_within_one_bin", "accel_top1", "value_mae",
                                               "value_label_mean", "value_predicted_mean"))}
    true_steer, label = samples["steer_bin"][idx].astype(int), samples["value"][idx]
    return {"samples": int(len(idx)), "steer_top1": float(np.mean(steer == true_steer)),
            "steer_within_one_bin": float(np.mean(np.abs(steer - true_steer) <= 1)),
            "accel_top1": float(np.mean(accel == samples["acc_id"][idx])),
            "value_mae": float(np.mean(np.abs(value - label))), "value_label_mean": float(np.mean(label)),
            "value_predicted_mean": float(np.mean(value))}


def score(data: Path, checkpoint: str | None = None) -> dict:
    """The checkpoint's scores on ``data``'s held-out drives: ``all``, per speed band and
    ``off_path`` (collision-free drives), ``collision_drives`` (the value there above all)."""
    from letsdrive_plugin.nets.checkpoint import load_checkpoint
    from letsdrive_plugin.nets.runtime import checkpoint_layout

    data = Path(data)
    net, manifest = load_checkpoint(checkpoint)
    samples = load_samples(data)
    samples["images"] = images_in(samples, dataset_layout(data), checkpoint_layout(manifest))
    same_data = manifest["dataset"]["hash"] == dataset_hash(data)
    safe, crashed = held_out(samples, manifest, same_data)
    steer, accel, value = predict(net, samples, safe)
    speed = samples["speed"][safe]
    bands = {}
    for lo, hi in SPEED_BANDS:
        m = (speed >= lo) & (speed < hi)
        bands[f"[{lo:g}, {hi:g})"] = _scores(samples, safe[m], steer[m], accel[m], value[m])
    off = path_offsets(samples)[safe] > OFF_PATH
    return {"checkpoint": str(checkpoint or "shipped"), "data": str(data), "held_out": "validation drives" if same_data
            else "every drive (another dataset)", "all": _scores(samples, safe, steer, accel, value),
            "speed_bands_m_s": bands, "off_path": _scores(samples, safe[off], steer[off], accel[off], value[off]),
            "collision_drives": _scores(samples, crashed, *predict(net, samples, crashed))}


def markdown(result: dict) -> str:
    head = ("samples", "steer_top1", "steer_within_one_bin", "accel_top1", "value_mae", "value_label_mean",
            "value_predicted_mean")
    rows = [("all", result["all"]), *((f"speed {k} m/s", v) for k, v in result["speed_bands_m_s"].items()),
            (f"car > {OFF_PATH:g} m off its path", result["off_path"]),
            ("drives with a collision", result["collision_drives"])]

    def cell(x):
        return "-" if x is None else (str(x) if isinstance(x, int) else f"{x:.3f}")

    lines = [f"{result['checkpoint']} on {result['data']} ({result['held_out']})", "",
             "| samples of | " + " | ".join(head) + " |", "|---" * (len(head) + 1) + "|"]
    lines += [f"| {name} | " + " | ".join(cell(s[h]) for h in head) + " |" for name, s in rows]
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    from sumo_scenarios.errors import ArgumentParser

    p = ArgumentParser(prog="letsdrive score", description="Score a checkpoint on a dataset's held-out drives.")
    p.add_argument("--data", required=True, help="dataset folder written by letsdrive collect")
    p.add_argument("--checkpoint", default=None, metavar="DIR", help="checkpoint folder (default: the shipped one)")
    p.add_argument("--json", action="store_true", help="one JSON object instead of a markdown table")
    args = p.parse_args(argv)
    import torch

    torch.set_num_threads(1)
    result = score(Path(args.data), args.checkpoint)
    print(json.dumps(result) if args.json else markdown(result), file=sys.stdout)
    return 0
