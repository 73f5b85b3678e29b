"""Running a scene under a scheme: the time loop (:mod:`.loop`: run, resume), its result
(:mod:`.result`), checkpoints, the run directory (:mod:`.output`), whole-field diagnostics,
probes and gauges, and the errors a run raises."""
