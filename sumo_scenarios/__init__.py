"""Map families as data, SUMO network generation, and the static data of each map.

>>> from sumo_scenarios import load_scenario
>>> sc = load_scenario("cross-10")   # builds the network with netconvert on first use
"""
from .catalog import get_map, map_sets, resolve_maps
from .errors import LetsDriveError, MapSpecError, NetworkError, UserError
from .scenario import TURN_DEG, TURNS, Scenario, load_scenario, turn_class
from .spec import Arm, MapSpec

__all__ = [
    "Arm", "LetsDriveError", "MapSpec", "MapSpecError", "NetworkError", "Scenario", "TURN_DEG", "TURNS", "UserError",
    "get_map", "load_scenario", "map_sets", "resolve_maps", "turn_class",
]
