"""Packaging metadata stays consistent: package.xml, setup.py and the Python package."""

import ast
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
    "python3-numpy",
    "python3-scipy",
    "python3-yaml",
}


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
