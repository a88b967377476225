"""run.mcap (`formctl run --mcap`, `RunResult.save(..., mcap=True)`)
decoded by two readers nobody here wrote: rosbags (its own CDR decoder,
types built from the file's ros2msg schemas only) and mcap-ros2-support
(Foxglove's). The poses equal trajectory.csv to 1e-12 and every topic
has one message per record.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest

from conftest import SCENARIOS, read_errors, read_trajectory, run_cli

from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore

SHORT = {"simulation.duration": "6"}


def _sets(values: Dict[str, str]) -> List[str]:
    out: List[str] = []
    for k, v in values.items():
        out += ["--set", f"{k}={v}"]
    return out


def read_with_rosbags(path: Path) -> Dict[str, list]:
    """topic -> [(log time ns, message)], types from the file alone."""
    out: Dict[str, list] = {}
    with AnyReader([path], default_typestore=get_typestore(Stores.EMPTY)) as reader:
        for conn, t, raw in reader.messages():
            out.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return out


def read_with_mcap_ros2(path: Path) -> Dict[str, list]:
    out: Dict[str, list] = {}
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        assert reader.get_header().profile == "ros2"
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def yaw(q) -> float:
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def check_against_run(dir: Path, topics: Dict[str, list], agents: int, edges: int) -> None:
    traj = read_trajectory(dir / "trajectory.csv", agents)
    errors = read_errors(dir / "errors.csv")
    records = len(traj["t"])
    stamps = [round(t * 1e9) for t in traj["t"]]
    expected = {f"/robot{i + 1}/pose" for i in range(agents)}
    expected |= {"/formation/target", "/tf", "/formation/markers", "/formation/errors"}
    assert set(topics) == expected
    for topic, msgs in topics.items():
        assert len(msgs) == records, topic
        assert [t for t, _ in msgs] == stamps, topic
    unicycle = "axle" in traj
    for i in range(agents):
        for r, (_, m) in enumerate(topics[f"/robot{i + 1}/pose"]):
            assert m.header.frame_id == "world"
            assert m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec == stamps[r]
            p = m.pose.position
            want = traj["axle"][r, i] if unicycle else traj["positions"][r, i]
            assert abs(p.x - want[0]) <= 1e-12 and abs(p.y - want[1]) <= 1e-12
            if unicycle:
                th = traj["theta"][r, i]
                d = math.remainder(yaw(m.pose.orientation) - th, 2 * math.pi)
                assert abs(d) <= 1e-12
    for r, (_, m) in enumerate(topics["/formation/target"]):
        p = m.pose.position
        assert abs(p.x - traj["target"][r, 0]) <= 1e-12 and abs(p.y - traj["target"][r, 1]) <= 1e-12
    for r, (_, m) in enumerate(topics["/tf"]):
        assert [x.child_frame_id for x in m.transforms] == [f"robot{i + 1}" for i in range(agents)]
        assert all(x.header.frame_id == "world" for x in m.transforms)
    labels = errors["header"][1 : 1 + agents + edges]
    for r, (_, m) in enumerate(topics["/formation/errors"]):
        assert m.layout.dim[0].label == ",".join(labels)
        data = np.asarray(m.data)
        assert len(data) == agents + edges
        np.testing.assert_array_equal(data[:agents], errors["radial_error"][r])
        np.testing.assert_array_equal(data[agents:], errors["spacing_error"][r])
    for r, (_, m) in enumerate(topics["/formation/markers"]):
        kinds = {x.ns: x for x in m.markers}
        assert {"target", "desired", "edges"} <= set(kinds)
        assert len(kinds["desired"].points) == agents
        assert len(kinds["edges"].points) == 2 * edges


def mcap_run(cli: Path, tmp: Path, scenario: str, sets: Dict[str, str]) -> Path:
    out = tmp / scenario
    run_cli(cli, ["run", str(SCENARIOS / f"{scenario}.toml"), "--out", str(out), "--no-plots",
                  "--quiet", "--mcap", *_sets(sets)])
    assert (out / "run.mcap").is_file()
    return out


@pytest.mark.parametrize("reader", [read_with_rosbags, read_with_mcap_ros2])
def test_run_mcap_of_single_integrators_decodes_to_the_trajectory(cli, tmp_path, reader):
    out = mcap_run(cli, tmp_path, "paper-sampled", SHORT)
    check_against_run(out, reader(out / "run.mcap"), agents=7, edges=7)


@pytest.mark.parametrize("reader", [read_with_rosbags, read_with_mcap_ros2])
def test_run_mcap_of_unicycles_with_a_barrier_decodes_to_the_trajectory(cli, tmp_path, reader):
    out = mcap_run(cli, tmp_path, "robotarium", SHORT)
    topics = reader(out / "run.mcap")
    n = 7  # the Big Dipper
    check_against_run(out, topics, agents=n, edges=len(read_errors(out / "errors.csv")["spacing_edges"]))
    # The barrier is set: one safety circle per robot in every record.
    for _, m in topics["/formation/markers"]:
        assert sum(1 for x in m.markers if x.ns == "safety") == n


def test_save_writes_the_same_mcap_as_the_command(cli, tmp_path):
    import formctl

    out = mcap_run(cli, tmp_path, "paper-sampled", SHORT)
    scenario = formctl.Scenario.load(SCENARIOS / "paper-sampled.toml").with_values({"simulation.duration": 6.0})
    files = formctl.run(scenario).save(tmp_path / "py", plots=False, mcap=True)
    assert str(tmp_path / "py" / "run.mcap") in files
    assert (tmp_path / "py" / "run.mcap").read_bytes() == (out / "run.mcap").read_bytes()
