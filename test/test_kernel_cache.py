"""The numba cache directory follows the engine's sources (``drillriser_ros.kernel_cache``).

numba does not notice when a kernel calls into another file that changed (numba#1833), so
the package keys the cache directory by a hash of ``drillriser_ros/engine/*.py``: a change of
any byte there gives another directory, the same sources the same one; ``NUMBA_CACHE_DIR``
set by the user wins; only the most recent directories are kept.
"""

from __future__ import annotations

import os
from pathlib import Path

import drillriser_ros
from drillriser_ros import kernel_cache as kc


def test_key_follows_every_source_byte(tmp_path: Path) -> None:
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "b.py").write_text("y = 2\n")
    k0 = kc.source_key(tmp_path, "0.68.1")
    assert kc.source_key(tmp_path, "0.68.1") == k0
    (tmp_path / "b.py").write_text("y = 3\n")
    k1 = kc.source_key(tmp_path, "0.68.1")
    assert k1 != k0
    assert kc.source_key(tmp_path, "0.69.0") != k1  # another numba: another cache
    (tmp_path / "notes.txt").write_text("not source")
    assert kc.source_key(tmp_path, "0.68.1") == k1


def test_configure_makes_the_directory_and_keeps_the_recent_ones(tmp_path: Path,
                                                                   monkeypatch) -> None:
    import numba

    monkeypatch.setattr(numba.config, "CACHE_DIR", numba.config.CACHE_DIR)  # restored after
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    root = tmp_path / "drillriser_ros" / "numba"
    for k in range(6):  # older source versions
        d = root / f"old{k}"
        d.mkdir(parents=True)
        os.utime(d, (1000.0 + k, 1000.0 + k))
    target = kc.configure()
    assert target is not None and Path(target).is_dir()
    assert os.environ["NUMBA_CACHE_DIR"] == target
    assert Path(target).name == kc.source_key(Path(drillriser_ros.__file__).parent / "engine",
                                              kc._numba_version())
    kept = sorted(p.name for p in root.iterdir())
    assert len(kept) == kc.KEEP and Path(target).name in kept
    assert {"old5", "old4", "old3"} <= set(kept)  # the most recent of the old ones


def test_a_cache_directory_set_by_the_user_wins(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert kc.configure() is None
    assert os.environ["NUMBA_CACHE_DIR"] == str(tmp_path / "mine")
    assert not (tmp_path / "drillriser_ros").exists()


def test_the_package_uses_it() -> None:
    import numba

    assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]


def test_fill_loads_what_a_run_calls() -> None:
    """``fill_kernel_cache`` (run by ``make venv``) compiles or loads the paper case's
    static, stepping and snapshot kernels; afterwards a twin of that case steps without
    compiling anything."""
    import numba

    from drillriser_ros.engine.stepper import substep_loop
    from drillriser_ros.engine.twin import fill_kernel_cache
    from drillriser_ros.io.case_file import load_case

    assert fill_kernel_cache(load_case(None)) > 0.0

    before = len(substep_loop.signatures)
    from drillriser_ros.engine import Twin

    twin = Twin(load_case(None))
    twin.set_inputs(vessel_offset=(20.0, 0.0))
    twin.step()
    assert len(substep_loop.signatures) == before
    assert numba.config.CACHE_DIR == os.environ["NUMBA_CACHE_DIR"]
