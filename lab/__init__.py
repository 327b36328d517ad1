"""Benchmarks (not tests): each runs from the repository root as a module,
``python -m lab.NAME``, and prints its measurements side by side. Also
``double_pole.py``, the algorithms' benchmark task, and ``physics_candidates.py``,
what the physics study and its benchmarks share."""
