"""``{"type": ...}`` configs to observation and action type objects (highway-env's factories)."""
from __future__ import annotations

import inspect


def build(kinds: dict, what: str, env, config: dict):
    """An instance of ``kinds[config["type"]]`` made with the env and the config's other keys;
    a key the type does not take is an error that names the ones it does."""
    kind = config.get("type")
    if kind not in kinds:
        raise ValueError(f"unknown {what} type {kind!r}; known: {', '.join(kinds)}")
    options = {k: v for k, v in config.items() if k != "type"}
    known = [p for p in inspect.signature(kinds[kind]).parameters if p != "env"]
    unknown = sorted(set(options) - set(known))
    if unknown:
        raise ValueError(f"{what} type {kind} has no option {', '.join(map(repr, unknown))}; "
                         f"its options: {', '.join(known) or 'none'}")
    return kinds[kind](env, **options)
