"""`formctl ros2 node` against robots played with Eclipse Cyclone DDS (a
DDS implementation nobody here wrote; tests/dds_robots.py), each test in a
network namespace of its own: only loopback, up, with multicast routed to
it, so no discovery packet leaves the machine. A machine that cannot make
one fails these tests; they never skip.

Lockstep with the Robotarium's Euler step must be `formctl run`'s loop
(profile, `euler` stepping): the poses at every step equal trajectory.csv's
to 1e-9.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Dict, List

import numpy as np
import pytest

from conftest import SCENARIOS, read_trajectory, run_cli

HERE = Path(__file__).resolve().parent
NETNS = "ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec \"$@\""
# Cyclone DDS on the namespace's loopback, multicast allowed there.
CYCLONE = (
    "<CycloneDDS><Domain><General><Interfaces><NetworkInterface name=\"lo\" multicast=\"true\"/>"
    "</Interfaces><AllowMulticast>true</AllowMulticast></General></Domain></CycloneDDS>"
)
STEPS = 60
SETS = {"simulation.duration": str(round(STEPS * 0.033, 3)), "simulation.output_interval": "0.033"}


def in_netns(args: List[str], timeout: float) -> subprocess.CompletedProcess:
    """`args` inside a fresh user and network namespace (unshare -rn)."""
    probe = subprocess.run(["unshare", "-rn", "sh", "-c", NETNS, "sh", "true"], capture_output=True, text=True)
    if probe.returncode != 0:
        pytest.fail(
            "cannot create a network namespace for the DDS tests (unshare -rn, ip): "
            f"{probe.stderr.strip()}; these tests need one so that no DDS packet leaves the machine"
        )
    env = {"CYCLONEDDS_URI": CYCLONE, "PATH": "/usr/sbin:/usr/bin:/sbin:/bin"}
    return subprocess.run(["unshare", "-rn", "sh", "-c", NETNS, "sh", *args], capture_output=True, text=True,
                          timeout=timeout, env=env)


def play(cli: Path, tmp: Path, cfg: Dict[str, object], timeout: float = 180.0) -> Dict[str, object]:
    cfg = {"formctl": str(cli), **cfg}
    (tmp / "cfg.json").write_text(json.dumps(cfg))
    out = in_netns([sys.executable, str(HERE / "dds_robots.py"), str(tmp / "cfg.json"), str(tmp / "out.json")],
                   timeout)
    assert out.returncode == 0, f"dds_robots.py failed:\n{out.stdout}\n{out.stderr}"
    result = json.loads((tmp / "out.json").read_text())
    assert "error" not in result, f"{result['error']}\nnode stderr:\n{result.get('stderr')}"
    return result


def reference(cli: Path, tmp: Path, sets: Dict[str, str]) -> Dict[str, np.ndarray]:
    out = tmp / "run"
    args = ["run", str(SCENARIOS / "robotarium.toml"), "--out", str(out), "--no-plots", "--quiet"]
    for k, v in sets.items():
        args += ["--set", f"{k}={v}"]
    run_cli(cli, args)
    return read_trajectory(out / "trajectory.csv", 7)


def robot_config(traj: Dict[str, np.ndarray], sets: Dict[str, str], **extra) -> Dict[str, object]:
    start = [[traj["axle"][0, i, 0], traj["axle"][0, i, 1], traj["theta"][0, i]] for i in range(7)]
    return {"scenario": str(SCENARIOS / "robotarium.toml"), "sets": [f"{k}={v}" for k, v in sets.items()],
            "start": start, "period": 0.033, **extra}


def assert_played_is_run(result: Dict[str, object], traj: Dict[str, np.ndarray]) -> None:
    """The robots' poses at every step equal formctl run's to 1e-9 (the
    heading modulo 2 pi), and the robots moved."""
    played = np.array(result["trajectory"])  # (STEPS + 1, 7, 3)
    assert played.shape == (STEPS + 1, 7, 3)
    worst = 0.0
    for r in range(STEPS + 1):
        for i in range(7):
            dx = played[r, i, :2] - traj["axle"][r, i]
            dth = math.remainder(played[r, i, 2] - traj["theta"][r, i], 2 * math.pi)
            worst = max(worst, float(np.max(np.abs(dx))), abs(dth))
    assert worst <= 1e-9, f"largest difference from formctl run: {worst:.3e}"
    # The robots moved: the comparison is not of two standing formations.
    assert np.max(np.abs(played[-1, :, :2] - played[0, :, :2])) > 0.05


def summary_counts(stderr: str) -> Dict[str, int]:
    m = re.search(r"(\d+) steps, (\d+) commands, (\d+) poses; refused: (\d+) non-finite, (\d+) unknown frame",
                  stderr)
    assert m, stderr
    keys = ["steps", "commands", "poses", "non_finite", "unknown_frame"]
    return dict(zip(keys, map(int, m.groups())))


@pytest.mark.parametrize("barrier,distributed", [("centralized", False), ("none", False), ("none", True)])
def test_lockstep_against_cyclone_robots_is_formctl_run(cli, tmp_path, barrier, distributed):
    """One node for all robots, or (distributed) seven nodes, one per robot
    with --robot NS, each listening only to its own pose and its
    neighbours': both give formctl run's loop."""
    sets = {**SETS, "safety.barrier": barrier}
    traj = reference(cli, tmp_path, sets)
    assert len(traj["t"]) == STEPS + 1
    cfg = robot_config(traj, sets, mode="lockstep", steps=STEPS, node_steps=STEPS, bad_poses=True,
                       distributed=distributed)
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert result["others_rc"] == ([0] * 6 if distributed else [])
    assert_played_is_run(result, traj)
    counts = summary_counts(result["stderr"])
    assert counts["steps"] == STEPS
    # One NaN pose and one in frame "map" per listened-to robot per step,
    # each refused and counted (step 0's repeats, sent until discovery, add
    # more). Robot 1 alone listens to itself and the one it measures.
    listened = 2 if distributed else 7
    assert counts["non_finite"] >= listened * STEPS and counts["unknown_frame"] >= listened * STEPS
    assert counts["non_finite"] == counts["unknown_frame"]
    # --steps reached: every robot's last command is zero.
    assert all(c == [0.0, 0.0, 0.0] for c in result["last"]), result["last"]


def test_odometry_poses_over_cyclone_are_formctl_run(cli, tmp_path):
    """`pose_type = "odometry"`: the robots publish nav_msgs/Odometry on
    rt/<ns>/odom (pose_topic), and the loop is still formctl run's."""
    sets = {**SETS, "ros2.pose_type": "odometry", "ros2.pose_topic": "odom"}
    traj = reference(cli, tmp_path, sets)
    cfg = robot_config(traj, sets, mode="lockstep", steps=STEPS, node_steps=STEPS, pose_type="odometry",
                       pose_topic="odom")
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert_played_is_run(result, traj)
    assert summary_counts(result["stderr"])["steps"] == STEPS


def test_stamped_commands_over_cyclone_are_formctl_run_and_stamped_k_h(cli, tmp_path):
    """`stamped = true`: the commands arrive as TwistStamped; the loop is
    formctl run's, and each command is stamped with its step's time k h
    (the repeats of step 0, sent until discovery, repeat its stamp; the
    closing zero command carries the next step's)."""
    sets = {**SETS, "ros2.stamped": "true"}
    traj = reference(cli, tmp_path, sets)
    cfg = robot_config(traj, sets, mode="lockstep", steps=STEPS, node_steps=STEPS, stamped=True)
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert_played_is_run(result, traj)
    assert all(c == [0.0, 0.0, 0.0] for c in result["last"]), result["last"]
    for i, stamps in enumerate(result["stamps"]):
        assert stamps == sorted(stamps), i
        steps = [round(k * 0.033 * 1e9) for k in range(STEPS + 1)]
        assert sorted(set(stamps)) == steps, (i, sorted(set(stamps))[:5])


def test_target_from_its_topic_is_formctl_run_with_that_target(cli, tmp_path):
    """`target = "topic"`: the robots publish a still target at (0.12, -0.08)
    on rt/formation/target while the node's scenario keeps it at the origin.
    The loop must be formctl run's with target.start = [0.12, -0.08] (a still
    target's velocity from two stamps is 0, the static motion's). Had the
    node kept the scenario's target, it would have steered the same start
    around the origin instead: another loop."""
    node_sets = {**SETS, "ros2.target": "topic"}
    traj = reference(cli, tmp_path, {**SETS, "target.start": "[0.12, -0.08]"})
    cfg = robot_config(traj, node_sets, mode="lockstep", steps=STEPS, node_steps=STEPS, target=[0.12, -0.08])
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert_played_is_run(result, traj)


def test_sigint_sends_every_robot_a_zero_command(cli, tmp_path):
    sets = dict(SETS)
    traj = reference(cli, tmp_path, sets)
    cfg = robot_config(traj, sets, mode="sigint", steps=20, node_steps=None)
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert "stopped by a signal" in result["stderr"]
    # The robots were moving (the last lockstep commands were not zero)...
    assert any(abs(v) > 1e-6 for v, _ in result["commands"][-1])
    # ... and the node's last word to each of them is a zero command.
    assert all(c == [0.0, 0.0, 0.0] for c in result["last"]), result["last"]


def test_node_against_simulated_robots_is_formctl_run_and_its_recording_decodes(cli, tmp_path):
    """`formctl ros2 node --lockstep --record` against `formctl ros2 robots
    --lockstep`: the poses the node received (its recording, read by rosbags
    and by mcap-ros2-support) are formctl run's, step by step."""
    from test_mcap import read_with_mcap_ros2, read_with_rosbags, yaw

    sets = dict(SETS)
    traj = reference(cli, tmp_path, sets)
    rec = tmp_path / "node.mcap"
    set_args = " ".join(f"--set {k}={v}" for k, v in sets.items())
    scen = SCENARIOS / "robotarium.toml"
    script = (
        f"timeout 120 {cli} ros2 robots {scen} --lockstep --steps {STEPS} --quiet {set_args} & r=$!; "
        f"timeout 120 {cli} ros2 node {scen} --lockstep --steps {STEPS + 1} --record {rec} {set_args}; n=$?; "
        "wait $r; m=$?; [ $n -eq 0 ] && [ $m -eq 0 ]"
    )
    out = in_netns(["sh", "-c", script], timeout=180)
    assert out.returncode == 0, f"{out.stdout}\n{out.stderr}"
    # The robots take STEPS steps and publish their last poses, on which
    # the node computes its last step.
    assert f"{STEPS + 1} steps" in out.stderr
    for reader in (read_with_rosbags, read_with_mcap_ros2):
        topics = reader(rec)
        assert set(topics) == {f"/robot{i}/pose" for i in range(1, 8)} | {
            f"/robot{i}/cmd_vel" for i in range(1, 8)} | {"/formation/errors"}
        assert len(topics["/formation/errors"]) == STEPS + 1
        for i in range(7):
            by_step = {}
            for _, m in topics[f"/robot{i + 1}/pose"]:
                ns = m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec
                by_step[round(ns / 33_000_000)] = m.pose
            assert sorted(by_step) == list(range(STEPS + 1))
            for k, p in by_step.items():
                assert abs(p.position.x - traj["axle"][k, i, 0]) <= 1e-9
                assert abs(p.position.y - traj["axle"][k, i, 1]) <= 1e-9
                assert abs(math.remainder(yaw(p.orientation) - traj["theta"][k, i], 2 * math.pi)) <= 1e-9
            # One command per step, then the zero command at the end.
            cmds = topics[f"/robot{i + 1}/cmd_vel"]
            assert len(cmds) >= STEPS + 2
            last = cmds[-1][1]
            assert (last.linear.x, last.angular.z) == (0.0, 0.0)


def test_a_silent_robot_is_stopped_after_stale_after(cli, tmp_path):
    """The node on its own clock: every robot publishes its pose at 20 Hz,
    robot 2 falls silent at 1.5 s; after stale_after (0.3 s) its commands
    are zero and a warning names it, while the others keep moving."""
    sets = {**SETS, "safety.barrier": "none", "ros2.stale_after": "0.3"}
    traj = reference(cli, tmp_path, sets)
    cfg = robot_config(traj, sets, mode="stale", node_steps=None, silent_robot=1, silent_after=1.5,
                       play_for=3.0)
    result = play(cli, tmp_path, cfg)
    assert result["rc"] == 0, result["stderr"]
    assert "warning: robot2: no pose for" in result["stderr"], result["stderr"]
    received = result["received"]
    moving = lambda c: abs(c[1]) > 1e-9 or abs(c[2]) > 1e-9  # noqa: E731
    before = [c for c in received[1] if c[0] < 1.5]
    late = [c for c in received[1] if 1.5 + 0.3 + 0.3 < c[0] < 2.9]
    assert before and all(moving(c) for c in before[-5:]), before[-5:]
    assert late and not any(moving(c) for c in late), late[:5]
    for i in (0, 2, 3):
        assert any(moving(c) for c in received[i] if 1.5 + 0.3 + 0.3 < c[0] < 2.9), i
