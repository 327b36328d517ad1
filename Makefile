# Frog Jump. A newcomer runs two commands: `make demo` and `make test`.
#
#   make setup        create/refresh .venv-bpy45 (Blender 4.5, Python 3.11),
#                     .venv-bpy53 (Blender 5.3, Python 3.13) and .venv-core
#                     (Python 3.13, no Blender) from requirements/
#   make demo         setup, then the whole pipeline headless into out/demo/: build,
#                     evolve (a short budget) and bake the paper frog, load and
#                     render a shipped example run, save the .blend
#   make test         setup (and setup-gpu), lint, core tests (without bpy, and
#                     on Python 3.11), the lab's tests, Blender tests on both
#                     lines, extension tests (build, validate, install from
#                     the zip), the GPU backend's tests on warp's CPU device,
#                     the Blender program's suites (test-blender-app)
#   make setup-gpu    create/refresh .venv-gpu (Python 3.13, MuJoCo Warp) from
#                     requirements/gpu.txt: the optional `--backend warp`
#   make extension    build dist/frog_jump-<version>-<platform>.zip and validate them
#   make blender-site pytest + mujoco-core for running tests/blender in a real
#                     Blender binary (see README.md)
#   make blender-app  a real Blender program (Debian 13's blender 4.3) in a Debian
#                     root under ~/.cache/frog-jump (needs root and debootstrap)
#   make test-blender-app  the installed extension tested in that program
#                     (`blender -b`) and in a real window under Xvfb
#   make test-blender-program  tests/blender (the checkout's add-on) in that
#                     program (not part of `make test`)
#   make clean        remove build outputs (dist/, wheels/, out/demo, caches)

SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DEFAULT_GOAL := help
MAKEFLAGS += --no-print-directory

PY45 := .venv-bpy45/bin/python
PY53 := .venv-bpy53/bin/python
PYCORE := .venv-core/bin/python
PYGPU := .venv-gpu/bin/python
PYTEST := -m pytest -p no:cacheprovider

.PHONY: help setup setup-gpu demo test lint test-core test-lab test-blender test-extension \
	test-gpu extension blender-site blender-app blender-app-site test-blender-app \
	test-blender-program clean

help:
	@sed -n '1,/^$$/p' Makefile | sed 's/^# \{0,1\}//'

# SETUP_DONE=1 lets `make test` run the set-up once for all of its steps.
setup:
	@if [ -z "$(SETUP_DONE)" ]; then bash tools/setup_venvs.sh; fi

demo: setup
	$(PY45) -m tools.demo

# The optional GPU backend's venv, also made by `make test` (its tests run there).
setup-gpu:
	@if [ -z "$(SETUP_DONE)" ]; then bash tools/setup_venvs.sh gpu; fi

test: setup setup-gpu
	$(MAKE) SETUP_DONE=1 lint test-core test-lab test-blender test-extension test-gpu \
		test-blender-app
	@echo "make test: all passed"

lint: setup
	$(PY45) -m ruff check .

# Once where bpy is not installed (Python 3.13, proving the core needs no
# Blender), once on the other Python line (3.11, the oldest numpy).
test-core: setup
	$(PYCORE) $(PYTEST) tests/core
	$(PY45) $(PYTEST) tests/core

# The lab's benchmarks, studies and the double pole (lab/), on both lines too.
test-lab: setup
	$(PYCORE) $(PYTEST) tests/lab
	$(PY45) $(PYTEST) tests/lab

test-blender: setup
	$(PY45) $(PYTEST) tests/blender
	$(PY53) $(PYTEST) tests/blender

# Runs in one venv; the install tests start both Blender lines themselves.
test-extension: setup
	$(PY45) $(PYTEST) $(wildcard tests/test_*.py)

# On warp's CPU device where no GPU is found, as in CI; the first run on a
# machine compiles warp's kernels (about a minute, cached in ~/.cache/warp).
# The layer test here imports the warp kernels too, which need warp.
test-gpu: setup-gpu
	$(PYGPU) $(PYTEST) tests/gpu tests/core/test_layers.py

extension: setup
	$(PY45) tools/build_extension.py --output-dir dist

blender-site: setup
	$(PY45) -m pip install --quiet --no-deps --upgrade --target .blender-site/python3.11 \
		-r requirements/blender-site.txt
	$(PY53) -m pip install --quiet --no-deps --upgrade --target .blender-site/python3.13 \
		-r requirements/blender-site.txt
	@echo "installed into .blender-site/python3.11 and .blender-site/python3.13"

# Debian 13's Blender 4.3 program in a Debian root built once with debootstrap
# (about 3 minutes, 1.8 GB, in ~/.cache/frog-jump/blender-trixie; a no-op when
# it is there). Needs root; fails saying so where root or debootstrap is missing.
blender-app:
	bash tools/blender_app.sh build

# pytest for the program's own Python (3.13) without mujoco-core and cma: in
# test-blender-app those must come from the extension's bundled wheels.
blender-app-site: setup
	mkdir -p .blender-site
	grep -v -e '^mujoco-core' -e '^cma' requirements/blender-site.txt \
		> .blender-site/app-requirements.txt
	$(PY53) -m pip install --quiet --no-deps --upgrade --target .blender-site/app/python3.13 \
		-r .blender-site/app-requirements.txt

# The extension zip installed into a fresh user folder of the program, then
# tests/blender_app/installed under `blender -b`, then a session in a real
# window under Xvfb (tests/blender_app/test_window.py), inside the Debian root.
test-blender-app: blender-app extension blender-app-site
	bash tools/blender_app.sh exec bash tools/blender_user.sh blender -b --factory-startup \
		--python-exit-code 1 --python tests/blender_runner.py -- --tests tests/blender_app/installed
	$(PYCORE) $(PYTEST) tests/blender_app/test_window.py

# tests/blender, the checkout's add-on, in the program with its own Python
# (pytest and mujoco-core from .blender-site/python3.13); about 5 minutes.
test-blender-program: blender-app blender-site
	bash tools/blender_app.sh exec blender -b --factory-startup --python-exit-code 1 \
		--python tests/blender_runner.py

clean:
	rm -rf dist wheels out/demo .blender-site .pytest_cache .ruff_cache .hypothesis
	find . -path ./.venv-bpy45 -prune -o -path ./.venv-bpy53 -prune -o -path ./.venv-core -prune \
		-o -path ./.venv-gpu -prune -o \
		-name __pycache__ -type d -prune -exec rm -rf {} +
