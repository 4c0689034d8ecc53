"""The import graph runs one way: the data path inputs -> engine -> publishers and recorders.

Every ``import`` statement of the package (module level, inside functions and under
``TYPE_CHECKING``) is read from the source with :mod:`ast`, relative imports resolved, and
checked against the layers below; a lazy import counts like any other.

    model/      the engine                 imports no other part of the package
    interface   topics, types, QoS (data)  imports no other part of the package
    io/         readers, recorders         model/, interface, errors
    ros/        the live node              model/, io/, interface, errors
    replay/     recordings through twin    model/, io/, ros/, interface, errors
    commands/   the CLI                    anything but cli
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = "drillriser_ros"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE

#: Layer -> parts of the package it must not import.
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "model": ("io", "ros", "replay", "commands", "cli", "interface", "errors"),
    "interface": ("model", "io", "ros", "replay", "commands", "cli"),
    "errors": ("model", "io", "ros", "replay", "commands", "cli", "interface"),
    "io": ("ros", "replay", "commands", "cli"),
    "ros": ("replay", "commands", "cli"),
    "replay": ("commands", "cli"),
    "commands": ("cli",),
}


def _module_name(path: Path) -> str:
    rel = path.relative_to(ROOT.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Absolute names of every module imported by ``path`` (the package's own only)."""
    name = _module_name(path)
    is_pkg = path.name == "__init__.py"
    base = name.split(".") if is_pkg else name.split(".")[:-1]
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[:len(base) - (node.level - 1)]
                mod = ".".join(anchor + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.add(mod)
            out.update(f"{mod}.{a.name}" for a in node.names)  # ``from . import x``
    return {m for m in out if m == PACKAGE or m.startswith(PACKAGE + ".")}


def _layer(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def _violations() -> list[str]:
    bad = []
    for path in sorted(ROOT.rglob("*.py")):
        layer = _layer(_module_name(path))
        forbidden = FORBIDDEN.get(layer or "", ())
        for imported in sorted(_imports(path)):
            if _layer(imported) in forbidden:
                bad.append(f"{path.relative_to(ROOT.parent)} imports {imported}")
    return bad


def test_every_layer_imports_only_what_lies_below_it():
    assert _violations() == []


def test_the_checker_sees_relative_and_lazy_imports(tmp_path, monkeypatch):
    """The check itself: a lazy relative import of ros/ inside io/ is caught."""
    pkg = tmp_path / PACKAGE
    (pkg / "io" / "mcap").mkdir(parents=True)
    (pkg / "__init__.py").write_text("")
    (pkg / "io" / "__init__.py").write_text("")
    (pkg / "io" / "mcap" / "__init__.py").write_text("")
    (pkg / "io" / "mcap" / "log.py").write_text(
        "def f():\n    from ...ros import node\n    from .. import tables\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", pkg)
    assert _violations() == [f"{PACKAGE}/io/mcap/log.py imports {PACKAGE}.ros",
                             f"{PACKAGE}/io/mcap/log.py imports {PACKAGE}.ros.node"]


@pytest.mark.parametrize("module", ["drillriser_ros.interface", "drillriser_ros.io.mcap.log",
                                    "drillriser_ros.io.mcap.cdr", "drillriser_ros.io.mcap.qos"])
def test_interface_and_recorder_import_without_rclpy(module):
    """The topic/QoS table and the recorder are plain data and code: no rclpy at import."""
    import subprocess

    code = (f"import sys, {module}; "
            "sys.exit(1 if 'rclpy' in sys.modules else 0)")
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0
