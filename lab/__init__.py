"""The lab: benchmarks, studies, ablations, the double pole and the figures of
results (README.md). Each module runs from the repository root as a module,
``python -m lab.NAME``; the product never imports the lab."""
