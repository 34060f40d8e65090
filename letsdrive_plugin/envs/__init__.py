"""Gymnasium envs (highway-env conventions) for crowd driving on the SUMO maps.

Registered on ``import letsdrive_plugin.envs`` (or ``gymnasium.make("letsdrive_plugin.envs:letsdrive/Map-v0")``):

- ``letsdrive/Map-v0``: one map, ``gymnasium.make("letsdrive/Map-v0", map="t-12")`` or
  ``config={"maps": [...]}``;
- ``letsdrive/Crossroad-v0``: the training crossroads;
- ``letsdrive/Junction-v0``: the training T and Y junctions.
"""
from __future__ import annotations

ENVS = {
    "letsdrive/Map-v0": "letsdrive_plugin.envs.crowd_env:CrowdDrivingEnv",
    "letsdrive/Crossroad-v0": "letsdrive_plugin.envs.crowd_env:CrossroadEnv",
    "letsdrive/Junction-v0": "letsdrive_plugin.envs.crowd_env:JunctionEnv",
}


def register_envs() -> None:
    """Register the ids with gymnasium; safe to call again (e.g. in vector-env workers)."""
    from gymnasium.envs.registration import register, registry

    for env_id, entry_point in ENVS.items():
        if env_id not in registry:
            register(id=env_id, entry_point=entry_point)  # the env truncates itself after ``duration`` s


register_envs()
