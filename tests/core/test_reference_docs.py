"""The reference docs and the product's code say what the software is, not how
it got here: no commit hash, no "issue N" and no date in README.md, in
docs/*.md (but docs/results.md; docs/results/ is the lab notebook, where
commits and dates belong) or in the product's code (its docstrings, comments
and identifiers). The history is CHANGELOG.md's; a measurement keeps its
commit, command and machine under docs/results/.
"""

import re
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
MONTHS = "January|February|March|April|May|June|July|August|September|October|November|December"
ISSUE = re.compile(r"\bissues?\s+#?\d+", re.IGNORECASE)
DATE = re.compile(
    r"\b(?:19|20)\d\d-\d\d-\d\d\b"  # 2026-12-18
    rf"|\b\d{{1,2}}\s+(?:{MONTHS})\b"  # 18 December (2026)
    rf"|\b(?:{MONTHS})\s+(?:\d{{1,2}},?\s+)?(?:19|20)\d\d\b"  # December 18, 2026; December 2026
)
# A float literal's digits look like hex (1.44269504088896338700e00): not a hash.
FLOAT = re.compile(r"\b\d+\.\d+(?:[eE][-+]?\d+)?\b")
# A short or full commit hash: 7 to 40 hex digits with a digit and a letter
# among them, alone or as a part of an identifier (NAME_909B777_TO_X).
HASH = re.compile(r"(?=[0-9a-fA-F]*[0-9])(?=[0-9a-fA-F]*[a-fA-F])[0-9a-fA-F]{7,40}")
PRODUCT_FOLDERS = ("frog_addon", "adapters", "operators", "panels", "properties", "tools")


def reference_docs() -> list[Path]:
    docs = sorted(path for path in (REPO / "docs").glob("*.md") if path.name != "results.md")
    return [REPO / "README.md", *docs]


def product_code() -> list[Path]:
    files = [REPO / "__init__.py", REPO / "Makefile", REPO / "blender_manifest.toml"]
    for folder in PRODUCT_FOLDERS:
        files += sorted(p for p in (REPO / folder).rglob("*") if p.suffix in (".py", ".sh"))
    files += sorted(p for p in (REPO / "examples").glob("*") if p.suffix in (".py", ".sh"))
    return files


def history_marks(text: str) -> list[str]:
    """`line: what` for each commit hash, issue number or date in `text`."""
    found = []
    for number, line in enumerate(text.splitlines(), 1):
        found += [f"{number}: {m.group()!r} (an issue)" for m in ISSUE.finditer(line)]
        found += [f"{number}: {m.group()!r} (a date)" for m in DATE.finditer(line)]
        words = re.split(r"[^0-9A-Za-z]+", FLOAT.sub(" ", line))
        found += [f"{number}: {word!r} (a commit hash?)" for word in words if HASH.fullmatch(word)]
    return found


@pytest.mark.parametrize(
    "path", reference_docs() + product_code(), ids=lambda path: str(path.relative_to(REPO))
)
def test_says_what_the_software_is_not_how_it_got_here(path):
    marks = history_marks(path.read_text(encoding="utf-8"))
    assert not marks, (
        f"{path.relative_to(REPO)} names its history (move it to CHANGELOG.md, a measurement's "
        f"provenance to docs/results/): {marks}"
    )


def test_the_check_finds_hashes_issues_and_dates_and_nothing_else():
    assert history_marks("made at commit 8722dd5, see 909b777.") == [
        "1: '8722dd5' (a commit hash?)", "1: '909b777' (a commit hash?)"]
    assert history_marks("MUSCLE_SUBSTEPS_909B777_TO_FFCA840 = 7") == [
        "1: '909B777' (a commit hash?)", "1: 'FFCA840' (a commit hash?)"]
    assert history_marks("for issue 15 and Issues #7") == [
        "1: 'issue 15' (an issue)", "1: 'Issues #7' (an issue)"]
    assert history_marks("on 2026-12-18, 19 December 2026 and December 2026") == [
        "1: '2026-12-18' (a date)", "1: '19 December' (a date)", "1: 'December 2026' (a date)"]
    # words, numbers, float literals and hashes of files are not commits
    assert history_marks(
        "INV_LN2 = 1.44269504088896338700e00; 1234567 steps; a decade; sha256 of the arrays;"
        " accede, defaced; a float's bits 0x1.0649cae8dd356p+10; May the 4th"
    ) == []
