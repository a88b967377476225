"""Robots played with Eclipse Cyclone DDS (the `cyclonedds` wheel) against
`formctl ros2 node`: run by tests/test_ros2.py inside a network namespace of
its own (only loopback, multicast routed to it), never directly.

It speaks ROS 2's DDS names (topics `rt/<ns>/pose` and `rt/<ns>/cmd_vel`,
types `geometry_msgs::msg::dds_::PoseStamped_` and `...::Twist_`), moves
each robot by the Robotarium's Euler step on the command it receives, and
writes what happened as JSON:

    python dds_robots.py CONFIG.json OUT.json

CONFIG: formctl (the command), scenario (file), sets (list of KEY=VALUE),
start ([[x, y, theta], ...] per robot), period, steps (lockstep steps to
play), mode ("lockstep", "sigint" or "stale"), bad_poses (bool: send a NaN
pose and one in frame "map" at every step before the real one), node_steps
(the node's --steps, or null), silent_robot, silent_after (stale mode);
and the `[ros2]` keys the node was given: pose_type ("pose_stamped", the
default, or "odometry": nav_msgs/Odometry), pose_topic (default "pose"),
stamped (commands are TwistStamped; their stamps are reported), target
([x, y]: published as a PoseStamped on rt/formation/target with every
round of poses).
"""


import json
import math
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass
from typing import Dict, List, Optional

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
import cyclonedds.idl.types as types
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: types.int32
    nanosec: types.uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: types.float64
    y: types.float64
    z: types.float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: types.float64
    y: types.float64
    z: types.float64
    w: types.float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: types.float64
    y: types.float64
    z: types.float64


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class TwistStamped(IdlStruct, typename="geometry_msgs::msg::dds_::TwistStamped_"):
    header: Header
    twist: Twist


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: types.array[types.float64, 36]


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: types.array[types.float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


def odometry_msg(stamped: PoseStamped, child: str) -> Odometry:
    """The same pose as nav_msgs/Odometry (no twist, zero covariances)."""
    zero = Vector3(x=0.0, y=0.0, z=0.0)
    return Odometry(
        header=stamped.header,
        child_frame_id=child,
        pose=PoseWithCovariance(pose=stamped.pose, covariance=[0.0] * 36),
        twist=TwistWithCovariance(twist=Twist(linear=zero, angular=zero), covariance=[0.0] * 36),
    )


def pose_msg(t_ns: int, x: float, y: float, theta: float, frame: str = "world") -> PoseStamped:
    return PoseStamped(
        header=Header(stamp=Time(sec=t_ns // 1_000_000_000, nanosec=t_ns % 1_000_000_000), frame_id=frame),
        pose=Pose(
            position=Point(x=x, y=y, z=0.0),
            orientation=Quaternion(x=0.0, y=0.0, z=math.sin(theta / 2), w=math.cos(theta / 2)),
        ),
    )


def euler(pose: List[float], v: float, omega: float, dt: float) -> List[float]:
    """The Robotarium simulator's step (rps robotarium.py, step()), in its
    operation order: x += dt cos(theta) v, y += dt sin(theta) v,
    theta += dt omega, then theta = atan2(sin theta, cos theta)."""
    x, y, th = pose
    th2 = th + dt * omega
    return [x + dt * math.cos(th) * v, y + dt * math.sin(th) * v, math.atan2(math.sin(th2), math.cos(th2))]


class Robots:
    def __init__(self, n: int, cfg: dict) -> None:
        self.n = n
        self.odometry = cfg.get("pose_type", "pose_stamped") == "odometry"
        self.stamped = bool(cfg.get("stamped", False))
        pose_topic = cfg.get("pose_topic", "pose")
        self.dp = DomainParticipant(0)
        # A reliable pose writer: the node's best-effort reader matches it.
        pose_qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
        cmd_qos = Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10))
        self.writers = []
        self.readers = []
        self.last: List[Optional[Twist]] = [None] * n  # the last command each robot received
        # Each robot's command stamps (ns) in arrival order (stamped only).
        self.stamps: List[List[int]] = [[] for _ in range(n)]
        pose_type = Odometry if self.odometry else PoseStamped
        cmd_type = TwistStamped if self.stamped else Twist
        self.cmd_type = cmd_type
        for i in range(n):
            ns = f"robot{i + 1}"
            self.writers.append(
                DataWriter(self.dp, Topic(self.dp, f"rt/{ns}/{pose_topic}", pose_type), qos=pose_qos))
            self.readers.append(DataReader(self.dp, Topic(self.dp, f"rt/{ns}/cmd_vel", cmd_type), qos=cmd_qos))
        self.target = None
        if cfg.get("target") is not None:
            self.target = DataWriter(self.dp, Topic(self.dp, "rt/formation/target", PoseStamped), qos=pose_qos)

    def publish(self, i: int, msg: PoseStamped) -> None:
        self.writers[i].write(odometry_msg(msg, f"robot{i + 1}/base_link") if self.odometry else msg)

    def take(self, i: int) -> List[Twist]:
        # A writer that goes away leaves an InvalidSample (no data): skipped.
        msgs = [m for m in self.readers[i].take(N=100) if isinstance(m, self.cmd_type)]
        if self.stamped:
            self.stamps[i] += [m.header.stamp.sec * 1_000_000_000 + m.header.stamp.nanosec for m in msgs]
            msgs = [m.twist for m in msgs]
        if msgs:
            self.last[i] = msgs[-1]
        return msgs


def start_node(cfg: dict, extra: List[str]) -> subprocess.Popen:
    args = [cfg["formctl"], "ros2", "node", cfg["scenario"]]
    for s in cfg["sets"]:
        args += ["--set", s]
    args += extra
    return subprocess.Popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def finish(node: subprocess.Popen, timeout: float = 20.0) -> Dict[str, object]:
    try:
        out, err = node.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        node.kill()
        out, err = node.communicate()
        return {"rc": "timeout", "stdout": out, "stderr": err}
    return {"rc": node.returncode, "stdout": out, "stderr": err}


def lockstep(cfg: dict, robots: Robots, node: subprocess.Popen) -> Dict[str, object]:
    n, h, steps = robots.n, cfg["period"], cfg["steps"]
    poses = [list(p) for p in cfg["start"]]
    trajectory = [[list(p) for p in poses]]
    commands: List[List[List[float]]] = []
    deadline = time.monotonic() + 60.0
    for k in range(steps):
        t_ns = round(k * h * 1e9)
        got: List[Optional[Twist]] = [None] * n
        sent_at = -1.0
        while any(g is None for g in got):
            if time.monotonic() > deadline or node.poll() is not None:
                return {"error": f"no command for step {k} from robots {[i + 1 for i in range(n) if got[i] is None]}",
                        "trajectory": trajectory}
            # Step 0 is sent until discovery has matched every reader and
            # writer; later steps once (a repeated stamp gets the same
            # answer, which would be taken for the next step's).
            if sent_at < 0 or (k == 0 and time.monotonic() - sent_at > 0.2):
                if robots.target is not None:
                    robots.target.write(pose_msg(t_ns, *cfg["target"], 0.0))
                for i in range(n):
                    if cfg.get("bad_poses"):
                        robots.publish(i, pose_msg(t_ns, math.nan, poses[i][1], poses[i][2]))
                        robots.publish(i, pose_msg(t_ns, *poses[i], frame="map"))
                    robots.publish(i, pose_msg(t_ns, *poses[i]))
                sent_at = time.monotonic()
            for i in range(n):
                msgs = robots.take(i)
                # The first answer is this step's: the node may already have
                # sent its closing zero command behind it.
                if msgs and got[i] is None:
                    got[i] = msgs[0]
            time.sleep(0.0005)
        if k == 0:
            time.sleep(0.5)  # the repeats' answers, then nothing is in flight
            for i in range(n):
                robots.take(i)
        commands.append([[c.linear.x, c.angular.z] for c in got])
        poses = [euler(poses[i], got[i].linear.x, got[i].angular.z, h) for i in range(n)]
        trajectory.append([list(p) for p in poses])
    return {"trajectory": trajectory, "commands": commands, "stamps": robots.stamps}


def zero_commands(robots: Robots, timeout: float = 10.0) -> List[Optional[List[float]]]:
    """The last command each robot receives before the node is gone."""
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        for i in range(robots.n):
            robots.take(i)
        time.sleep(0.01)
    return [None if c is None else [c.linear.x, c.linear.y, c.angular.z] for c in robots.last]


def main() -> None:
    cfg = json.load(open(sys.argv[1]))
    robots = Robots(len(cfg["start"]), cfg)
    mode = cfg["mode"]
    extra = ["--lockstep"] if mode != "stale" else []
    if cfg.get("node_steps") is not None:
        extra += ["--steps", str(cfg["node_steps"])]
    # "distributed": one node per robot (--robot NS), as on each robot's
    # own computer; the first one's output is reported.
    if cfg.get("distributed"):
        others = [start_node(cfg, extra + ["--robot", f"robot{i + 1}"]) for i in range(1, robots.n)]
        extra = extra + ["--robot", "robot1"]
    else:
        others = []
    node = start_node(cfg, extra)
    result: Dict[str, object] = {}
    try:
        if mode in ("lockstep", "sigint"):
            result.update(lockstep(cfg, robots, node))
            if mode == "sigint":
                node.send_signal(signal.SIGINT)
            result["last"] = zero_commands(robots, timeout=3.0)
        elif mode == "stale":
            result.update(stale(cfg, robots, node))
        result.update(finish(node))
        result["others_rc"] = [finish(o)["rc"] for o in others]
    finally:
        for p in [node, *others]:
            if p.poll() is None:
                p.kill()
                p.wait()
    json.dump(result, open(sys.argv[2], "w"))


def stale(cfg: dict, robots: Robots, node: subprocess.Popen) -> Dict[str, object]:
    """Free-running node: every robot publishes its (fixed) pose at 20 Hz;
    `silent_robot` stops after `silent_after` s. Returns each robot's
    commands with the time they arrived."""
    n = robots.n
    silent, after = cfg["silent_robot"], cfg["silent_after"]
    start = time.monotonic()
    received: List[List[List[float]]] = [[] for _ in range(n)]
    last_pub = -1.0
    while time.monotonic() - start < cfg["play_for"]:
        now = time.monotonic() - start
        if now - last_pub >= 0.05:
            for i in range(n):
                if i == silent and now > after:
                    continue
                robots.publish(i, pose_msg(round(now * 1e9), *cfg["start"][i]))
            last_pub = now
        for i in range(n):
            for c in robots.take(i):
                received[i].append([now, c.linear.x, c.angular.z])
        time.sleep(0.002)
    node.send_signal(signal.SIGINT)
    return {"received": received}


if __name__ == "__main__":
    main()
