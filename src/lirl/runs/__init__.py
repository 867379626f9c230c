"""The machinery of a run (paper Algorithm 1's loop around the learners).

One training loop (:func:`lirl.runs.training_loop.train`) over a run built by
:mod:`.run_build` from a :class:`~lirl.runs.config.RunConfig`; its directory, checkpoints
and log (:mod:`.run_dir`, :mod:`.checkpoint`, :mod:`.run_log`); the agent factory; the
policy as a controller; shipped models, initial weights, DAgger and planner prior data.
"""
