"""Settings shared by every test tier.

Imports neither bpy nor mujoco, so plain core tests pay nothing for it. The
extension fixtures build the zips once per session from the working tree.
"""

import subprocess
import sys
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parent.parent

# The interpreter of each Blender line, made by `make setup`.
BLENDER_LINES = {
    "bpy45": REPO_ROOT / ".venv-bpy45" / "bin" / "python",
    "bpy53": REPO_ROOT / ".venv-bpy53" / "bin" / "python",
}


@pytest.fixture(scope="session")
def blender_python():
    """blender_python(line) -> the interpreter of that Blender line's venv."""

    def find(line):
        python = BLENDER_LINES[line]
        if not python.exists():
            pytest.fail(f"{python} is missing: run `make setup` first")
        return python

    return find


@pytest.fixture(scope="session")
def extension_zips(tmp_path_factory):
    """{blender platform: zip path}, built by tools/build_extension.py."""
    out = tmp_path_factory.mktemp("dist")
    result = subprocess.run(
        [sys.executable, str(REPO_ROOT / "tools" / "build_extension.py"), "--output-dir", str(out)],
        capture_output=True, text=True,
    )
    if result.returncode != 0:
        pytest.fail(f"building the extension failed:\n{result.stdout}\n{result.stderr}")
    zips = {}
    for path in sorted(out.glob("frog_jump-*.zip")):
        platform = path.stem.rsplit("-", 1)[-1].replace("_", "-")
        zips[platform] = path
    return zips
