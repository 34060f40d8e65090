"""The simulated drive: the PORCA crowd (:mod:`.crowd`), the world and its one step with the
step's outcome (:mod:`.world`), the libsumo mirror (:mod:`.sumo_bridge`), the drive loop
(:mod:`.drive`), animations (:mod:`.render`) and ``letsdrive drive`` (:mod:`.cli`)."""
