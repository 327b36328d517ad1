"""The docs match the tree: every relative link of README.md and docs/
resolves (the file exists and, for a link into a markdown page, the heading
its #anchor names is there; GitHub's anchors: the heading in lower case,
punctuation dropped, spaces as hyphens), and docs/core_api.md's table of the
core's layers lists each layer's modules."""

import re
from pathlib import Path

import pytest

REPO_ROOT = Path(__file__).resolve().parents[2]
PAGES = [REPO_ROOT / "README.md", *sorted((REPO_ROOT / "docs").rglob("*.md"))]
LINK = re.compile(r"\[[^\]]*\]\(([^)\s]+)\)")


def anchor(heading: str) -> str:
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def anchors(page: Path) -> set[str]:
    return {anchor(h) for h in re.findall(r"^#+ (.*)$", page.read_text(), re.MULTILINE)}


def test_the_anchor_rule_matches_githubs_on_this_projects_headings():
    assert anchor("The GPU backend (MuJoCo Warp)") == "the-gpu-backend-mujoco-warp"
    assert anchor("External check: double pole balancing without velocities") == (
        "external-check-double-pole-balancing-without-velocities")


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO_ROOT)))
def test_every_relative_link_resolves(page):
    broken = []
    for target in LINK.findall(page.read_text()):
        if re.match(r"[a-z]+:", target):  # https:, mailto:
            continue
        path, _, fragment = target.partition("#")
        destination = (page.parent / path) if path else page
        if not destination.exists():
            broken.append(f"{target}: no such file")
        elif fragment and destination.suffix == ".md" and fragment not in anchors(destination):
            broken.append(f"{target}: no heading #{fragment}")
    assert not broken, broken


def test_core_api_lists_every_module_of_each_layer():
    """docs/core_api.md's table of the core's layers names every module and
    package of each layer (frog_addon/<layer>/*.py, <layer>/*/__init__.py)
    and no other."""
    text = (REPO_ROOT / "docs" / "core_api.md").read_text()
    rows = dict(re.findall(r"^\| `(\w+)/` \| ([^|]+) \|", text, re.MULTILINE))
    core = REPO_ROOT / "frog_addon"
    layers = {p.name for p in core.iterdir() if (p / "__init__.py").is_file()}
    assert set(rows) == layers
    for layer, cell in rows.items():
        listed = set(re.findall(r"`(\w+)`", re.sub(r"\([^)]*\)", "", cell)))
        modules = {p.stem for p in (core / layer).glob("*.py") if p.stem != "__init__"}
        modules |= {p.parent.name for p in (core / layer).glob("*/__init__.py")}
        assert listed == modules, layer
