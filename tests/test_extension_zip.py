"""The extension zips: one per platform, both Python ABIs inside, only the add-on.

The ABI decision (docs/extension.md): each platform's zip carries the
mujoco-core wheels for cp311 (Blender 4.2-5.0) and cp313 (Blender 5.1+);
Blender unpacks only the one matching its Python. Every zip also carries
pycma's one pure-Python wheel (cma, py3-none-any) for CMA-ES runs. tests/test_extension_install.py
proves that on both Blender lines; this file checks the zips themselves.
"""

import fnmatch
import glob
import hashlib
import re
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent

PLATFORMS = {
    # Blender platform: the wheel platform tag that serves it.
    "linux-x64": "manylinux_2_27_x86_64.manylinux_2_28_x86_64",
    "windows-x64": "win_amd64",
    "macos-arm64": "macosx_11_0_arm64",
}
PYTHON_TAGS = ("cp311", "cp313")  # Blender 4.2-5.0 and 5.1+


def source_manifest():
    return tomllib.loads((REPO_ROOT / "blender_manifest.toml").read_text())


def pinned(path, name):
    text = (REPO_ROOT / path).read_text()
    found = re.findall(rf"^{re.escape(name)}==(\S+)", text, flags=re.MULTILINE)
    assert len(found) == 1, f"{path}: expected one pin of {name}, found {found}"
    return found[0]


def pinned_wheel_hashes():
    return set(re.findall(r"--hash=sha256:([0-9a-f]{64})", (
        REPO_ROOT / "requirements" / "extension-wheels.txt").read_text()))


def excluded_top_level_dirs():
    patterns = source_manifest()["build"]["paths_exclude_pattern"]
    return {p.strip("/") for p in patterns if p.startswith("/") and p.endswith("/")}


def addon_packages():
    """Top-level Python packages of the add-on (frog_addon, operators, ...)."""
    excluded = excluded_top_level_dirs()
    return sorted(
        d.name for d in REPO_ROOT.iterdir()
        if (d / "__init__.py").is_file() and d.name not in excluded and not d.name.startswith(".")
    )


def cma_wheel():
    return f"cma-{pinned('requirements/extension-wheels.txt', 'cma')}-py3-none-any.whl"


def test_pins_agree_on_one_mujoco_core_and_one_cma():
    version = pinned("requirements/extension-wheels.txt", "mujoco-core")
    assert pinned("requirements/bpy45.txt", "mujoco-core") == version
    assert pinned("requirements/bpy53.txt", "mujoco-core") == version
    cma = pinned("requirements/extension-wheels.txt", "cma")
    for venv in ("bpy45", "bpy53", "core"):  # the one the tests run CMA-ES with
        assert pinned(f"requirements/{venv}.txt", "cma") == cma
    names = [w.rsplit("/", 1)[-1] for w in source_manifest()["wheels"]]
    assert sorted(names) == sorted(
        [cma_wheel()]
        + [
            f"mujoco_core-{version}-{py}-{py}-{tag}.whl"
            for py in PYTHON_TAGS for tag in PLATFORMS.values()
        ]
    )
    assert len(pinned_wheel_hashes()) == len(names)


def test_manifest_declares_what_blender_needs():
    manifest = source_manifest()
    assert manifest["id"] == "frog_jump"
    assert manifest["type"] == "add-on"
    assert manifest["license"] == ["SPDX:GPL-3.0-or-later"]
    assert manifest["blender_version_min"] == "4.2.0"
    assert "blender_version_max" not in manifest  # one zip serves every line
    assert set(manifest["platforms"]) == set(PLATFORMS)
    assert manifest["permissions"]["files"]
    # the lab (benchmarks, studies), the tools and the tests stay out of the zip
    assert {"lab", "tools", "tests"} <= excluded_top_level_dirs()


def test_one_zip_per_platform(extension_zips):
    assert set(extension_zips) == set(PLATFORMS)
    version = source_manifest()["version"]
    for platform, path in extension_zips.items():
        assert path.name == f"frog_jump-{version}-{platform.replace('-', '_')}.zip"


@pytest.mark.parametrize("platform", sorted(PLATFORMS))
def test_zip_holds_both_python_abis_for_its_platform_only(extension_zips, platform):
    with zipfile.ZipFile(extension_zips[platform]) as archive:
        wheels = sorted(n for n in archive.namelist() if n.endswith(".whl"))
        hashes = {hashlib.sha256(archive.read(n)).hexdigest() for n in wheels}
        manifest = tomllib.loads(archive.read("blender_manifest.toml").decode())
    version = pinned("requirements/extension-wheels.txt", "mujoco-core")
    assert wheels == sorted(
        [f"wheels/{cma_wheel()}"]
        + [
            f"wheels/mujoco_core-{version}-{py}-{py}-{PLATFORMS[platform]}.whl"
            for py in PYTHON_TAGS
        ]
    )
    assert hashes <= pinned_wheel_hashes()
    assert manifest["build"]["generated"]["platforms"] == [platform]
    assert sorted(w.removeprefix("./") for w in manifest["build"]["generated"]["wheels"]) == wheels


def test_zip_holds_the_addon_and_nothing_else(extension_zips):
    packages = addon_packages()
    assert {"frog_addon", "operators", "panels", "properties"} <= set(packages)
    assert "lab" not in packages
    allowed_top = {"__init__.py", "blender_manifest.toml", "LICENSE", "wheels", "examples",
                   *packages}
    shipped = ("examples/runs",)  # the example runs Load Example Run replays; no scripts
    expected_files = {
        str(path.relative_to(REPO_ROOT))
        for folder in (*packages, *shipped)
        for path in (REPO_ROOT / folder).rglob("*")
        if path.is_file() and "__pycache__" not in path.parts and path.suffix != ".pyc"
    }
    for path in extension_zips.values():
        with zipfile.ZipFile(path) as archive:
            names = set(archive.namelist())
        stray = sorted(
            n for n in names
            if n.split("/", 1)[0] not in allowed_top
            or (n.startswith("examples/") and not n.startswith(shipped) and not n.endswith("/"))
        )
        assert not stray, f"{path.name} holds files that are not the add-on: {stray}"
        junk = sorted(
            n for n in names
            if any(fnmatch.fnmatch(part, pattern) for part in n.split("/")
                   for pattern in ("__pycache__", "*.pyc", ".*", "*.blend1", "tests"))
        )
        assert not junk, f"{path.name} holds caches or hidden files: {junk}"
        missing = sorted(expected_files - names)
        assert not missing, f"{path.name} lacks add-on files: {missing}"
        assert {"__init__.py", "blender_manifest.toml", "LICENSE"} <= names


def test_each_blender_line_validates_each_zip(extension_zips):
    validators = sorted(glob.glob(str(
        REPO_ROOT / ".venv-bpy*" / "lib" / "python3.*" / "site-packages" / "bpy" / "*"
        / "scripts" / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    )))
    lines = {v.split("/bpy/")[1].split("/")[0] for v in validators}
    assert {"4.5", "5.3"} <= lines, f"blender_ext.py found for {lines} only: run `make setup`"
    for validator in validators:
        for path in extension_zips.values():
            result = subprocess.run(
                [sys.executable, validator, "validate", str(path)], capture_output=True, text=True
            )
            assert result.returncode == 0, f"{validator} rejects {path.name}:\n{result.stdout}"


def test_validator_rejects_a_broken_zip(tmp_path, extension_zips):
    # The validation above must be able to fail: a zip whose manifest lost its id.
    broken = tmp_path / "broken.zip"
    with zipfile.ZipFile(extension_zips["linux-x64"]) as source, \
            zipfile.ZipFile(broken, "w") as target:
        for item in source.infolist():
            data = source.read(item.filename)
            if item.filename == "blender_manifest.toml":
                data = re.sub(rb'(?m)^id = .*$', b"", data)
            target.writestr(item, data)
    validator = glob.glob(str(
        REPO_ROOT / ".venv-bpy45" / "lib" / "python3.*" / "site-packages" / "bpy" / "*"
        / "scripts" / "addons_core" / "bl_pkg" / "cli" / "blender_ext.py"
    ))[0]
    result = subprocess.run(
        [sys.executable, validator, "validate", str(broken)], capture_output=True, text=True
    )
    assert result.returncode != 0
