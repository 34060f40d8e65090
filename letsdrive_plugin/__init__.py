"""Everything that runs during a drive, in layers that import only downwards:

- :mod:`.despot`: the DESPOT belief-tree solver and the classic problems (numpy/numba only);
- :mod:`.physics`: the car, collisions, ORCA/PORCA and pure pursuit, shared by the simulator
  and the planners' models; :mod:`.settings`: the command line's ``NAME=VALUE,...`` options;
- :mod:`.driving`: the crowd-driving POMDP (state layout, rewards, transition, bounds and
  default policy), the belief over pedestrians' intentions, Hybrid A* and the intended path;
- :mod:`.features`: the history images the networks see;
- :mod:`.planners`: the planner interface and the planners by name;
- :mod:`.sim`: the simulated world (crowd, one step, SUMO mirror), the drive loop, rendering;
- :mod:`.envs`: the gymnasium envs;
- :mod:`.runs`: batch jobs, executors and resumable run logs (used by evaluation and training);
- :mod:`.cli` and :mod:`.bench`: the ``letsdrive`` entry point and its benchmarks.

Importing this package loads nothing else; each layer is imported when used.

>>> from letsdrive_plugin.sim.drive import DriveConfig, run_drive
>>> run_drive(DriveConfig(map="t-12", planner="nh-porca", seed=3)).success

>>> import gymnasium, letsdrive_plugin.envs  # registers the letsdrive/* ids
>>> env = gymnasium.make("letsdrive/Map-v0", map="t-12", render_mode="rgb_array")
"""
from importlib.metadata import PackageNotFoundError, version


def package_version() -> str:
    """The installed letsdrive version ("unknown" when run from a source tree)."""
    try:
        return version("letsdrive")
    except PackageNotFoundError:
        return "unknown"
