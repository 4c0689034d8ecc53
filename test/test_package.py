"""Packaging metadata stays consistent: package.xml, setup.py and the Python package."""

import ast
import re
import sys
import xml.etree.ElementTree as ET
from importlib import metadata
from pathlib import Path

import drillriser_ros

ROOT = Path(__file__).resolve().parents[1]

EXEC_DEPENDS = {
    "rclpy",
    "std_msgs",
    "geometry_msgs",
    "sensor_msgs",
    "visualization_msgs",
    "diagnostic_msgs",
    "rosgraph_msgs",
    "nav_msgs",
    "python3-numpy",
    "python3-scipy",
    "python3-yaml",
    "python3-numba",
    "python3-tqdm",
    "python3-pymap3d",
    "python3-pynmea2",
    "python3-serial",
    "python3-rich",
}

#: rosdep key of each runtime dependency that rosdistro's rosdep/python.yaml has one for.
ROSDEP_KEYS = {
    "numpy": "python3-numpy",
    "scipy": "python3-scipy",
    "pyyaml": "python3-yaml",
    "numba": "python3-numba",
    "tqdm": "python3-tqdm",
    "pymap3d": "python3-pymap3d",
    "pynmea2": "python3-pynmea2",
    "pyserial": "python3-serial",
    "rich": "python3-rich",
    "matplotlib": "python3-matplotlib",
    "pandas": "python3-pandas",
    "mcap-ros2-support": "mcap-ros2-support",
}
#: Extras of setup.py that are runtime dependencies (``ros`` is ROS itself, from rosdep).
RUNTIME_EXTRAS = ("io", "sweep")


def _package_xml() -> ET.Element:
    return ET.parse(ROOT / "package.xml").getroot()


def _setup_call() -> ast.Call:
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "setup":
            return node
    raise AssertionError("setup() call not found in setup.py")


def test_package_xml_parses_and_matches_version():
    root = _package_xml()
    assert root.tag == "package"
    assert root.get("format") == "3"
    assert root.findtext("name") == "drillriser_ros"
    assert root.findtext("version") == drillriser_ros.__version__
    assert root.findtext("license") == "Apache-2.0"
    assert root.findtext("export/build_type") == "ament_python"
    assert {e.text for e in root.findall("exec_depend")} >= EXEC_DEPENDS
    assert "python3-pytest" in {e.text for e in root.findall("test_depend")}


def test_ament_resource_marker_exists():
    marker = ROOT / "resource" / "drillriser_ros"
    assert marker.is_file()


def test_setup_py_declares_console_script():
    call = _setup_call()
    keywords = {kw.arg: kw.value for kw in call.keywords}
    entry_points = ast.literal_eval(keywords["entry_points"])
    assert "drillriser = drillriser_ros.cli:main" in entry_points["console_scripts"]


def test_installed_console_script_entry_point():
    # make test / make demo always pip-install the package into .venv: a missing
    # distribution here is a broken install, not a reason to skip
    dist = metadata.distribution("drillriser_ros")
    assert dist.version == drillriser_ros.__version__
    scripts = {ep.name: ep.value for ep in dist.entry_points if ep.group == "console_scripts"}
    assert scripts.get("drillriser") == "drillriser_ros.cli:main"
    # pip writes the wrapper next to the interpreter, whatever setup.cfg says for colcon.
    assert (Path(sys.prefix) / "bin" / "drillriser").is_file()


def _requirement_names(node: ast.AST, names: dict[str, ast.AST]) -> list[str]:
    """Distribution names of a list of requirement strings (a literal or a name bound to
    one at module level, or a sum of those)."""
    if isinstance(node, ast.Name):
        return _requirement_names(names[node.id], names)
    if isinstance(node, ast.BinOp):
        return _requirement_names(node.left, names) + _requirement_names(node.right, names)
    return [re.split(r"[\[<>=!~; ]", req, maxsplit=1)[0].lower()
            for req in ast.literal_eval(node)]


def _runtime_requirements() -> list[str]:
    tree = ast.parse((ROOT / "setup.py").read_text(encoding="utf-8"))
    names = {t.id: n.value for n in tree.body if isinstance(n, ast.Assign)
             for t in n.targets if isinstance(t, ast.Name)}
    keywords = {kw.arg: kw.value for kw in _setup_call().keywords}
    reqs = _requirement_names(keywords["install_requires"], names)
    extras = keywords["extras_require"]
    assert isinstance(extras, ast.Dict)
    for key, value in zip(extras.keys, extras.values, strict=True):
        if ast.literal_eval(key) in RUNTIME_EXTRAS:
            reqs += _requirement_names(value, names)
    return reqs


def test_every_runtime_dependency_is_declared_in_package_xml():
    """Each install_requires (and io / sweep extras) entry is an <exec_depend> or <depend>
    with its rosdep key, or listed in package.xml's "pip only: no rosdep key" comment
    (dask[distributed] counts as dask and distributed)."""
    text = (ROOT / "package.xml").read_text(encoding="utf-8")
    root = _package_xml()
    declared = {e.text for e in root.findall("exec_depend") + root.findall("depend")}
    pip_only = re.search(r"<!--\s*pip only: no rosdep key[^:]*:(.*?)-->", text, re.S)
    assert pip_only, "package.xml lacks the 'pip only: no rosdep key' comment"
    pip_names = {n.strip() for n in pip_only.group(1).replace("\n", " ").split(",")}
    reqs = _runtime_requirements()
    assert {"numpy", "scipy", "pyyaml", "numba", "fatpack", "tqdm"} <= set(reqs)
    if "dask" in reqs:
        reqs.append("distributed")
    for name in reqs:
        key = ROSDEP_KEYS.get(name)
        if key is not None:
            assert key in declared, f"{name}: <exec_depend>{key}</exec_depend> missing"
            assert name not in pip_names, f"{name} has a rosdep key: not pip only"
        else:
            assert name in pip_names, f"{name}: no rosdep key and not in the pip-only comment"
