"""The core's layers: no module imports upward or imports bpy.

The layers are `frog_addon`'s subpackages, lowest first (LAYERS); a module may
import from its own layer and those below. Every import is read from the source,
those inside functions included, so an import that runs only on some path is
checked too. The core imports itself relatively (it is also loaded as
``bl_ext.<repo>.<id>.frog_addon``) and never reaches out of its folder into the
add-on's Blender packages.
"""

import ast
import importlib.util
import subprocess
import sys
from pathlib import Path

import pytest

CORE = Path(__file__).resolve().parents[2] / "frog_addon"
LAYERS = ("model", "optimize", "sim", "evolve", "experiment", "cli")
# Modules directly in frog_addon/: the package's docstring and `python -m frog_addon`.
TOP = len(LAYERS)
BLENDER_MODULES = {
    "bpy", "bpy_extras", "bpy_types", "bmesh", "mathutils", "gpu", "gpu_extras", "blf",
    "bl_math", "bl_ui", "bl_operators", "aud", "imbuf", "idprop", "freestyle", "bgl",
    "addon_utils", "rna_prop_ui",
}


def rank_of(parts: tuple[str, ...]) -> int | None:
    """The layer of a module or package given by its parts below frog_addon
    (("sim", "mjcf"), ("sim",), ("__main__",)); None if it is in no layer."""
    if parts and parts[0] in LAYERS:
        return LAYERS.index(parts[0])
    if len(parts) == 1 and (CORE / f"{parts[0]}.py").is_file():
        return TOP
    return None


def import_violations(relative_path: str, source: str) -> list[str]:
    """What is wrong with the imports of the core module at `relative_path`
    (below frog_addon/, e.g. "sim/mjcf.py"), one line each."""
    parts = tuple(Path(relative_path).with_suffix("").parts)
    own_rank = rank_of(parts)
    if own_rank is None:
        return [f"{relative_path}: its folder is not a layer; add it to LAYERS in {__name__}"]
    package = parts[:-1]  # where `from . import` starts, for an __init__.py too
    problems = []

    def report(line: int, what: str) -> None:
        problems.append(f"{relative_path}:{line}: imports {what}")

    def check_absolute(name: str, line: int) -> None:
        top = name.split(".")[0]
        if top in BLENDER_MODULES:
            report(line, f"{name} (Blender)")
        elif top == "frog_addon":
            report(line, f"{name} absolutely; the core imports itself relatively")

    def check_relative(target: tuple[str, ...], line: int, shown: str) -> None:
        target_rank = rank_of(target)
        if target_rank is None:
            report(line, f"{shown}, in no layer")
        elif target_rank > own_rank:
            report(line, f"{shown} from layer {target[0]!r}, above its own layer "
                         f"{LAYERS[own_rank]!r}")

    for node in ast.walk(ast.parse(source, relative_path)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                check_absolute(alias.name, node.lineno)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            check_absolute(node.module, node.lineno)
        elif isinstance(node, ast.ImportFrom):
            shown = "." * node.level + (node.module or "")
            if node.level - 1 > len(package):
                report(node.lineno, f"{shown}, outside the core")
                continue
            base = package[: len(package) - (node.level - 1)]
            base += tuple(node.module.split(".")) if node.module else ()
            if base:
                check_relative(base, node.lineno, shown)
                continue
            # `from .. import sim`: each name is a layer or a module, else a name
            # defined in frog_addon/__init__.py, which imports nothing.
            for alias in node.names:
                if alias.name in LAYERS or (CORE / f"{alias.name}.py").is_file():
                    check_relative((alias.name,), node.lineno, f"{shown}{alias.name}")
    return problems


def core_modules() -> list[Path]:
    return sorted(CORE.rglob("*.py"))


def test_no_core_module_imports_upward_or_blender():
    problems = []
    for path in core_modules():
        problems += import_violations(path.relative_to(CORE).as_posix(), path.read_text())
    assert problems == []


def test_every_layer_has_modules_and_every_module_a_layer():
    folders = {path.relative_to(CORE).parts[0] for path in core_modules() if path.parent != CORE}
    assert folders == set(LAYERS)


# What the optimizers may take from the layer below, none of it the frog's:
# numbers with the same bits on every CPU, the strict JSON of settings
# dataclasses and the wording of its problems. These helpers are held to the
# same rule, so that nothing of the frog comes in behind them.
OPTIMIZER_HELPERS = ("model.portable_math", "model.json_records", "model.messages")


def frog_imports(relative_path: str, source: str) -> list[str]:
    """Where an optimizer module (below frog_addon/optimize/) or one of
    OPTIMIZER_HELPERS imports something of the frog: any module of the core
    outside optimize/ and OPTIMIZER_HELPERS."""
    package = tuple(Path(relative_path).with_suffix("").parts)[:-1]
    problems = []
    tree = ast.parse(source, relative_path)
    for node in sorted((n for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)),
                       key=lambda n: n.lineno):
        if node.level == 0:
            continue
        base = package[: len(package) - (node.level - 1)]
        base += tuple(node.module.split(".")) if node.module else ()
        # `from ..model import x` names modules; `from ..model.x import y` names in x.
        targets = [base] if len(base) > 1 else [(*base, a.name) for a in node.names]
        for target in targets:
            if target[0] != "optimize" and ".".join(target) not in OPTIMIZER_HELPERS:
                shown = "." * node.level + (node.module or "")
                names = sorted(a.name for a in node.names) if len(base) > 1 else target[-1]
                problems.append(f"{relative_path}:{node.lineno}: imports {names} from {shown}, "
                                f"which is the frog's")
    return problems


def optimizer_modules() -> list[Path]:
    helpers = [CORE / (name.replace(".", "/") + ".py") for name in OPTIMIZER_HELPERS]
    return sorted((CORE / "optimize").rglob("*.py")) + helpers


def test_the_optimizers_import_nothing_of_the_frog():
    modules = optimizer_modules()
    assert all(path.is_file() for path in modules) and len(modules) > len(OPTIMIZER_HELPERS)
    problems = []
    for path in modules:
        problems += frog_imports(path.relative_to(CORE).as_posix(), path.read_text())
    assert problems == []


def test_the_optimizer_check_finds_what_it_looks_for():
    assert frog_imports("optimize/esp.py", "from ..model import portable_math\n"
                        "from ..model.json_records import dataclass_from_json\n"
                        "from .esp_settings import EspSettings\n") == []
    assert frog_imports("model/json_records.py", "from .messages import shortened\n") == []
    assert frog_imports("optimize/esp.py", "def f():\n    from ..sim.controller import X\n"
                        "from ..model.spec import FrogSpec, dataclass_from_json\n"
                        "from .. import sim\nfrom ..model import presets, portable_math\n"
                        "from ..evolve.run import Run\n") == [
        "optimize/esp.py:2: imports ['X'] from ..sim.controller, which is the frog's",
        "optimize/esp.py:3: imports ['FrogSpec', 'dataclass_from_json'] from ..model.spec, "
        "which is the frog's",
        "optimize/esp.py:4: imports sim from .., which is the frog's",
        "optimize/esp.py:5: imports presets from ..model, which is the frog's",
        "optimize/esp.py:6: imports ['Run'] from ..evolve.run, which is the frog's",
    ]
    assert frog_imports("model/json_records.py", "from .spec import FrogSpec\n") == [
        "model/json_records.py:1: imports ['FrogSpec'] from .spec, which is the frog's"]


# (module below frog_addon/, its source, what the check must say about it)
CASES = [
    # An import inside a function counts as much as one at the top.
    ("sim/mjcf.py", "def f():\n    import bpy\n", ["sim/mjcf.py:2: imports bpy (Blender)"]),
    ("model/spec.py", "from mathutils import Vector\n",
     ["model/spec.py:1: imports mathutils (Blender)"]),
    ("model/spec.py", "from ..sim.mjcf import build_model\n",
     ["model/spec.py:1: imports ..sim.mjcf from layer 'sim', above its own layer 'model'"]),
    ("evolve/run.py", "from .. import cli\n",
     ["evolve/run.py:1: imports ..cli from layer 'cli', above its own layer 'evolve'"]),
    ("evolve/run.py", "from ...operators import evolution\n",
     ["evolve/run.py:1: imports ...operators, outside the core"]),
    ("sim/mjcf.py", "import frog_addon.model.spec\n",
     ["sim/mjcf.py:1: imports frog_addon.model.spec absolutely; "
      "the core imports itself relatively"]),
    ("sim/x.py", "from ..tools import y\n", ["sim/x.py:1: imports ..tools, in no layer"]),
    ("extra/x.py", "", [f"extra/x.py: its folder is not a layer; add it to LAYERS in {__name__}"]),
    # Downward and sideways imports are fine.
    ("cli/main.py", "from ..model.spec import load_spec\nfrom . import evolve\n", []),
    ("__main__.py", "from .cli.main import main\n", []),
]


@pytest.mark.parametrize(("module", "source", "expected"), CASES)
def test_the_check_finds_what_it_looks_for(module, source, expected):
    assert import_violations(module, source) == expected


# Modules that need an optional install at import time (the GPU backend's
# kernels: warp, from requirements/gpu.txt). Where it is missing they are
# checked by the static test only; tests/gpu imports them in .venv-gpu.
OPTIONAL_IMPORTS = {"sim/warp_kernels.py": "warp"}


def importable_here(path: Path) -> bool:
    needs = OPTIONAL_IMPORTS.get(path.relative_to(CORE).as_posix())
    return needs is None or importlib.util.find_spec(needs) is not None


def test_importing_the_whole_core_loads_no_blender_module():
    # The static check above reads the source; this runs it, so that a library
    # the core uses cannot bring Blender in either.
    modules = [path for path in core_modules() if path.name != "__main__.py"]
    names = [
        ".".join(("frog_addon", *path.relative_to(CORE).with_suffix("").parts))
        .removesuffix(".__init__")
        for path in modules
        if importable_here(path)
    ]
    program = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        f"print(sorted(m for m in sys.modules if m.split('.')[0] in {sorted(BLENDER_MODULES)!r}))\n"
    )
    result = subprocess.run(
        [sys.executable, "-c", program], cwd=CORE.parent, capture_output=True, text=True
    )
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "[]"
    assert len(modules) == len(core_modules()) - 1


# --- the lab wing (lab/): the product never imports it, it uses only the
# product's public names, and its modules and the tools import in no circle.

REPO = CORE.parent
LAB = REPO / "lab"
# What ships or serves the product: the core, the add-on's Blender packages,
# its entry point, the tools and the product's tests.
PRODUCT = ("frog_addon", "adapters", "operators", "panels", "properties", "tools", "examples")


def product_files() -> list[Path]:
    """The product's modules and its tests: every test folder but tests/lab."""
    files = [REPO / "__init__.py"]
    for folder in PRODUCT:
        files += sorted((REPO / folder).rglob("*.py"))
    files += sorted(path for path in (REPO / "tests").rglob("*.py")
                    if path.relative_to(REPO / "tests").parts[0] != "lab")
    return files


def absolute_imports(source: str, filename: str = "<source>") -> list[tuple[int, str, list[str]]]:
    """(line, module, names imported from it) of every absolute import, those
    inside functions included; `import a.b` gives ("a.b", [])."""
    found = []
    for node in ast.walk(ast.parse(source, filename)):
        if isinstance(node, ast.Import):
            found += [(node.lineno, alias.name, []) for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            found.append((node.lineno, node.module, [alias.name for alias in node.names]))
    return found


def lab_imports(source: str, filename: str = "<source>") -> list[str]:
    """Where `source` imports the lab, one line each."""
    return [
        f"{filename}:{line}: imports {module}"
        for line, module, names in absolute_imports(source, filename)
        if module == "lab" or module.startswith("lab.")
    ]


def private_reach_ins(source: str, filename: str = "<source>") -> list[str]:
    """Where `source` imports a private name of the product (`from
    frog_addon.x import _y`) or reads one off an imported product module
    (`import frog_addon.model.portable_math as pm` ... `pm._y`)."""
    problems, modules = [], set()
    tree = ast.parse(source, filename)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and (
            node.module.split(".")[0] in PRODUCT
        ):
            for alias in node.names:
                if alias.name.startswith("_"):
                    problems.append(f"{filename}:{node.lineno}: imports {node.module}.{alias.name}")
                else:
                    modules.add(alias.asname or alias.name)
        elif isinstance(node, ast.Import):
            for alias in node.names:
                if alias.name.split(".")[0] in PRODUCT and alias.asname:
                    modules.add(alias.asname)
    for node in ast.walk(tree):
        if (
            isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
            and node.value.id in modules and node.attr.startswith("_")
            and not node.attr.startswith("__")
        ):
            problems.append(f"{filename}:{node.lineno}: reads {node.value.id}.{node.attr}")
    return problems


def test_no_product_module_and_no_product_test_imports_the_lab():
    problems = []
    for path in product_files():
        problems += lab_imports(path.read_text(), path.relative_to(REPO).as_posix())
    assert problems == []


def test_the_lab_imports_only_the_products_public_names():
    problems = []
    for path in sorted(LAB.rglob("*.py")):
        problems += private_reach_ins(path.read_text(), path.relative_to(REPO).as_posix())
    assert problems == []


def import_graph(folders: tuple[str, ...]) -> dict[str, set[str]]:
    """{module: the modules of `folders` it imports} for the modules below
    those folders of the repository (lab.x, tools.y)."""
    modules = {
        ".".join(path.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__"): path
        for folder in folders for path in sorted((REPO / folder).rglob("*.py"))
    }
    graph = {}
    for name, path in modules.items():
        targets = set()
        for _, module, names in absolute_imports(path.read_text(), str(path)):
            targets |= {module} | {f"{module}.{n}" for n in names}
        graph[name] = {t for t in targets if t in modules and t != name and "." in t}
    return graph


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The import circles of `graph`, each as the path that closes it."""
    found, state = [], {}

    def visit(node, path):
        state[node] = "open"
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                found.append([*path[path.index(target):], target])
            elif target not in state:
                visit(target, [*path, target])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def test_the_lab_and_the_tools_import_in_no_circle_and_the_tools_not_the_lab():
    graph = import_graph(("lab", "tools"))
    assert circles(graph) == []
    assert {m: t for m, t in graph.items() if m.startswith("tools.") and
            any(x.startswith("lab.") for x in t)} == {}


def test_the_lab_checks_find_what_they_look_for():
    assert lab_imports("def f():\n    from lab import guards\n", "x.py") == [
        "x.py:2: imports lab"]
    assert lab_imports("import lab.double_pole\nimport labrador\n", "x.py") == [
        "x.py:1: imports lab.double_pole"]
    assert private_reach_ins(
        "from frog_addon.experiment.plots import _pyplot, save_figure\n"
        "from frog_addon.model import portable_math as pm\n"
        "x = pm._SIN, pm.sin, pm.__name__\n", "x.py"
    ) == ["x.py:1: imports frog_addon.experiment.plots._pyplot", "x.py:3: reads pm._SIN"]
    assert circles({"lab.a": {"lab.b"}, "lab.b": {"lab.a"}, "lab.c": {"lab.a"}}) == [
        ["lab.a", "lab.b", "lab.a"]]
    assert circles({"lab.a": {"lab.b"}, "lab.b": set()}) == []
