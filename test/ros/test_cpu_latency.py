"""The CPU wake-up latency request (``solver.cpu_latency_us``, monitors/cpu_latency.py).

The device is replaced by a file in a temporary directory: what the node writes there is
what the kernel's ``/dev/cpu_dma_latency`` would read, and no test changes the machine's
idle states.
"""

from __future__ import annotations

import os
import struct

import pytest
from rclpy.parameter import Parameter

from drillriser_ros.monitors import cpu_latency
from drillriser_ros.monitors.cpu_latency import CpuLatencyRequest


def test_the_request_writes_a_native_32_bit_integer_and_holds_the_file(tmp_path):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    req = CpuLatencyRequest(25, str(device))
    assert req.asked and not req.held
    assert req.open() is None
    assert req.held
    assert req.open() is None  # idempotent: one request
    assert device.read_bytes() == struct.pack("=i", 25)
    assert req.describe() == "25 us held"
    req.close()
    assert not req.held
    req.close()  # idempotent


def test_a_negative_value_makes_no_request(tmp_path):
    device = tmp_path / "cpu_dma_latency"
    req = CpuLatencyRequest(-1, str(device))
    assert not req.asked
    assert req.open() is None
    assert not req.held and not device.exists()
    assert req.describe() == "off"


def test_a_device_that_cannot_be_opened_is_reported_not_raised(tmp_path):
    req = CpuLatencyRequest(0, str(tmp_path / "missing" / "cpu_dma_latency"))
    problem = req.open()
    assert problem is not None and "cannot open" in problem
    assert not req.held
    assert req.describe().startswith("0 us not held: cannot open")


def test_bad_values_are_refused():
    with pytest.raises(ValueError, match="above"):
        CpuLatencyRequest(cpu_latency.MAX_US + 1)
    with pytest.raises(TypeError):
        CpuLatencyRequest(1.5)  # type: ignore[arg-type]


def test_the_context_manager_ends_the_request(tmp_path):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    with CpuLatencyRequest(0, str(device)) as req:
        assert req.held
        fd = req._fd
    assert not req.held
    with pytest.raises(OSError):
        os.fstat(fd)


@pytest.mark.ros
def test_the_node_makes_no_request_by_default(harness_factory):
    h = harness_factory()
    h.advance(0.4)
    assert not h.node.cpu_latency.asked
    assert {kv.key: kv.value for kv in h.status("solver").values}["cpu_latency_request"] == "off"


@pytest.mark.ros
def test_the_node_holds_the_request_while_it_runs(harness_factory, tmp_path, monkeypatch):
    device = tmp_path / "cpu_dma_latency"
    device.write_bytes(b"")
    monkeypatch.setattr(cpu_latency, "DEVICE", str(device))
    h = harness_factory(overrides=[Parameter("solver.cpu_latency_us", value=0)])
    h.advance(0.4)
    assert h.node.cpu_latency.held
    assert device.read_bytes() == struct.pack("=i", 0)
    kv = {kv.key: kv.value for kv in h.status("solver").values}
    assert kv["cpu_latency_request"] == "0 us held"
    h.node.destroy_node()
    assert not h.node.cpu_latency.held


@pytest.mark.ros
def test_the_node_runs_on_when_the_request_is_refused(harness_factory, tmp_path,
                                                        monkeypatch):
    monkeypatch.setattr(cpu_latency, "DEVICE", str(tmp_path / "missing" / "cpu_dma_latency"))
    h = harness_factory(overrides=[Parameter("solver.cpu_latency_us", value=0)])
    assert h.advance(1.0, until=lambda: h.node.engine.counters.steps > 0)
    assert not h.node.cpu_latency.held
    kv = {kv.key: kv.value for kv in h.status("solver").values}
    assert kv["cpu_latency_request"].startswith("0 us not held: cannot open")
