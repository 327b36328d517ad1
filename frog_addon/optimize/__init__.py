"""Optimizers that know vectors and costs, nothing of the frog: ESP (`esp`),
CoSyNE (`cosyne`) and CMA-ES (`cmaes`), each an `ask()` / `tell(costs)` object
with an exact `state_dict()` (`base.Optimizer`, written as `state` says),
sharing `variation`'s operators, chosen by `algorithms`. They import only
`model`'s numeric and JSON helpers (tests/core/test_layers.py checks it), so the
same code evolves the frog and the lab's double pole."""
