"""Every ``$ drillriser`` command line of docs/mcap.md runs (on a 2 s recording of the coarse
500 m case stored in the file, so the replays stay cheap)."""

import re
import shlex
from pathlib import Path

import pytest

from drillriser_ros.cli import main
from drillriser_ros.io.case_file import dump_case, load_case
from drillriser_ros.io.mcap import read as mcap_read
from drillriser_ros.io.mcap.log import McapLogger
from drillriser_ros.replay import write_synthetic_recording

pytestmark = pytest.mark.io

DOC = Path(__file__).resolve().parents[2] / "docs" / "mcap.md"


def examples() -> list[str]:
    blocks = re.findall(r"```console\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
    return [line.strip()[2:] for block in blocks for line in block.splitlines()
            if line.strip().startswith("$ drillriser ")]


def test_document_has_examples():
    cmds = {shlex.split(line)[1] for line in examples()}
    assert cmds == {"mcap-info", "replay"}


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """rig.mcap (and log/twin.mcap): a 2 s feed logged with the coarse case stored."""
    d = tmp_path_factory.mktemp("docs")
    case = load_case(None, {"water_depth": 500.0, "mesh.element_length": 25.0})
    (d / "my_case.yaml").write_text(dump_case(case))
    write_synthetic_recording(d / "feed.mcap", 2.0, offset_rate=5.0, sea_state_every=1.0,
                              water_depth=500.0)
    s = mcap_read.scan(d / "feed.mcap")
    with McapLogger(d / "rig.mcap", case_yaml=dump_case(case), threaded=False,
                    handle_signals=False) as log:
        for m in mcap_read.sorted_messages(s):
            log.log(m.topic, m.data, m.log_time, msg_type=m.schema_name,
                    publish_time=m.publish_time)
    (d / "log").mkdir()
    (d / "log" / "twin.mcap").write_bytes((d / "rig.mcap").read_bytes())
    return d


@pytest.mark.parametrize("line", examples())
def test_example_runs(line, workdir, capsys, monkeypatch):
    monkeypatch.chdir(workdir)
    argv = shlex.split(line.split("#")[0])[1:]
    assert main(argv) == 0, capsys.readouterr().err
    if "--out" in argv:
        out = workdir / argv[argv.index("--out") + 1]
        assert mcap_read.scan(out).complete
