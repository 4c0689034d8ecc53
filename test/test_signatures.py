"""No function of the package takes more than 15 parameters.

The compiled kernels take their arrays in named bundles (``engine/bundles.py``) and a
constructor with many options groups them (``io.mcap.log.Rotation``), so a signature reads as
what the function works on. ``self`` and ``cls`` are not counted.
"""

from __future__ import annotations

import ast
from pathlib import Path

import drillriser_ros

#: The most parameters a function of the package may take.
LIMIT = 15


def _parameters(fn: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    a = fn.args
    names = [*a.posonlyargs, *a.args, *a.kwonlyargs]
    count = len(names) + (a.vararg is not None) + (a.kwarg is not None)
    if names and names[0].arg in ("self", "cls"):
        count -= 1
    return count


def test_no_function_takes_more_than_fifteen_parameters() -> None:
    root = Path(drillriser_ros.__file__).parent
    long = []
    for path in sorted(root.rglob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                n = _parameters(node)
                if n > LIMIT:
                    long.append(f"{path.relative_to(root)}:{node.lineno} {node.name} ({n})")
    assert not long, "functions with more than 15 parameters:\n" + "\n".join(long)
