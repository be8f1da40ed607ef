"""The code as a newcomer reads it: no function longer than 60 lines (docstrings not
counted), and no single-letter module aliases."""

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
SOURCES = sorted((ROOT / "jaxpallet").rglob("*.py"))
LONGEST = 60


def _length(node: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Lines of a function from its ``def`` to its last line, less its docstring's."""
    lines = node.end_lineno - node.lineno + 1
    body = node.body
    if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and isinstance(body[0].value.value, str):
        lines -= body[0].end_lineno - body[0].lineno + 1
    return lines


def functions(path: Path):
    tree = ast.parse(path.read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
            yield node


def test_the_length_rule_counts_what_it_says():
    src = 'def f():\n    """Doc\n    string."""\n    a = 1\n    return a\n'
    [node] = [n for n in ast.walk(ast.parse(src)) if isinstance(n, ast.FunctionDef)]
    assert _length(node) == 3  # def, assignment, return


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(ROOT)))
def test_no_function_over_60_lines(path):
    long = [f"{node.name} ({_length(node)} lines)" for node in functions(path) if _length(node) > LONGEST]
    assert not long, f"{path.relative_to(ROOT)}: {', '.join(long)}"


def _module_aliases(tree: ast.AST):
    """(module, alias) of every ``from jaxpallet... import <module> as <alias>``."""
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("jaxpallet"):
            base = ROOT / Path(*node.module.split("."))
            for alias in node.names:
                if alias.asname and ((base / f"{alias.name}.py").exists() or (base / alias.name).is_dir()):
                    yield alias.name, alias.asname


@pytest.mark.parametrize("path", [*SOURCES, *sorted((ROOT / "tests").glob("*.py"))], ids=lambda p: str(p.relative_to(ROOT)))
def test_no_single_letter_module_aliases(path):
    short = [f"{m} as {a}" for m, a in _module_aliases(ast.parse(path.read_text(encoding="utf-8"))) if len(a) <= 2]
    assert not short, f"{path.relative_to(ROOT)}: {', '.join(short)}"


def test_compile_logs_of_threads_close_each_their_own():
    """Two threads' logs may be equal (both empty): each closes its own (a pallet's
    polynomial laws are assessed in threads)."""
    import threading

    from jaxpallet import _compiles

    inner, go, held = threading.Event(), threading.Event(), []

    def hold():
        with _compiles.compile_log() as log:
            held.append(log)
            inner.set()
            go.wait(10)

    t = threading.Thread(target=hold)
    t.start()
    inner.wait(10)
    with _compiles.compile_log() as mine:
        assert sum(other is mine for other in _compiles._OPEN) == 1 and len(_compiles._OPEN) == 2
    assert [other is held[0] for other in _compiles._OPEN] == [True]  # the other thread's log still open
    go.set()
    t.join(10)
    assert _compiles._OPEN == []
