"""Everything that runs during a drive: the car, the PORCA crowd, collisions, the libsumo
bridge, DESPOT and the crowd-driving POMDP, the planners, the history images, the gymnasium
envs and the ``letsdrive`` entry point.

>>> from letsdrive_plugin.drive import DriveConfig, run_drive
>>> run_drive(DriveConfig(map="t-12", planner="nh-porca", seed=3)).success

>>> import gymnasium, letsdrive_plugin
>>> env = gymnasium.make("letsdrive/Map-v0", map="t-12", render_mode="rgb_array")
"""
from .envs import register_envs

register_envs()
