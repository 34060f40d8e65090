"""The shipped map sets (the paper's 12 training and 3 test maps) and name resolution."""
from __future__ import annotations

import json
from functools import lru_cache
from importlib import resources
from pathlib import Path

from .errors import MapSpecError
from .spec import MapSpec

MAP_SETS = ("train", "test")


@lru_cache(maxsize=None)
def _catalog() -> dict[str, tuple[MapSpec, ...]]:
    raw = json.loads(resources.files(__package__).joinpath("maps/paper.json").read_text())
    return {name: tuple(MapSpec.from_dict(d) for d in raw[name]) for name in MAP_SETS}


def map_sets() -> dict[str, list[str]]:
    """``{"train": [names], "test": [names]}`` of the shipped maps."""
    return {k: [m.name for m in v] for k, v in _catalog().items()}


def get_map(name_or_path: str) -> MapSpec:
    """A shipped map by name, or a user's map description given as a path to a JSON file."""
    for specs in _catalog().values():
        for spec in specs:
            if spec.name == name_or_path:
                return spec
    if name_or_path.endswith(".json"):
        path = Path(name_or_path)
        if not path.is_file():
            raise MapSpecError(f"map file {path} does not exist")
        try:
            data = json.loads(path.read_text())
        except json.JSONDecodeError as exc:
            raise MapSpecError(f"map file {path} is not valid JSON: {exc}") from None
        if not isinstance(data, dict):
            raise MapSpecError(f"map file {path} must hold one JSON object (a map description)")
        return MapSpec.from_dict(data)
    known = ", ".join(n for names in map_sets().values() for n in names)
    raise MapSpecError(f"unknown map {name_or_path!r}; known maps: {known} (or a path to a .json description)")


def resolve_maps(selector: str) -> list[MapSpec]:
    """``train``, ``test``, ``all`` or a comma-separated list of map names / JSON paths."""
    cat = _catalog()
    if selector in cat:
        return list(cat[selector])
    if selector == "all":
        return [m for s in MAP_SETS for m in cat[s]]
    names = [s.strip() for s in selector.split(",") if s.strip()]
    if not names:
        raise MapSpecError("no maps selected; use train, test, all or a list of map names")
    return [get_map(n) for n in names]
