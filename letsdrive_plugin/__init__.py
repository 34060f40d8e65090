"""Everything that runs during a drive: the car, the PORCA crowd, collisions, the libsumo
bridge, DESPOT and the crowd-driving POMDP, the planners, and the ``letsdrive`` entry point.

>>> from letsdrive_plugin.drive import DriveConfig, run_drive
>>> run_drive(DriveConfig(map="t-12", planner="nh-porca", seed=3)).success
"""
