"""The product's tooling (set-up, the extension's build, the demo, code
statistics, the panel's screenshot): each runs from the repository root as a
module, ``python -m tools.NAME``. ``tools/checkout.py`` loads the add-on from
this checkout for the tools, the lab, the examples and the Blender tests that
drive it. Studies, benchmarks and figures of results are in lab/."""
