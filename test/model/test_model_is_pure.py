"""drillriser_ros.engine (and the case it runs) imports numpy, scipy and numba only (STYLE.md
rule 1)."""

from __future__ import annotations

import subprocess
import sys

BLOCKED = ("rclpy", "mcap", "mcap_ros2", "rerun", "matplotlib", "yaml", "dask", "pandas")

SCRIPT = f"""
import importlib.abc, sys
class Block(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split('.')[0] in {BLOCKED!r}:
            raise ImportError('blocked: ' + name)
        return None
sys.meta_path.insert(0, Block())
import pkgutil, importlib
import drillriser_ros.engine as m
for info in pkgutil.iter_modules(m.__path__):
    importlib.import_module('drillriser_ros.engine.' + info.name)
from drillriser_ros.case import Case
from drillriser_ros.engine import Twin
twin = Twin(Case(water_depth=300.0))
twin.step()
print('ok', sorted(k for k in sys.modules if k.split('.')[0] in {BLOCKED!r}))
"""


def test_model_imports_and_steps_with_ros_io_and_plotting_blocked() -> None:
    out = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True,
                         timeout=120)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok []"
