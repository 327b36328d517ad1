"""Guards against regrowth of the product's code (frog_addon/, operators/,
adapters/, panels/, properties/ and the add-on's __init__.py).

- No module is over MAX_LINES lines, but those in OVERSIZE, each at most its
  recorded count: the list only shrinks (a module split below the limit must
  leave it, so no entry outlives its reason).
- The product repeats itself in no more file pairs than DUPLICATE_PAIRS: a
  pure-Python count of identical runs of DUPLICATE_LINES lines, imports left
  out (below), so that it runs wherever the tests do. (The `duplicates` tool some machines have also
  pairs lines alike but for names; it is no package CI can install.)
- An import stands at a module's top, except a heavy optional library's, which
  is loaded in one named helper (HEAVY_HELPERS) or at the top of its door
  module (LIBRARY_DOORS), and the function-level imports recorded in
  NESTED_IMPORTS, whose counts only shrink.
"""

import ast
from collections import defaultdict
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PRODUCT = ("frog_addon", "adapters", "operators", "panels", "properties")
MAX_LINES = 600

# Today's oversize modules with their line counts; each stays listed until it
# is split below MAX_LINES, and none may grow meanwhile.
OVERSIZE: dict[str, int] = {}


def product_modules() -> list[Path]:
    files = [REPO / "__init__.py"]
    for folder in PRODUCT:
        files += sorted((REPO / folder).rglob("*.py"))
    return files


def name(path: Path) -> str:
    return path.relative_to(REPO).as_posix()


def line_count(path: Path) -> int:
    return len(path.read_text().splitlines())


def test_no_product_module_is_over_the_limit_or_grows_past_its_record():
    counts = {name(path): line_count(path) for path in product_modules()}
    too_long = {m: n for m, n in counts.items() if n > OVERSIZE.get(m, MAX_LINES)}
    assert too_long == {}, f"over {MAX_LINES} lines, or past OVERSIZE's record: split them"
    gone = {m for m in OVERSIZE if m not in counts or counts[m] <= MAX_LINES}
    assert gone == set(), "no longer oversize (or gone): remove from OVERSIZE"


# --- repetition: the file pairs that share a run of DUPLICATE_LINES identical
# lines (stripped; blank and comment lines and import statements left out:
# sibling modules' sorted imports coincide without being copies). A run found
# in more than TOO_COMMON places is an idiom, not a copy.
DUPLICATE_LINES = 6
TOO_COMMON = 8
DUPLICATE_PAIRS = 0


def import_lines(source: str) -> set[int]:
    """The numbers (from 1) of the lines that import statements span."""
    try:
        tree = ast.parse(source)
    except SyntaxError:
        return set()
    return {line for node in ast.walk(tree) if isinstance(node, (ast.Import, ast.ImportFrom))
            for line in range(node.lineno, node.end_lineno + 1)}


def kept_lines(source: str) -> list[str]:
    imports = import_lines(source)
    lines = (line.strip() for number, line in enumerate(source.splitlines(), 1)
             if number not in imports)
    return [line for line in lines if line and not line.startswith("#")]


def duplicate_pairs(sources: dict[str, str]) -> set[tuple[str, str]]:
    """The (file, file) pairs, sorted within each pair, that share a run of
    DUPLICATE_LINES kept lines; ("a", "a") where a file repeats itself."""
    places = defaultdict(list)
    for file, source in sources.items():
        lines = kept_lines(source)
        for start in range(len(lines) - DUPLICATE_LINES + 1):
            places[tuple(lines[start:start + DUPLICATE_LINES])].append((file, start))
    pairs = set()
    for found in places.values():
        if 1 < len(found) <= TOO_COMMON:
            for i, (file_a, start_a) in enumerate(found):
                for file_b, start_b in found[i + 1:]:
                    # overlapping windows of one run in one file are no copy
                    if file_a != file_b or abs(start_a - start_b) >= DUPLICATE_LINES:
                        pairs.add(tuple(sorted((file_a, file_b))))
    return pairs


def test_the_product_repeats_itself_no_more_than_recorded():
    pairs = duplicate_pairs({name(path): path.read_text() for path in product_modules()})
    assert len(pairs) <= DUPLICATE_PAIRS, sorted(pairs)


def test_the_repetition_count_finds_what_it_looks_for():
    run = "".join(f"x{i} = f({i})\n" for i in range(DUPLICATE_LINES))
    assert duplicate_pairs({"a.py": run, "b.py": "# other\n\n" + run, "c.py": run[:-10]}) == {
        ("a.py", "b.py")}
    assert duplicate_pairs({"a.py": run + "y = 1\n" + run}) == {("a.py", "a.py")}
    assert duplicate_pairs({"a.py": "x = 1\n" * 20}) == set()
    assert duplicate_pairs({f"{i}.py": run for i in range(TOO_COMMON + 1)}) == set()
    imports = "".join(f"import m{i}\n" for i in range(DUPLICATE_LINES))
    assert duplicate_pairs({"a.py": imports + "x = 1\n", "b.py": imports + "y = 2\n"}) == set()


# --- imports: at a module's top, where a reader looks for what a module needs.
# A heavy optional library is the exception: imported when first needed, so
# that loading the add-on stays fast and works without it, in one named
# helper per library (HEAVY_HELPERS) or at the top of the one module that is
# that library's door (LIBRARY_DOORS), itself imported only when needed.
HEAVY = ("cma", "ray", "warp", "mujoco_warp", "matplotlib", "tqdm", "numba")
LIBRARY_DOORS = {
    "frog_addon/optimize/cmaes.py": "cma",
    "frog_addon/sim/warp_kernels.py": "warp",
    "frog_addon/sim/ray_cluster.py": "ray",  # in a try: the module says when Ray is missing
}
# The function that imports each library (Ray has none: its door imports it).
HEAVY_HELPERS = {
    "matplotlib": {"frog_addon/experiment/plots.py:import_pyplot"},
    "mujoco_warp": {"frog_addon/sim/warp_backend.py:import_warp"},
    "tqdm": {"frog_addon/cli/main.py:progress_bar"},
    "warp": {"frog_addon/sim/warp_backend.py:import_warp"},
}
# Other imports inside functions or classes today, per module: lazy imports of
# mujoco and of modules of the core that would make a circle or load MuJoCo
# where it is not needed. Counts only shrink; a module not listed has none.
NESTED_IMPORTS = {
    "frog_addon/cli/analysis.py": 6,
    "frog_addon/cli/compare.py": 3,
    "frog_addon/cli/evolve.py": 10,
    "frog_addon/cli/main.py": 6,
    "frog_addon/cli/mjcf_import.py": 2,
    "frog_addon/evolve/example_runs.py": 6,
    "frog_addon/evolve/resources.py": 1,
    "frog_addon/evolve/run.py": 3,
    "frog_addon/evolve/run_folder.py": 1,
    "frog_addon/experiment/compare.py": 9,
    "frog_addon/experiment/settings.py": 1,
    "frog_addon/model/files.py": 3,
    "frog_addon/optimize/algorithms.py": 1,
    "frog_addon/sim/metrics.py": 2,
    "frog_addon/sim/old_folders.py": 1,
    "frog_addon/sim/trajectory.py": 3,
    "frog_addon/sim/warp_backend.py": 1,
    "operators/analysis.py": 2,
    "operators/bake.py": 5,
    "operators/engine.py": 4,
    "operators/evolution.py": 2,
    "operators/mjcf_import.py": 1,
    "operators/model_files.py": 1,
    "operators/muscles.py": 2,
    "operators/problems.py": 2,
    "operators/session.py": 1,
    "panels/analysis.py": 9,
    "panels/overlay.py": 2,
}


def imports_by_place(source: str, filename: str = "<source>"):
    """(top-level library, the function holding the import or None at the
    module's top, line) of every import; a relative import's library is "."."""
    found = []

    def visit(node, function):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.Import):
                found.extend((a.name.split(".")[0], function, child.lineno) for a in child.names)
            elif isinstance(child, ast.ImportFrom):
                library = "." if child.level else child.module.split(".")[0]
                if library != "__future__":
                    found.append((library, function, child.lineno))
            inner = child.name if isinstance(
                child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)) else function
            visit(child, inner)

    visit(ast.parse(source, filename), None)
    return found


def import_problems(modules: dict[str, str]) -> list[str]:
    problems, helpers = [], defaultdict(set)
    for module, source in modules.items():
        nested = 0
        for library, function, line in imports_by_place(source, module):
            if library in HEAVY:
                if function is None and LIBRARY_DOORS.get(module) != library:
                    problems.append(f"{module}:{line}: imports {library} at the top; "
                                    "load it in its helper (HEAVY_HELPERS)")
                elif function is not None:
                    helpers[library].add(f"{module}:{function}")
            elif function is not None:
                nested += 1
        if nested > NESTED_IMPORTS.get(module, 0):
            problems.append(f"{module}: {nested} imports inside functions, "
                            f"{NESTED_IMPORTS.get(module, 0)} recorded: move them to the top")
    for library, places in sorted(helpers.items()):
        extra = places - HEAVY_HELPERS.get(library, set())
        if extra:
            problems.append(f"{library} is imported in {sorted(extra)} besides its helper "
                            f"{sorted(HEAVY_HELPERS.get(library, set()))}: use that")
    return problems


def test_imports_stand_at_the_top_but_heavy_optional_libraries():
    modules = {name(path): path.read_text() for path in product_modules()}
    assert import_problems(modules) == []


def test_the_records_of_imports_name_only_what_is_still_there():
    modules = {name(path): path.read_text() for path in product_modules()}
    found = defaultdict(set)
    nested = defaultdict(int)
    for module, source in modules.items():
        for library, function, _ in imports_by_place(source, module):
            if library in HEAVY and function is not None:
                found[library].add(f"{module}:{function}")
            elif function is not None and library not in HEAVY:
                nested[module] += 1
    assert {lib: places for lib, places in HEAVY_HELPERS.items()} == dict(found)
    assert {m: n for m, n in NESTED_IMPORTS.items() if nested[m] < n} == {}, (
        "fewer nested imports than recorded: lower NESTED_IMPORTS")


def test_the_import_check_finds_what_it_looks_for():
    source = ("import numpy\nimport tqdm\n\ndef f():\n    import json\n"
              "    from tqdm import tqdm\n\ndef g():\n    from . import x\n")
    assert import_problems({"frog_addon/new.py": source}) == [
        "frog_addon/new.py:2: imports tqdm at the top; load it in its helper (HEAVY_HELPERS)",
        "frog_addon/new.py: 2 imports inside functions, 0 recorded: move them to the top",
        "tqdm is imported in ['frog_addon/new.py:f'] besides its helper "
        f"{sorted(HEAVY_HELPERS['tqdm'])}: use that",
    ]
    assert import_problems({"frog_addon/optimize/cmaes.py": "import cma\n"}) == []
