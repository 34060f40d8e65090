"""Checkpoints: a folder with ``model.pt`` (the state dict) and ``manifest.json`` (the
architecture and its configuration, the image layout and channel names the net was trained
on, the value scale, the dataset's hash and size, the best epoch's metrics, the package
version).  Loading checks the manifest against the planner's image layout; every failure is
one :class:`CheckpointError` line saying what is wrong."""
from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

import torch

from sumo_scenarios import UserError

from .. import package_version
from ..features.raster import HistoryLayout
from .architectures import DriveNet, NetConfig
from .heads import VALUE_SCALE

FORMAT = "letsdrive-checkpoint-1"
SHIPPED = Path(__file__).parent / "checkpoints" / "default"


class CheckpointError(UserError):
    """A checkpoint is missing, corrupt, or made for other images."""


def layout_record(layout: HistoryLayout) -> dict:
    return {**asdict(layout), "centre": list(layout.centre), "channels": layout.channels,
            "channel_names": layout.channel_names()}


def save_checkpoint(net: DriveNet, folder: Path, layout: HistoryLayout = HistoryLayout(), **extra) -> Path:
    """Write ``net`` and its manifest (plus ``extra`` entries: dataset, metrics, ...)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    tmp = folder / "model.pt.tmp"
    torch.save(net.state_dict(), tmp)
    tmp.replace(folder / "model.pt")
    manifest = {"format": FORMAT, "config": asdict(net.config), "layout": layout_record(layout),
                "value_scale": VALUE_SCALE, "version": package_version(), **extra}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True))
    return folder


def load_checkpoint(folder: str | Path | None = None, layout: HistoryLayout = HistoryLayout()) -> tuple[DriveNet, dict]:
    """The net (in eval mode) and manifest of a checkpoint folder (default: the one shipped
    with the package), checked against ``layout``."""
    folder = Path(folder) if folder is not None else SHIPPED
    where = f"checkpoint {folder}"
    if folder == SHIPPED and not (folder / "manifest.json").exists():
        raise CheckpointError("no trained checkpoint ships with this version yet; train one with "
                              "`letsdrive train` and pass it with --checkpoint DIR")
    try:
        manifest = json.loads((folder / "manifest.json").read_text())
    except FileNotFoundError:
        raise CheckpointError(f"{where}: no manifest.json (a checkpoint folder holds model.pt and manifest.json)") from None
    except (OSError, ValueError) as exc:
        raise CheckpointError(f"{where}: manifest.json is unreadable ({exc})") from None
    if manifest.get("format") != FORMAT:
        raise CheckpointError(f"{where}: format {manifest.get('format')!r}, expected {FORMAT!r}")
    want = layout_record(layout)
    got = manifest.get("layout", {})
    diff = sorted(k for k in want if got.get(k) != want[k])
    if diff:
        raise CheckpointError(f"{where}: trained on other images ({', '.join(f'{k}={got.get(k)!r}' for k in diff)}; "
                              f"the planner draws {', '.join(f'{k}={want[k]!r}' for k in diff)})")
    try:
        config = NetConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in manifest["config"].items()})
        net = DriveNet(config, layout.size)
        net.load_state_dict(torch.load(folder / "model.pt", map_location="cpu", weights_only=True))
    except FileNotFoundError:
        raise CheckpointError(f"{where}: no model.pt") from None
    except (KeyError, TypeError, ValueError, RuntimeError, EOFError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(f"{where}: model.pt does not load into its manifest's architecture ({first})") from None
    except Exception as exc:  # torch raises pickle errors of several kinds on corrupt files
        raise CheckpointError(f"{where}: model.pt is corrupt ({type(exc).__name__})") from None
    return net.eval(), manifest
