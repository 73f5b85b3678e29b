"""Studies built on runs: the side-by-side comparison of schemes on one scene
(:mod:`.compare`), the PPE iteration count on the same configurations
(:mod:`.pressure_iterations`) and the hydrostatic demo (:mod:`.demo`)."""
