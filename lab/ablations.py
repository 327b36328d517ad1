"""Evolve the hypothesis tests of docs/results.md: the paper-v1 frog with one
physically motivated change, run with the paper's Table 2 settings (the same
as `compare`) on the seeds given. The variants are lab/variants.py's:

- servo-speed (hypothesis 1): in skeleton mode, each hinge damped by the
  muscles' torque-speed slope;
- knee-lever (hypothesis 2): in muscle mode, the knee extensors inserted
  2 cm behind the knee instead of 1 cm;
- knee-lever-servo-speed: both changes, skeleton mode: the knee-lever muscle
  frog's fair opponent.

    python -m lab.ablations servo-speed --seeds 1,2,3,4,5 --out reports/servo-speed
    python -m lab.ablations knee-lever --seeds 1,2,3,4,5 --out reports/knee-lever
    python -m lab.ablations knee-lever-servo-speed --seeds 1,2,3,4,5 --out reports/knee-lever

Each run is an ordinary `evolve --spec` run folder, --out/MODE-VARIANT-seedS
(rerunning resumes it), of the model written to --out/VARIANT.json; the table
printed at the end is also written to --out/table-VARIANT.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from frog_addon.cli.main import main as frog_addon_main
from frog_addon.evolve.run_folder import CHECKPOINT_FILE
from frog_addon.experiment.compare import finished_run
from frog_addon.experiment.report import table_markdown
from frog_addon.experiment.settings import CompareSettings
from frog_addon.model.spec import save_spec
from lab.variants import variant as variant_spec

# variant -> the control mode it is evolved in
VARIANTS = {"servo-speed": "skeleton", "knee-lever": "muscle", "knee-lever-servo-speed": "skeleton"}


def evolve_arguments(variant: str, seed: int, generations: int, folder: Path) -> list[str]:
    """`python -m frog_addon` arguments that create or resume one run (a new
    run's model written beside its folder)."""
    if (folder / CHECKPOINT_FILE).exists():
        return ["evolve", "--resume", str(folder)]
    spec_file = folder.parent / f"{variant}.json"
    save_spec(variant_spec(variant, VARIANTS[variant]), spec_file)
    table2 = CompareSettings()
    return [
        "evolve", "--spec", str(spec_file),
        "--seed", str(seed), "--generations", str(generations),
        "--hidden", str(table2.n_hidden), "--subpop-size", str(table2.subpop_size),
        "--trials", str(table2.trials_per_neuron),
        "--stagnation", str(table2.stagnation_generations), "--out", str(folder),
    ]  # fmt: skip


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("variant", choices=sorted(VARIANTS))
    parser.add_argument("--seeds", default="1,2,3", help="comma-separated seeds")
    parser.add_argument("--generations", type=int, default=CompareSettings().generations)
    parser.add_argument("--out", type=Path, required=True)
    arguments = parser.parse_args(argv)
    seeds = [int(seed) for seed in arguments.seeds.split(",")]

    rows = []
    for seed in seeds:
        folder = arguments.out / f"{VARIANTS[arguments.variant]}-{arguments.variant}-seed{seed}"
        command = evolve_arguments(arguments.variant, seed, arguments.generations, folder)
        print("$ python -m frog_addon", " ".join(command), flush=True)
        status = frog_addon_main(command)
        if status != 0:
            return status
        rows.append(finished_run(folder)[0])
    table = table_markdown(rows)
    arguments.out.mkdir(parents=True, exist_ok=True)
    (arguments.out / f"table-{arguments.variant}.md").write_text(table + "\n")
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
