"""The frog's run machinery around an optimizer from `optimize`: the run folder
with its checkpoints (`run`), the best network's replay (`trajectory`), a run's
best on an edited model (`quick_check`), example runs shipped without their
evolution (`example_runs`), the readers of older folders (`old_folders`) and the
Ray backend. Imports `model`, `optimize` and `sim`."""
