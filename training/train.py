"""Network training (paper §IV-B): imitate the expert's steering and acceleration and learn the
value of its drives, on a dataset from :mod:`training.collect` or on the union of several
(the expert's drives and the guided planner's own, whose states the expert never visits: a
turn overshot, a car stranded).

The nets see each sample's history images and, where the architecture takes it, the car's
speed at the decision.  Losses as the authors' (``authors-code-facts.md`` §3.2): cross-entropy on the 14 steering
classes, cross-entropy on the three accelerations, mean squared error on the value / 10; total
(2 steer + accel + value) / 4.  Adam, the learning rate cut by 0.3 when the validation loss
stalls for two epochs, early stopping after ``patience`` epochs without improvement.  The
validation split is by drive, never by sample.  Only collision-free drives, as the authors,
unless ``collision_free=False``.  ``balance_accel`` weights the acceleration classes by the
inverse of their frequency in the training split (the expert maintains speed in about 60 % of
its decisions and decelerates in under 20 %: unweighted, the argmax policy never brakes).
``augment`` turns each training sample by one of the square's eight symmetries (rotations by
90 degrees, each mirrored or not), drawn per sample: the window is the map square centred on
the map, so a turned image is exactly the sample of the turned map, with the same speed,
acceleration and value and, when mirrored, the opposite steering.  ``anchor="ego"`` trains on
car-anchored images (:meth:`HistoryLayout.ego`), drawn again from the samples' recorded
histories; there the car always heads up, so ``augment`` mirrors left-right only.  ``init``
starts from a checkpoint's weights instead of fresh ones (one turn of the planning-learning
loop: the shipped net fine-tuned on the expert's drives and the guided planner's own); it must
be of the architecture trained and drawn in the layout trained on.  ``value_data`` folders train
the value head alone: their drives' returns are labels for the value net (the return of the
planner that drove them: LeTS-Drive's own, where the value net serves), while the policy heads
go on imitating the expert of ``data`` rather than the search's choices.

An output folder holds the best epoch's checkpoint (``model.pt`` + ``manifest.json``,
:mod:`letsdrive_plugin.nets.checkpoint`), ``metrics.csv`` (one row per epoch), ``curves.png``
and ``last.pt``, the state to resume from: rerunning the same command continues after the last
finished epoch.  With the same seed and data, training is deterministic.
"""
from __future__ import annotations

import csv
import hashlib
import json
import math
import os
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from letsdrive_plugin.nets.heads import STEER_BINS
from sumo_scenarios import UserError

from .dataset import dataset_layout, drives_of, folders, images_in, load_samples

METRICS = ("epoch", "train_loss", "val_loss", "val_steer_acc", "val_accel_acc", "val_value_mae", "lr", "seconds")


def dataset_hash(roots: Path | Sequence[Path]) -> str:
    """sha256 of the datasets' manifests and drive indexes, folder by folder (what identifies
    their samples)."""
    h = hashlib.sha256()
    for root in folders(roots):
        for name in ("manifest.json", "episodes.jsonl"):
            h.update((root / name).read_bytes())
    return h.hexdigest()


def split_by_drive(drives: list[tuple], val_fraction: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Sample indices of the training and validation drives (at least one drive each);
    ``drives`` names each sample's drive (:func:`~training.dataset.drives_of`)."""
    unique = sorted(set(drives))
    if len(unique) < 2:
        raise UserError("training needs at least two drives (one to validate on)")
    order = np.random.default_rng(seed).permutation(len(unique))
    n_val = min(max(1, int(round(val_fraction * len(unique)))), len(unique) - 1)
    val = {unique[i] for i in order[:n_val]}
    is_val = np.array([d in val for d in drives])
    return np.flatnonzero(~is_val), np.flatnonzero(is_val)


def anchored(drawn, anchor: str | None):
    """The layout to train in: the dataset's (``drawn``) with ``anchor`` None or its own, else
    the same pictures car-anchored (:meth:`HistoryLayout.ego`)."""
    from dataclasses import replace

    from letsdrive_plugin.features.raster import ANCHORS, HistoryLayout

    if anchor is None or anchor == drawn.anchor:
        return drawn
    if anchor != "ego":
        raise UserError(f"--anchor {anchor!r}: a {drawn.anchor}-anchored dataset trains as it is or with "
                        f"--anchor ego (anchors: {', '.join(ANCHORS)})")
    return replace(drawn, anchor="ego", centre=HistoryLayout.ego().centre)


def symmetric(images, steer, rng, torch, turns: bool = True):
    """The batch (B, C, S, S) with each image turned by one of the square's eight symmetries
    (k quarter turns counter-clockwise, then a left-right mirror or not), and its steering
    classes (B,), mirrored where the image is; with ``turns`` False only mirrored or not."""
    pick = torch.randint(0, 8, (len(images),), generator=rng)
    if not turns:
        pick -= pick % 4
    out, classes = images.clone(), steer.clone()
    for g in range(1, 8):
        rows = pick == g
        if rows.any():
            x = torch.rot90(images[rows], g % 4, dims=(2, 3))
            if g >= 4:
                x = torch.flip(x, dims=(3,))
                classes[rows] = STEER_BINS - 1 - steer[rows]
            out[rows] = x
    return out, classes


def _losses(net, images, speed, steer, accel, value, imitate, torch, accel_weights=None):
    """The total loss and the heads' outputs; ``imitate`` (B,) bool marks the samples whose
    steering and acceleration are labels (the others train the value alone)."""
    s, a, v = net(images, speed)
    ce = torch.nn.functional.cross_entropy
    w = imitate.float()
    aw = w if accel_weights is None else w * accel_weights[accel]
    parts = ((ce(s, steer, reduction="none") * w).sum() / w.sum().clamp(min=1),
             (ce(a, accel, weight=accel_weights, reduction="none") * w).sum() / aw.sum().clamp(min=1e-9),
             torch.mean((v - value) ** 2))
    return (2 * parts[0] + parts[1] + parts[2]) / 4, (s, a, v)


def initial_weights(net, arch: str, folder: str | Path, layout) -> tuple:
    """``net``'s architecture with a checkpoint's weights (``folder``, or ``"shipped"`` for the
    package's), and the record naming them (folder and the SHA-256 of its ``model.pt``); one
    error line if the checkpoint is of another architecture or was trained on other images."""
    from letsdrive_plugin.nets.checkpoint import load_checkpoint
    from letsdrive_plugin.nets.runtime import SHIPPED, file_sha256

    folder = SHIPPED if str(folder) == "shipped" else Path(folder)
    loaded, manifest = load_checkpoint(folder, layout)
    if loaded.config != net.config:
        raise UserError(f"--init {folder} is a {manifest.get('training', {}).get('arch', 'different')} net, "
                        f"not --arch {arch}; pass its --arch")
    return loaded.train(), {"path": str(folder), "model_pt": file_sha256(folder / "model.pt")}


def plot_curves(rows: list[dict], path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    epochs = [r["epoch"] for r in rows]
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(10, 3.8))
    ax1.plot(epochs, [r["train_loss"] for r in rows], label="train")
    ax1.plot(epochs, [r["val_loss"] for r in rows], label="validation")
    ax1.set(xlabel="epoch", ylabel="loss", title="(2 steer + accel + value) / 4")
    ax1.legend()
    ax2.plot(epochs, [r["val_steer_acc"] for r in rows], label="steering top-1")
    ax2.plot(epochs, [r["val_accel_acc"] for r in rows], label="acceleration top-1")
    ax2.set(xlabel="epoch", ylabel="validation accuracy", ylim=(0, 1))
    ax2.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def train(data: Path | Sequence[Path], out: Path, arch: str = "tiny", epochs: int = 50, batch: int = 128, lr: float = 1e-3,
          seed: int = 0, val_fraction: float = 0.1, patience: int = 5, collision_free: bool = True,
          threads: int = 1, progress: bool = True, balance_accel: bool = False, augment: bool = False,
          anchor: str | None = None, init: str | Path | None = None,
          value_data: Path | Sequence[Path] = ()) -> dict:
    """Train (or resume) a net on one dataset folder or the union of several (and the values
    of ``value_data``'s drives); returns the best epoch's metrics."""
    import torch
    from tqdm import tqdm

    from letsdrive_plugin.nets.architectures import make_net
    from letsdrive_plugin.nets.checkpoint import save_checkpoint
    from letsdrive_plugin.nets.heads import VALUE_SCALE

    if epochs < 1 or batch < 1 or not lr > 0 or not 0 < val_fraction < 1 or patience < 1 or threads < 1:
        raise UserError("--epochs, --batch, --patience, --workers >= 1, --lr > 0, validation fraction in (0, 1)")
    data, value_data, out = folders(data), folders(value_data), Path(out)
    everything = data + value_data
    drawn = dataset_layout(everything)
    layout = anchored(drawn, anchor)
    samples = load_samples(everything, collision_free=collision_free)
    digest = dataset_hash(everything)  # after the folders are known to be datasets
    train_idx, val_idx = split_by_drive(drives_of(samples), val_fraction, seed)
    torch.set_num_threads(threads)
    torch.manual_seed(seed)
    images = torch.from_numpy(images_in(samples, drawn, layout).astype(np.float32))
    speed = torch.from_numpy(samples["speed"].astype(np.float32))
    steer = torch.from_numpy(samples["steer_bin"].astype(np.int64))
    accel = torch.from_numpy(samples["acc_id"].astype(np.int64))
    imitate = torch.from_numpy(samples["source"] < len(data))
    value = torch.from_numpy(samples["value"].astype(np.float32) / VALUE_SCALE)
    weights = None
    if balance_accel:
        t = torch.from_numpy(train_idx)
        counts = torch.bincount(accel[t][imitate[t]], minlength=3).clamp(min=1).float()
        weights = counts.sum() / (len(counts) * counts)
    net = make_net(arch)
    start_from = None
    if init is not None:
        net, start_from = initial_weights(net, arch, init, layout)
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.ReduceLROnPlateau(opt, factor=0.3, patience=2, threshold=1e-2)
    out.mkdir(parents=True, exist_ok=True)
    state_file, metrics_file = out / "last.pt", out / "metrics.csv"
    rows, best, start, stale = [], None, 1, 0
    rng = torch.Generator().manual_seed(seed)
    if state_file.exists():
        state = torch.load(state_file, weights_only=False)
        if (state["arch"], state.get("config"), state["dataset"], state.get("balance_accel", False),
                state.get("augment", False), state.get("anchor", "world"), state.get("init"),
                state.get("value_only", 0)) != (
                arch, asdict(net.config), digest, balance_accel, augment, layout.anchor, start_from, len(value_data)):
            raise UserError(f"{out} holds a run of another architecture, dataset or loss; use a new --out")
        net.load_state_dict(state["net"])
        opt.load_state_dict(state["opt"])
        sched.load_state_dict(state["sched"])
        rng.set_state(state["rng"])
        rows, best, stale, start = state["rows"], state["best"], state["stale"], state["epoch"] + 1
    info = {"dataset": {"path": ", ".join(map(str, data)), "value_only": [str(f) for f in value_data],
                        "hash": digest, "samples": len(steer), "imitation_samples": int(imitate.sum()),
                        "train_samples": len(train_idx), "val_samples": len(val_idx),
                        "collision_free": collision_free},
            "training": {"arch": arch, "batch": batch, "lr": lr, "seed": seed, "val_fraction": val_fraction,
                         "epochs": epochs, "patience": patience, "balance_accel": balance_accel,
                         "augment": augment, "anchor": layout.anchor, "init": start_from}}
    for epoch in range(start, epochs + 1):
        if stale >= patience:
            break
        t0 = time.perf_counter()
        net.train()
        order = torch.from_numpy(train_idx)[torch.randperm(len(train_idx), generator=rng)]
        total, count = 0.0, 0
        bar = tqdm(range(0, len(order), batch), desc=f"epoch {epoch}/{epochs}", disable=not progress,
                   file=sys.stderr, leave=False, dynamic_ncols=True)
        for i in bar:
            b = order[i:i + batch]
            x, classes = (symmetric(images[b], steer[b], rng, torch, turns=layout.anchor == "world") if augment
                          else (images[b], steer[b]))
            loss, _ = _losses(net, x, speed[b], classes, accel[b], value[b], imitate[b], torch, weights)
            opt.zero_grad()
            loss.backward()
            opt.step()
            total += loss.item() * len(b)
            count += len(b)
        net.eval()
        with torch.no_grad():
            v = torch.from_numpy(val_idx)
            val_loss, (s, a, pv) = _losses(net, images[v], speed[v], steer[v], accel[v], value[v], imitate[v], torch,
                                           weights)
            m = imitate[v]
        row = {"epoch": epoch, "train_loss": total / count, "val_loss": float(val_loss),
               "val_steer_acc": float((s.argmax(1) == steer[v])[m].float().mean()),
               "val_accel_acc": float((a.argmax(1) == accel[v])[m].float().mean()),
               "val_value_mae": float((pv - value[v]).abs().mean()) * VALUE_SCALE,
               "lr": opt.param_groups[0]["lr"], "seconds": time.perf_counter() - t0}
        sched.step(row["val_loss"])
        rows.append(row)
        if best is None or row["val_loss"] < best["val_loss"] - 1e-9:
            best, stale = row, 0
            save_checkpoint(net, out, layout, metrics=best, **info)
        else:
            stale += 1
        tmp = out / "last.pt.tmp"
        torch.save({"arch": arch, "config": asdict(net.config), "dataset": info["dataset"]["hash"], "balance_accel": balance_accel,
                    "augment": augment, "anchor": layout.anchor, "init": start_from, "value_only": len(value_data),
                    "net": net.state_dict(), "opt": opt.state_dict(),
                    "sched": sched.state_dict(), "rng": rng.get_state(), "rows": rows, "best": best, "stale": stale,
                    "epoch": epoch}, tmp)
        os.replace(tmp, state_file)
        with open(metrics_file, "w", newline="") as f:
            w = csv.DictWriter(f, METRICS)
            w.writeheader()
            w.writerows(rows)
        plot_curves(rows, out / "curves.png")
        if progress:
            print(f"epoch {epoch}: train {row['train_loss']:.4f} val {row['val_loss']:.4f} "
                  f"steer {row['val_steer_acc']:.3f} accel {row['val_accel_acc']:.3f} "
                  f"value MAE {row['val_value_mae']:.2f}", file=sys.stderr)
    if best is None or not math.isfinite(best["val_loss"]):
        raise UserError("training produced no usable epoch")
    return {"best": best, "epochs_run": len(rows), "out": str(out), **info}


def main_args(p) -> None:
    p.add_argument("--data", required=True, nargs="+",
                   help="dataset folder written by letsdrive collect; several train on their union")
    p.add_argument("--out", required=True, help="checkpoint folder (model.pt, manifest.json, metrics.csv, curves.png)")
    p.add_argument("--arch", default="tiny", help="network architecture (letsdrive bench nets --arch NAME)")
    p.add_argument("--epochs", type=int, default=50, help="most epochs (default 50)")
    p.add_argument("--batch", type=int, default=128, help="samples per step (default 128)")
    p.add_argument("--lr", type=float, default=1e-3, help="Adam's learning rate (default 1e-3)")
    p.add_argument("--seed", type=int, default=0, help="seed of the split, the initial weights and the batches")
    p.add_argument("--patience", type=int, default=5, help="epochs without a better validation loss before stopping")
    p.add_argument("--all-drives", action="store_true", help="train on drives with collisions too")
    p.add_argument("--balance-accel", action="store_true",
                   help="weight the acceleration classes by their inverse frequency (the argmax policy then brakes)")
    p.add_argument("--augment", action="store_true",
                   help="turn each training sample by one of the map square's eight symmetries (mirrors flip the steering)")
    p.add_argument("--anchor", choices=("world", "ego"), default=None,
                   help="what holds the images' window still: the map (the dataset's, the RSS paper's) or the car "
                        "at the decision, heading up (drawn again from the recorded histories)")
    p.add_argument("--value-data", nargs="+", default=[], metavar="DIR",
                   help="dataset folders whose drives train the value head alone (e.g. LeTS-Drive's own drives)")
    p.add_argument("--init", default=None, metavar="CKPT_DIR",
                   help="start from this checkpoint's weights (or 'shipped': the package's) instead of fresh ones")
    p.add_argument("--workers", type=int, default=1, help="torch threads (default 1)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar and no per-epoch line on stderr")


def run(args) -> int:
    from letsdrive_plugin.nets.architectures import ARCHS

    if args.arch not in ARCHS:
        raise UserError(f"--arch {args.arch!r}: choose from {', '.join(ARCHS)}")
    result = train([Path(d) for d in args.data], Path(args.out), args.arch, args.epochs, args.batch, args.lr, args.seed,
                   patience=args.patience, collision_free=not args.all_drives, threads=args.workers,
                   progress=not args.no_progress, balance_accel=args.balance_accel,
                   augment=args.augment, anchor=args.anchor, init=args.init,
                   value_data=[Path(d) for d in args.value_data])
    print(json.dumps(result))
    return 0
