"""Checkpoints: a folder with ``model.pt`` (the state dict), ``model.onnx`` (the same net for
ONNX Runtime, what the planners run) and ``manifest.json`` (the architecture and its
configuration, the image layout and channel names the net was trained on, the value scale, the
dataset's hash and size, the best epoch's metrics, the package version, and the SHA-256 of the
``model.pt`` that ``model.onnx`` was exported from).  Loading checks the manifest against the
planner's image layout; every failure is one :class:`CheckpointError` line saying what is
wrong."""
from __future__ import annotations

import io
import json
import warnings
from dataclasses import asdict
from pathlib import Path

import torch

from .. import package_version
from ..features.raster import HistoryLayout
from .architectures import IN_CHANNELS, DriveNet, NetConfig
from .heads import VALUE_SCALE
from .runtime import (
    FORMAT,
    CheckpointError,
    checkpoint_layout,
    file_sha256,
    layout_record,
    read_manifest,
)


def export_onnx(net: DriveNet, size: int = HistoryLayout().size) -> bytes:
    """The net as an ONNX model (any batch size): inputs ``images`` (n, C, S, S) float32 and,
    with ``speed_input``, ``speed`` (n,) m/s; outputs ``steer`` (n, 14) and ``accel`` (n, 3)
    logits and ``value`` (n,)."""
    buf = io.BytesIO()
    batch = {0: "n"}
    inputs = {"images": torch.zeros(1, IN_CHANNELS, size, size)}
    if net.config.speed_input:
        inputs["speed"] = torch.zeros(1)
    with warnings.catch_warnings():  # the TorchScript exporter announces its retirement
        warnings.simplefilter("ignore")
        torch.onnx.export(net.eval(), tuple(inputs.values()), buf, input_names=list(inputs),
                          output_names=["steer", "accel", "value"], dynamo=False,
                          dynamic_axes={**{k: batch for k in inputs}, "steer": batch, "accel": batch, "value": batch})
    return buf.getvalue()


def save_checkpoint(net: DriveNet, folder: Path, layout: HistoryLayout = HistoryLayout(), **extra) -> Path:
    """Write ``net`` (state dict and ONNX model) and its manifest (plus ``extra`` entries:
    dataset, metrics, ...)."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    for name, write in (("model.pt", lambda f: torch.save(net.state_dict(), f)),
                        ("model.onnx", lambda f: f.write(export_onnx(net, layout.size)))):
        tmp = folder / f"{name}.tmp"
        with open(tmp, "wb") as f:
            write(f)
        tmp.replace(folder / name)
    manifest = {"format": FORMAT, "config": asdict(net.config), "layout": layout_record(layout),
                "value_scale": VALUE_SCALE, "version": package_version(),
                "onnx_of": file_sha256(folder / "model.pt"), **extra}
    (folder / "manifest.json").write_text(json.dumps(manifest, indent=2, sort_keys=True))
    return folder


def load_checkpoint(folder: str | Path | None = None, layout: HistoryLayout | None = None) -> tuple[DriveNet, dict]:
    """The torch net (in eval mode) and manifest of a checkpoint folder (default: the one
    shipped with the package), checked against ``layout`` (default: its own)."""
    folder, manifest = read_manifest(folder, layout)
    where = f"checkpoint {folder}"
    try:
        config = NetConfig(**{k: tuple(v) if isinstance(v, list) else v for k, v in manifest["config"].items()})
        net = DriveNet(config, checkpoint_layout(manifest).size)
        net.load_state_dict(torch.load(folder / "model.pt", map_location="cpu", weights_only=True))
    except FileNotFoundError:
        raise CheckpointError(f"{where}: no model.pt") from None
    except (KeyError, TypeError, ValueError, RuntimeError, EOFError) as exc:
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise CheckpointError(f"{where}: model.pt does not load into its manifest's architecture ({first})") from None
    except Exception as exc:  # torch raises pickle errors of several kinds on corrupt files
        raise CheckpointError(f"{where}: model.pt is corrupt ({type(exc).__name__})") from None
    return net.eval(), manifest
