"""The code's shape at one or more commits, side by side: Python files and
lines, the `duplicates` pairs, the largest modules and the longest functions.

    python -m tools.code_stats COMMIT HEAD [--top 10]

Each commit's tracked files are read from `git archive` into a temporary
folder (the working tree is not looked at), so any two commits compare the
same way. Lines are a file's physical lines; a function's length runs from
its `def` (decorators excluded) to its last line, nested functions counted in
their parent as well. The pairs are the first line of `duplicates --repo
FOLDER` (the tool library's duplicate finder, on PATH where it is installed);
where it is missing the column says so. Prints markdown tables.
"""

from __future__ import annotations

import argparse
import ast
import io
import re
import shutil
import subprocess
import sys
import tarfile
import tempfile
from dataclasses import dataclass
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parents[1]


@dataclass
class Shape:
    commit: str
    files: int
    lines: int
    pairs: str
    modules: list[tuple[int, str]]  # (lines, path), largest first
    functions: list[tuple[int, str]]  # (lines, path:qualified name), longest first


def extract(commit: str, folder: Path) -> str:
    """The commit's tracked files into `folder`; its short hash."""
    short = subprocess.run(["git", "rev-parse", "--short", commit], cwd=REPO_ROOT, check=True,
                           capture_output=True, text=True).stdout.strip()
    archive = subprocess.run(["git", "archive", "--format=tar", commit], cwd=REPO_ROOT,
                             check=True, capture_output=True).stdout
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(folder, filter="data")
    return short


def functions(tree: ast.AST, prefix: str = ""):
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            name = f"{prefix}{node.name}"
            if not isinstance(node, ast.ClassDef):
                yield node.end_lineno - node.lineno + 1, name
            yield from functions(node, f"{name}.")
        else:
            yield from functions(node, prefix)


def duplicate_pairs(folder: Path) -> str:
    if shutil.which("duplicates") is None:
        return "(duplicates not installed)"
    first = subprocess.run(["duplicates", "--repo", str(folder), "--seconds", "300"],
                           capture_output=True, text=True).stdout.splitlines()[0]
    match = re.match(r"(\d+) pairs of places \((\d+) files read\)", first)
    return f"{match[1]} over {match[2]} files" if match else first


def shape(commit: str, top: int) -> Shape:
    with tempfile.TemporaryDirectory(prefix="frog-code-stats-") as name:
        folder = Path(name)
        short = extract(commit, folder)
        modules, longest = [], []
        for path in sorted(folder.rglob("*.py")):
            relative = str(path.relative_to(folder))
            text = path.read_text()
            modules.append((len(text.splitlines()), relative))
            longest += [(n, f"{relative}:{f}") for n, f in functions(ast.parse(text))]
        pairs = duplicate_pairs(folder)
    modules.sort(key=lambda m: (-m[0], m[1]))
    longest.sort(key=lambda f: (-f[0], f[1]))
    return Shape(short, len(modules), sum(n for n, _ in modules), pairs, modules[:top],
                 longest[:top])


def table(shapes: list[Shape], rows: str, top: int) -> list[str]:
    lines = ["| # | " + " | ".join(s.commit for s in shapes) + " |",
             "|---|" + "---|" * len(shapes)]
    for i in range(top):
        cells = []
        for s in shapes:
            entries = getattr(s, rows)
            cells.append(f"{entries[i][0]} `{entries[i][1]}`" if i < len(entries) else "")
        lines.append(f"| {i + 1} | " + " | ".join(cells) + " |")
    return lines


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("commits", nargs="+", help="commits to compare, in column order")
    parser.add_argument("--top", type=int, default=10, help="modules and functions listed")
    arguments = parser.parse_args(argv)
    shapes = [shape(commit, arguments.top) for commit in arguments.commits]
    out = ["| | " + " | ".join(s.commit for s in shapes) + " |", "|---|" + "---|" * len(shapes)]
    out.append("| Python files | " + " | ".join(str(s.files) for s in shapes) + " |")
    out.append("| Python lines | " + " | ".join(str(s.lines) for s in shapes) + " |")
    out.append("| `duplicates` pairs | " + " | ".join(s.pairs for s in shapes) + " |")
    out += ["", "Largest modules (lines):", ""] + table(shapes, "modules", arguments.top)
    out += ["", "Longest functions (lines):", ""] + table(shapes, "functions", arguments.top)
    print("\n".join(out))
    return 0


if __name__ == "__main__":
    sys.exit(main())
