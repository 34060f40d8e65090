"""The physics both the simulator and the planners' models step: the car's kinematic bicycle
and its PORCA discs (:mod:`.vehicle`), collisions of its footprint with pedestrians and
buildings (:mod:`.collision`), ORCA's half-planes and linear programs (:mod:`.orca`), PORCA's
pedestrians and the car as a PORCA agent (:mod:`.porca`), and pure pursuit (:mod:`.pursuit`).
Numbers in, numbers out: no map objects, no randomness, no SUMO."""
