"""Our planners inside a user's own SUMO study: any network, SUMO's own persons and traffic.

:func:`scenario_from_net` cuts the planners' map from the study's network and
:class:`LetsDriveController` drives one of its vehicles from the user's own simulation loop;
:func:`attach` runs a whole study headless with one controlled vehicle (``letsdrive attach``).
"""
from sumo_scenarios.window import scenario_from_net

from .controller import LetsDriveController, StudySettings

__all__ = ["LetsDriveController", "StudySettings", "scenario_from_net"]
