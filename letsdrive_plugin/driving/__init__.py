"""The crowd-driving POMDP of the paper's §IV-A and what a POMDP planner needs around it:
the particle layout (:mod:`.layout`), the settings and their packed form (:mod:`.params`),
rewards (:mod:`.rewards`), actions (:mod:`.actions`), the compiled transition
(:mod:`.transition`), the bounds and default policy (:mod:`.policy`), the model behind the
solver's interface (:mod:`.model`), the belief over pedestrians' intentions and modes
(:mod:`.belief`), Hybrid A* (:mod:`.hybrid_astar`) and the intended path (:mod:`.intended_path`)."""
