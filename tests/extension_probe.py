"""Probe run in a fresh interpreter by tests/test_extension_install.py.

    BLENDER_USER_RESOURCES=<tmp> <venv>/bin/python tests/extension_probe.py install <zip>
    <venv>/bin/python tests/extension_probe.py no-mujoco

Before anything else it makes ``mujoco`` unimportable from every entry already
on ``sys.path`` (the venv's own site-packages included), so the only mujoco
this process can import is one that Blender itself adds later: the wheel it
unpacks from the extension zip into
``<user resources>/extensions/.local/lib/pythonX.Y/site-packages``.

``install``: imports bpy, creates a user extension repository, installs the
zip with ``bpy.ops.extensions.package_install_files(enable_on_install=True)``
and runs the add-on's ``frog.check_engine`` operator, then one generation of
the add-on's CMA-ES (pycma, hidden like mujoco until the zip supplies it).
``no-mujoco``: loads the add-on from the repository without any mujoco and
runs the same operator, which must fail with a message, not a traceback.

The facts it observes go to stdout as one line ``PROBE-RESULT {json}``; the
test makes the assertions. A Python error here exits non-zero.
"""

import importlib.util
import json
import os
import sys
from pathlib import Path

BLOCKED = ("mujoco", "mujoco_core", "cma")
REPO_MODULE = "frog_probe"
ROOT = Path(__file__).resolve().parent.parent


class _RefuseMujoco:
    """A path-entry finder that hides mujoco and delegates everything else."""

    def __init__(self, inner):
        self.inner = inner

    def find_spec(self, fullname, target=None):
        if fullname.partition(".")[0] in BLOCKED:
            return None
        return self.inner.find_spec(fullname, target)

    def invalidate_caches(self):
        if hasattr(self.inner, "invalidate_caches"):
            self.inner.invalidate_caches()


def hide_mujoco_from_current_sys_path():
    """Make every sys.path entry present now unable to supply mujoco."""
    for entry in list(sys.path):
        finder = sys.path_importer_cache.get(entry)
        if finder is None:
            for hook in sys.path_hooks:
                try:
                    finder = hook(entry)
                    break
                except ImportError:
                    continue
        if finder is not None:
            sys.path_importer_cache[entry] = _RefuseMujoco(finder)
    return list(sys.path)


def mujoco_findable():
    return importlib.util.find_spec("mujoco") is not None


def cma_findable():
    return importlib.util.find_spec("cma") is not None


def probe_install(zip_path):
    facts = {"blocked_entries": hide_mujoco_from_current_sys_path()}
    facts["mujoco_findable_before_bpy"] = mujoco_findable()

    import bpy

    facts["blender_version"] = list(bpy.app.version)
    facts["python_version"] = list(sys.version_info[:2])
    facts["user_resources"] = os.environ.get("BLENDER_USER_RESOURCES", "")
    facts["extensions_dir"] = bpy.utils.user_resource("EXTENSIONS")

    repo = bpy.context.preferences.extensions.repos.new(
        name="Frog probe", module=REPO_MODULE, source="USER"
    )
    facts["repo_directory"] = repo.directory
    facts["mujoco_findable_before_install"] = mujoco_findable()
    facts["cma_findable_before_install"] = cma_findable()

    facts["install_result"] = sorted(bpy.ops.extensions.package_install_files(
        filepath=str(zip_path), repo=REPO_MODULE, enable_on_install=True
    ))
    addon_module = f"bl_ext.{REPO_MODULE}.frog_jump"
    facts["addon_enabled"] = addon_module in bpy.context.preferences.addons
    module = sys.modules.get(addon_module)
    facts["addon_file"] = getattr(module, "__file__", None)

    # The operator imports mujoco: from here on only the extension's copy exists.
    facts["operator_result"] = sorted(bpy.ops.frog.check_engine())
    mujoco = sys.modules.get("mujoco")
    facts["mujoco_file"] = getattr(mujoco, "__file__", None)
    facts["mujoco_version"] = getattr(mujoco, "__version__", None)
    engine = sys.modules[f"{addon_module}.operators.engine"]
    report = engine.check_engine("muscle")
    facts["report_summary"] = report.summary()
    facts["report_mujoco_dir"] = report.mujoco_dir

    site_packages = Path(mujoco.__file__).resolve().parents[1]
    facts["mujoco_extension_modules"] = sorted(
        p.name for p in (site_packages / "mujoco").glob("_*.so")
    ) + sorted(p.name for p in (site_packages / "mujoco").glob("_*.pyd"))
    facts["local_lib_dirs"] = sorted(
        p.name for p in (Path(facts["extensions_dir"]) / ".local" / "lib").iterdir()
    )
    facts["local_dist_infos"] = sorted(
        p.name for p in site_packages.glob("*.dist-info")
    )

    # The add-on's CMA-ES, on pycma from the zip's wheel: one generation.
    cmaes = importlib.import_module(f"{addon_module}.frog_addon.optimize.cmaes")
    facts["cma_file"] = sys.modules["cma"].__file__
    facts["cma_version"] = sys.modules["cma"].__version__
    optimizer = cmaes.Cmaes(cmaes.CmaesSettings(2, 3), seed=1)
    generation = optimizer.ask()
    report = optimizer.tell((generation.genomes ** 2).sum(axis=(1, 2)))
    facts["cmaes_evaluations"] = report.evaluations
    facts["cmaes_networks"] = optimizer.settings.networks_per_generation

    bpy.ops.preferences.addon_disable(module=addon_module)
    facts["operator_after_disable"] = hasattr(bpy.types, "FROG_OT_check_engine")
    return facts


def probe_no_mujoco():
    facts = {"blocked_entries": hide_mujoco_from_current_sys_path()}
    import bpy

    facts["mujoco_findable"] = mujoco_findable()
    spec = importlib.util.spec_from_file_location(
        "frog_jump", ROOT / "__init__.py", submodule_search_locations=[str(ROOT)]
    )
    addon = importlib.util.module_from_spec(spec)
    sys.modules["frog_jump"] = addon
    spec.loader.exec_module(addon)
    addon.register()
    try:
        # bpy.ops turns an operator's ERROR report into a RuntimeError.
        try:
            facts["operator_result"] = sorted(bpy.ops.frog.check_engine())
            facts["operator_error"] = None
        except RuntimeError as exc:
            facts["operator_result"] = None
            facts["operator_error"] = str(exc)
    finally:
        addon.unregister()
    facts["mujoco_imported"] = "mujoco" in sys.modules
    return facts


def main(argv):
    if argv[:1] == ["install"] and len(argv) == 2:
        facts = probe_install(Path(argv[1]).resolve())
    elif argv == ["no-mujoco"]:
        facts = probe_no_mujoco()
    else:
        print(__doc__, file=sys.stderr)
        return 2
    print("PROBE-RESULT " + json.dumps(facts), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
