"""Every Python example in README.md and docs/*.md runs.

Each fenced block that opens with ```python (not ```bash, ```json or a bare fence) is one test,
named by its file and its index among that file's Python blocks (``docs/dem.md[0]``), so a
failure names the block.

Rules (stated here and, in short, in the README's documentation section):

* The blocks of one file form one script: block k runs in the namespace left by blocks
  0 .. k-1 of the **same file** (fresh for each file, never shared between files), in a
  temporary working directory of that file, so a later block may use names an earlier one
  defined and files it wrote. Each block still runs once: the namespace after each block is
  kept for the next. If an earlier block failed, the later blocks of that file are skipped
  (the earlier failure already fails the run).
* A block preceded (on the line before its fence) by the HTML comment
  ``<!-- docs-test: compile-only REASON -->`` needs something a test machine does not have (a
  SLURM cluster, a running scheduler): it is compiled, and every ``from X import ...`` /
  ``import X`` of a module of this project in it is imported, but it is not run. The reason is
  shown as the test's skip reason after those checks pass.
* Examples must be small: the whole module runs in well under a minute on a warm numba cache.
"""

from __future__ import annotations

import ast
import importlib
import linecache
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
FILES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
FENCE = re.compile(r"^(?P<indent> *)```(?P<info>[^\n`]*)\n(?P<body>.*?)^(?P=indent)```[ \t]*$",
                   re.MULTILINE | re.DOTALL)
COMPILE_ONLY = re.compile(r"<!--\s*docs-test:\s*compile-only\s*(?P<reason>.*?)\s*-->\s*$")
PROJECT_PACKAGES = {"micro", "homogenize", "macro", "studies"}


def python_blocks(path: Path) -> list[dict]:
    """The ```python blocks of ``path``: code, first line number, compile-only reason."""
    text = path.read_text(encoding="utf-8")
    blocks = []
    for match in FENCE.finditer(text):
        if match.group("info").strip().split(" ")[0].lower() not in ("python", "py"):
            continue
        start = text.count("\n", 0, match.start()) + 1
        before = text[:match.start()].rstrip("\n").rsplit("\n", 1)[-1]
        marker = COMPILE_ONLY.search(before)
        indent = len(match.group("indent"))
        code = "\n".join(line[indent:] for line in match.group("body").splitlines())
        blocks.append({"code": code, "line": start,
                       "compile_only": marker.group("reason") if marker else None})
    return blocks


CASES = [(path, k) for path in FILES for k in range(len(python_blocks(path)))]


def _case_id(case) -> str:
    path, k = case
    return f"{path.relative_to(ROOT).as_posix()}[{k}]"


class _FileRun:
    """The state of one file's script: namespace after each block, and the first failure."""

    def __init__(self, path: Path, folder: Path):
        self.path, self.folder = path, folder
        self.blocks = python_blocks(path)
        self.namespace = {"__name__": f"docs_example_{path.stem}"}
        self.done = 0
        self.failed: int | None = None


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    return {}


def _project_imports(tree: ast.AST) -> list[str]:
    names = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names += [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.append(node.module)
    return [n for n in names if n.split(".")[0] in PROJECT_PACKAGES]


def _run_block(run: _FileRun, k: int, monkeypatch) -> str | None:
    """Run block ``k`` of ``run``'s file in its namespace; return a skip reason or None."""
    block = run.blocks[k]
    label = f"{run.path.relative_to(ROOT).as_posix()}[{k}] (line {block['line']})"
    tree = compile(block["code"], label, "exec", flags=ast.PyCF_ONLY_AST, dont_inherit=True)
    code = compile(tree, label, "exec", dont_inherit=True)
    lines = [line + "\n" for line in block["code"].splitlines()]
    linecache.cache[label] = (len(block["code"]), None, lines, label)   # tracebacks show the line
    if block["compile_only"] is not None:
        for module in _project_imports(tree):
            importlib.import_module(module)
        return f"compile-only: {block['compile_only']}"
    monkeypatch.chdir(run.folder)
    exec(code, run.namespace)  # noqa: S102 - the example is the test
    return None


@pytest.mark.parametrize("case", CASES, ids=[_case_id(c) for c in CASES])
def test_example_runs(case, runs, tmp_path_factory, monkeypatch):
    path, k = case
    key = path.relative_to(ROOT).as_posix()
    if key not in runs:
        runs[key] = _FileRun(path, tmp_path_factory.mktemp(path.stem))
    run = runs[key]
    monkeypatch.setenv("MPLBACKEND", "Agg")
    while run.done < k:            # blocks this one depends on (e.g. when run with -k)
        if run.failed is not None:
            break
        try:
            _run_block(run, run.done, monkeypatch)
        except BaseException:
            run.failed = run.done
        run.done += 1
    if run.failed is not None and run.failed < k:
        pytest.skip(f"depends on {key}[{run.failed}], which failed")
    try:
        reason = _run_block(run, k, monkeypatch)
    except BaseException:
        run.failed = k
        raise
    finally:
        run.done = max(run.done, k + 1)
    if reason is not None:
        pytest.skip(reason)


def test_every_file_is_scanned():
    """README.md and every docs page are scanned; the pages with examples yield blocks."""
    assert (ROOT / "README.md") in FILES and (ROOT / "docs" / "physics.md") in FILES
    for name in ("overview.md", "physics.md", "homogenize.md", "dem.md"):
        assert python_blocks(ROOT / "docs" / name), name
    assert all(block["code"].strip() for path in FILES for block in python_blocks(path))
