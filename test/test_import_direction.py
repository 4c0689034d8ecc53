"""The import graph runs one way: the data path inputs -> engine -> publishers and recorders.

Every ``import`` statement of the package (module level, inside functions and under
``TYPE_CHECKING``) is read from the source with :mod:`ast`, relative imports resolved; a lazy
import counts like any other. ``from pkg import name`` is an edge to the module ``pkg.name``
when there is one, else to ``pkg`` itself (its ``__init__``). The graph must have no cycle,
and each part of the package imports only the parts below it:

    errors        the exception types            nothing of the package
    interface     topics, types, QoS (data)      errors
    case/         what the user says             errors
    engine/       the physics and its kernels    case/, errors
    assessments/  results against a standard     engine/, case/, errors
    io/           readers, recorders, figures    assessments/ and below, interface
    monitors/     the shared live logic          io/ and below
    messages/     engine data <-> ROS messages   monitors/ and below
    ros/          the rclpy layer                messages/ and below
    replay/       recordings through the twin    messages/ and below, never ros/
    sweep/        load-case sweeps               io/ and below (no monitors/, messages/)
    commands/     the CLI's sub-commands         anything but cli
    cli           the ``drillriser`` command     anything

``kernel_cache`` imports nothing of the package; the package's own ``__init__`` (its version
and the kernel cache it configures first) imports only ``kernel_cache``, and is imported from
io/ up (a recorder writes the version into its files), never below.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = "drillriser_ros"
ROOT = Path(__file__).resolve().parents[1] / PACKAGE

#: The layer of the package's own ``__init__`` (``drillriser_ros`` itself).
TOP = "__init__"

_BELOW_IO = ("errors", "interface", "case", "engine", "assessments")
_ABOVE_IO = ("monitors", "messages", "ros", "replay", "sweep", "commands", "cli")

#: Layer -> parts of the package it must not import (every folder and top-level module of
#: the package has an entry: a test holds the table complete).
FORBIDDEN: dict[str, tuple[str, ...]] = {
    "errors": ("interface", "case", "engine", "assessments", "io", *_ABOVE_IO,
               "kernel_cache", TOP),
    "interface": ("case", "engine", "assessments", "io", *_ABOVE_IO, "kernel_cache", TOP),
    "case": ("interface", "engine", "assessments", "io", *_ABOVE_IO, "kernel_cache", TOP),
    "engine": ("interface", "assessments", "io", *_ABOVE_IO, "kernel_cache", TOP),
    "assessments": ("interface", "io", *_ABOVE_IO, "kernel_cache", TOP),
    "io": (*_ABOVE_IO, "kernel_cache"),
    "monitors": ("messages", "ros", "replay", "sweep", "commands", "cli", "kernel_cache"),
    "messages": ("ros", "replay", "sweep", "commands", "cli", "kernel_cache"),
    "ros": ("replay", "sweep", "commands", "cli", "kernel_cache"),
    "replay": ("ros", "sweep", "commands", "cli", "kernel_cache"),
    "sweep": ("monitors", "messages", "ros", "replay", "commands", "cli", "kernel_cache"),
    "commands": ("cli",),
    "cli": (),
    "kernel_cache": (*_BELOW_IO, "io", *_ABOVE_IO, TOP),
    TOP: (*_BELOW_IO, "io", *_ABOVE_IO),
}


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules(root: Path) -> dict[str, Path]:
    """Module name -> source file, for every module of the package at ``root``."""
    return {_module_name(p, root): p for p in sorted(root.rglob("*.py"))}


def _import_froms(path: Path, root: Path) -> list[tuple[str, list[str]]]:
    """(absolute module, imported names) of every ``import`` statement of ``path``; a plain
    ``import a.b`` gives ("a.b", [])."""
    name = _module_name(path, root)
    base = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    out: list[tuple[str, list[str]]] = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.extend((a.name, []) for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                anchor = base[:len(base) - (node.level - 1)]
                mod = ".".join(anchor + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            out.append((mod, [a.name for a in node.names]))
    return out


def _imports(path: Path, root: Path, modules: dict[str, Path]) -> set[str]:
    """The package's own modules imported by ``path``: ``from pkg import name`` is the
    module ``pkg.name`` when there is one, else ``pkg``."""
    out: set[str] = set()
    for mod, names in _import_froms(path, root):
        if not names:
            out.add(mod)
        for n in names:
            out.add(f"{mod}.{n}" if f"{mod}.{n}" in modules else mod)
    return {m for m in out if m == PACKAGE or m.startswith(PACKAGE + ".")}


def import_graph(root: Path) -> dict[str, set[str]]:
    """Module -> the package's modules it imports (itself left out)."""
    modules = _modules(root)
    return {m: _imports(p, root, modules) - {m} for m, p in modules.items()}


def find_cycle(graph: dict[str, set[str]]) -> list[str]:
    """One import cycle ``[a, b, ..., a]`` of ``graph``, or [] when there is none."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(m: str) -> list[str]:
        state[m] = 1
        path.append(m)
        for n in sorted(graph.get(m, ())):
            if state.get(n) == 1:
                return path[path.index(n):] + [n]
            if n not in state and (cycle := visit(n)):
                return cycle
        path.pop()
        state[m] = 2
        return []

    for m in sorted(graph):
        if m not in state and (cycle := visit(m)):
            return cycle
    return []


def _layer(module: str) -> str:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else TOP


def _violations(root: Path | None = None) -> list[str]:
    root = root or ROOT
    bad = []
    for module, imported in sorted(import_graph(root).items()):
        forbidden = FORBIDDEN.get(_layer(module), ())
        path = _modules(root)[module].relative_to(root.parent)
        bad += [f"{path} imports {m}" for m in sorted(imported) if _layer(m) in forbidden]
    return bad


def _private_imports(root: Path) -> list[str]:
    """``from module import _name`` of another module of the package (dunders are public)."""
    modules = _modules(root)
    bad = []
    for module, path in modules.items():
        for mod, names in _import_froms(path, root):
            if mod != PACKAGE and not mod.startswith(PACKAGE + "."):
                continue
            for n in names:
                source = f"{mod}.{n}" if f"{mod}.{n}" in modules else mod
                private = n.startswith("_") and not (n.startswith("__") and n.endswith("__"))
                if private and source != module:
                    bad.append(f"{path.relative_to(root.parent)} imports {n} from {mod}")
    return bad


def _package(tmp_path: Path, files: dict[str, str]) -> Path:
    """A small package ``drillriser_ros`` under ``tmp_path`` with ``files`` (relative path ->
    source); every folder gets an empty ``__init__.py`` unless given."""
    pkg = tmp_path / PACKAGE
    for rel, text in files.items():
        f = pkg / rel
        f.parent.mkdir(parents=True, exist_ok=True)
        f.write_text(text)
    for d in [pkg, *(p for p in pkg.rglob("*") if p.is_dir())]:
        if not (d / "__init__.py").exists():
            (d / "__init__.py").write_text("")
    return pkg


# ---------------------------------------------------------------------------- cycles
def test_the_import_graph_has_no_cycle():
    cycle = find_cycle(import_graph(ROOT))
    assert not cycle, "import cycle: " + " -> ".join(cycle)


def test_the_cycle_finder_sees_a_lazy_cycle(tmp_path):
    """The check itself: a module-level import one way and a lazy one (inside a function)
    back make a cycle."""
    pkg = _package(tmp_path, {"engine/a.py": "from . import b\n",
                              "engine/b.py": "def f():\n    from .a import thing\n"})
    assert find_cycle(import_graph(pkg)) == [f"{PACKAGE}.engine.a", f"{PACKAGE}.engine.b",
                                             f"{PACKAGE}.engine.a"]


def test_the_cycle_finder_sees_type_checking_imports(tmp_path):
    pkg = _package(tmp_path, {
        "io/a.py": "from .b import B\n",
        "io/b.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n"
                   "    from drillriser_ros.io.a import A\n"})
    assert find_cycle(import_graph(pkg)) == [f"{PACKAGE}.io.a", f"{PACKAGE}.io.b",
                                             f"{PACKAGE}.io.a"]


def test_a_package_importing_its_submodules_is_no_cycle_unless_one_imports_it_back(tmp_path):
    """``__init__`` re-exporting its submodules is fine, and so is a submodule importing a
    sibling by ``from . import sibling``; a submodule importing a name defined in the
    ``__init__`` is a cycle."""
    files = {"replay/__init__.py": "from .run import replay\nVERSION = 1\n",
             "replay/run.py": "from . import engine\ndef replay():\n    pass\n",
             "replay/engine.py": "X = 1\n"}
    assert find_cycle(import_graph(_package(tmp_path / "ok", files))) == []
    files["replay/engine.py"] = "def f():\n    from . import VERSION\n"
    assert find_cycle(import_graph(_package(tmp_path / "bad", files))) == [
        f"{PACKAGE}.replay", f"{PACKAGE}.replay.run", f"{PACKAGE}.replay.engine",
        f"{PACKAGE}.replay"]


# ---------------------------------------------------------------------------- direction
def test_the_table_names_every_part_of_the_package():
    layers = {_layer(m) for m in _modules(ROOT)}
    assert layers == set(FORBIDDEN)
    for layer, forbidden in FORBIDDEN.items():
        assert layer not in forbidden and set(forbidden) <= set(FORBIDDEN), layer


def test_every_layer_imports_only_what_lies_below_it():
    assert _violations() == []


def test_the_checker_sees_relative_and_lazy_imports(tmp_path):
    """The check itself: a lazy relative import of ros/ inside io/ is caught, and a
    ``from ... import name`` of a module is the module."""
    pkg = _package(tmp_path, {
        "ros/node.py": "",
        "io/mcap/log.py": "def f():\n    from ...ros import node\n    from .. import tables\n"
                          "from ...replay import replay\n"})
    assert _violations(pkg) == [f"{PACKAGE}/io/mcap/log.py imports {PACKAGE}.replay",
                                f"{PACKAGE}/io/mcap/log.py imports {PACKAGE}.ros.node"]


def test_no_module_imports_a_private_name_of_another():
    assert _private_imports(ROOT) == []


def test_the_private_name_check_sees_relative_imports(tmp_path):
    pkg = _package(tmp_path, {"engine/a.py": "_X = 1\n__all__ = []\n",
                              "engine/b.py": "def f():\n    from .a import _X, __all__\n"})
    assert _private_imports(pkg) == [f"{PACKAGE}/engine/b.py imports _X from "
                                     f"{PACKAGE}.engine.a"]


# ---------------------------------------------------------------------------- no rclpy
def _imports_without(modules: list[str], forbidden: str = "rclpy") -> subprocess.CompletedProcess:
    """Import ``modules`` in a fresh interpreter; exit 1 (the importing stack on stderr)
    when one of them pulls in ``forbidden`` (default rclpy)."""
    code = (
        "import sys, traceback\n"
        "class Watch:\n"
        "    def find_spec(self, name, path=None, target=None):\n"
        f"        if name == {forbidden!r}:\n"
        "            traceback.print_stack(file=sys.stderr)\n"
        "        return None\n"
        "sys.meta_path.insert(0, Watch())\n"
        f"for m in {modules!r}:\n"
        "    __import__(m)\n"
        f"sys.exit(1 if {forbidden!r} in sys.modules else 0)\n")
    return subprocess.run([sys.executable, "-c", code], check=False, capture_output=True,
                          text=True)


@pytest.mark.parametrize("module", ["drillriser_ros.interface", "drillriser_ros.io.mcap.log",
                                    "drillriser_ros.io.mcap.cdr", "drillriser_ros.io.mcap.qos"])
def test_interface_and_recorder_import_without_rclpy(module):
    """The topic/QoS table and the recorder are plain data and code: no rclpy at import."""
    run = _imports_without([module])
    assert run.returncode == 0, run.stderr


def test_replay_monitors_and_messages_import_without_rclpy():
    """The offline replay, the shared monitors and the message conversions run without a
    ROS 2 client library (message packages only)."""
    names = sorted(_modules(ROOT))
    modules = ["drillriser_ros.replay", "drillriser_ros.replay.run"] + [
        m for m in names if m.startswith(("drillriser_ros.monitors", "drillriser_ros.messages"))]
    run = _imports_without(modules)
    assert run.returncode == 0, run.stderr


def test_the_node_and_the_replay_start_without_scipy_optimize():
    """scipy.optimize (0.1-0.25 s to import) is loaded by the current fit when it first runs,
    not by the modules the node, the replay and the Rerun hooks import at start."""
    modules = ["drillriser_ros.ros.node", "drillriser_ros.replay.run",
               "drillriser_ros.replay.outputs", "drillriser_ros.replay.hooks",
               "drillriser_ros.io.rerun", "drillriser_ros.assessments.current_estimate"]
    run = _imports_without(modules, "scipy.optimize")
    assert run.returncode == 0, run.stderr
