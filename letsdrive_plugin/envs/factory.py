"""``{"type": ...}`` configs to observation and action type objects (highway-env's factories)."""
from __future__ import annotations


def build(kinds: dict, what: str, env, config: dict):
    """An instance of ``kinds[config["type"]]`` made with the env and the config's other keys."""
    kind = config.get("type")
    if kind not in kinds:
        raise ValueError(f"unknown {what} type {kind!r}; known: {', '.join(kinds)}")
    return kinds[kind](env, **{k: v for k, v in config.items() if k != "type"})
