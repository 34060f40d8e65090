"""The networks at planning time: a checkpoint's ONNX model run by ONNX Runtime on one thread.

For nets this small, per-call overhead is what a search pays: ONNX Runtime answers a batch of
1-4 images 3-5x faster than eager PyTorch (BENCHMARKS.md, "Networks"), and one intra-op and
one inter-op thread without spin-waiting leaves the other core to the other worker.  Nothing
here imports torch: a checkpoint without a current ``model.onnx`` is exported in memory (that
one call needs torch and onnx, both installed with the package).
"""
from __future__ import annotations

import hashlib
import json
from dataclasses import asdict
from pathlib import Path

import numpy as np

from sumo_scenarios import UserError

from ..features.raster import HistoryLayout

FORMAT = "letsdrive-checkpoint-1"
SHIPPED = Path(__file__).parent / "checkpoints" / "default"


class CheckpointError(UserError):
    """A checkpoint is missing, corrupt, or made for other images."""


def layout_record(layout: HistoryLayout) -> dict:
    return {**asdict(layout), "centre": list(layout.centre), "channels": layout.channels,
            "channel_names": layout.channel_names()}


def file_sha256(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def checkpoint_layout(manifest: dict, where: str = "the checkpoint") -> HistoryLayout:
    """The images a checkpoint's nets were trained on, as its manifest records them."""
    try:
        return HistoryLayout.from_record(manifest["layout"])
    except (KeyError, TypeError, ValueError) as exc:
        raise CheckpointError(f"{where}: manifest.json records no readable image layout ({exc})") from None


def read_manifest(folder: str | Path | None = None, layout: HistoryLayout | None = None) -> tuple[Path, dict]:
    """The folder (default: the checkpoint shipped with the package) and its manifest, checked
    against ``layout`` (default: the checkpoint's own, whose record must then be whole)."""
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
    want = layout_record(checkpoint_layout(manifest, where) if layout is None else layout)
    got = {"anchor": "world", **manifest.get("layout", {})}  # manifests older than anchors are world-anchored
    diff = sorted(k for k in want if got.get(k) != want[k])
    if diff:
        raise CheckpointError(f"{where}: trained on other images ({', '.join(f'{k}={got.get(k)!r}' for k in diff)}; "
                              f"the planner draws {', '.join(f'{k}={want[k]!r}' for k in diff)})")
    return folder, manifest


class NetRunner:
    """A checkpoint's nets as one callable: ``images`` (n, C, S, S) float32 and the car's
    ``speed`` (n,) m/s in (a net without the speed input ignores it), (steering logits (n, 14),
    acceleration logits (n, 3), value (n,) in units of ``VALUE_SCALE``) out."""

    def __init__(self, model: bytes | str, where: str = "the net"):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = options.inter_op_num_threads = 1
        options.execution_mode = ort.ExecutionMode.ORT_SEQUENTIAL
        options.add_session_config_entry("session.intra_op.allow_spinning", "0")
        options.add_session_config_entry("session.inter_op.allow_spinning", "0")
        try:
            self.session = ort.InferenceSession(model, options, providers=["CPUExecutionProvider"])
        except Exception as exc:  # ONNX Runtime raises its own exception types for bad models
            raise CheckpointError(f"{where}: model.onnx is corrupt ({type(exc).__name__})") from None
        self.takes_speed = any(i.name == "speed" for i in self.session.get_inputs())

    def __call__(self, images: np.ndarray, speed: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        feed = {"images": np.ascontiguousarray(images, np.float32)}
        if self.takes_speed:
            feed["speed"] = np.ascontiguousarray(speed, np.float32)
        steer, accel, value = self.session.run(None, feed)
        return steer, accel, value


def load_runner(folder: str | Path | None = None, layout: HistoryLayout | None = None) -> tuple[NetRunner, dict]:
    """The runner and manifest of a checkpoint folder (default: the shipped one), checked
    against ``layout`` (default: its own, :func:`checkpoint_layout`): its ``model.onnx`` if that
    was exported from its ``model.pt``, else ``model.pt`` exported now."""
    folder, manifest = read_manifest(folder, layout)
    where = f"checkpoint {folder}"
    onnx = folder / "model.onnx"
    pt = folder / "model.pt"
    if onnx.exists() and pt.exists() and manifest.get("onnx_of") == file_sha256(pt):
        return NetRunner(str(onnx), where), manifest
    from .checkpoint import export_onnx, load_checkpoint

    net, manifest = load_checkpoint(folder, layout)
    return NetRunner(export_onnx(net, checkpoint_layout(manifest).size), where), manifest
