"""Reading datasets written by :mod:`training.collect`: one folder, or several trained on as
their union (the expert's drives and LeTS-Drive's own, say)."""
from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from letsdrive_plugin.runs.records import EpisodeStore
from sumo_scenarios import UserError

from .collect import FORMAT


def load_manifest(root: Path) -> dict:
    path = Path(root) / "manifest.json"
    try:
        data = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as exc:
        raise UserError(f"{root} is not an expert dataset ({path}: {exc})") from None
    if data.get("format") != FORMAT:
        raise UserError(f"{path}: format {data.get('format')!r}, expected {FORMAT!r}")
    return data


def folders(roots: Path | Sequence[Path]) -> list[Path]:
    """One dataset folder or several (trained on as their union) as a list."""
    return [Path(roots)] if isinstance(roots, (str, Path)) else [Path(r) for r in roots]


def dataset_layout(roots: Path | Sequence[Path]):
    """The :class:`HistoryLayout` the datasets' images were drawn with (their manifests'
    record), which must be one."""
    from letsdrive_plugin.features.raster import HistoryLayout

    layouts = [HistoryLayout.from_record(load_manifest(r)["layout"]) for r in folders(roots)]
    if any(x != layouts[0] for x in layouts):
        raise UserError("the datasets' images were drawn in different layouts; collect them with one version")
    return layouts[0]


def drives_of(samples: dict[str, np.ndarray]) -> list[tuple]:
    """Each sample's drive: (dataset index, map, seed) — the unit the validation split keeps whole."""
    return list(zip(samples["source"].tolist(), samples["map"].tolist(), samples["seed"].tolist()))


def images_in(samples: dict[str, np.ndarray], drawn, layout) -> np.ndarray:
    """(n, C, S, S) float16: the samples' images in ``layout`` — as the dataset holds them if it
    drew them in that layout (``drawn``), else drawn again from each sample's recorded
    history and path, map by map (the same pictures a planner with that layout draws)."""
    from dataclasses import replace

    from letsdrive_plugin.features.raster import HistoryRaster

    if layout == drawn:
        return samples["images"]
    if replace(layout, anchor=drawn.anchor, centre=drawn.centre) != drawn:
        raise UserError(f"the dataset's images are {drawn.frames} frames of {drawn.size} pixels over {drawn.extent} m; "
                        "only their anchor can be changed when they are drawn again")
    from sumo_scenarios import load_scenario

    out = np.empty((len(samples["step"]), layout.channels, layout.size, layout.size), np.float16)
    offsets = samples["path_offsets"]
    for name in np.unique(samples["map"]):
        raster = HistoryRaster(load_scenario(str(name)), layout)
        for i in np.flatnonzero(samples["map"] == name):
            out[i] = raster.image(samples["car_hist"][i], samples["ped_hist"][i],
                                  samples["path"][offsets[i]:offsets[i + 1]])
    return out


def load_samples(roots: Path | Sequence[Path], collision_free: bool = False) -> dict[str, np.ndarray]:
    """Every sample of the drives indexed in ``root/episodes.jsonl`` of each dataset folder
    (optionally only collision-free drives), concatenated folder by folder in index order, with
    ``source`` (the folder's index), ``map``, ``seed`` and ``collision`` (its drive had one) per
    sample; ``path_offsets`` index the concatenated ``path``."""
    parts: dict[str, list] = {}
    base = 0
    for source, root in enumerate(folders(roots)):
        load_manifest(root)
        rows = sorted(EpisodeStore(root / "episodes.jsonl").load().values(), key=lambda r: (r["map"], r["seed"]))
        for row in rows:
            if collision_free and row["collision"]:
                continue
            with np.load(root / row["shard"]) as z:
                shard = {k: z[k] for k in z.files}
            n = len(shard["step"])
            offsets = shard.pop("path_offsets")
            parts.setdefault("path_offsets", []).append(offsets[:-1] + base)
            base += int(offsets[-1])
            for k, v in shard.items():
                parts.setdefault(k, []).append(v)
            parts.setdefault("source", []).append(np.full(n, source, np.int64))
            parts.setdefault("map", []).append(np.full(n, row["map"]))
            parts.setdefault("seed", []).append(np.full(n, row["seed"], np.int64))
            parts.setdefault("collision", []).append(np.full(n, bool(row["collision"])))
    if not parts:
        raise UserError(f"{', '.join(map(str, folders(roots)))} holds no finished drives")
    out = {k: np.concatenate(v) for k, v in parts.items()}
    out["path_offsets"] = np.append(out["path_offsets"], base)
    return out
