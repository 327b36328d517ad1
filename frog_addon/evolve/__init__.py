"""The frog's run machinery around an optimizer from `optimize`: the run folder
with its checkpoints (`run`), a run's
best on an edited model (`quick_check`), example runs shipped without their
evolution (`example_runs`) and the Ray backend; the readers of older folders are
`sim.old_folders`. Imports `model`, `optimize` and `sim`."""
