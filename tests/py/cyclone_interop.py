"""Eclipse Cyclone DDS side of the interop test (an independent DDS implementation).

listen  --seconds S --out F : subscribe to the rig's rt/robofly/wrench (WrenchStamped) and
                              rt/robofly/joint_states (JointState); write what arrived as JSON.
publish --out F             : follow rt/clock, publish JointTrajectory chunks on
                              rt/robofly/joint_setpoints (then an empty end-of-stream chunk);
                              write the sent setpoints as JSON.

Types are declared here from the ROS 2 .msg definitions, with the ROS 2 DDS naming
(`pkg::msg::dds_::Type_`) and final extensibility (XCDR1), as rmw_cyclonedds_cpp does.
"""

import argparse
import json
import math
import sys
import time
from dataclasses import dataclass

from cyclonedds.core import Qos, Policy
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl import annotations as annotate
import cyclonedds.idl.types as t
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

JOINTS = ["left_stroke", "left_deviation", "left_rotation",
          "right_stroke", "right_deviation", "right_rotation"]


@dataclass
@annotate.final
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
@annotate.final
class RosDuration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
@annotate.final
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
@annotate.final
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
@annotate.final
class Wrench(IdlStruct, typename="geometry_msgs::msg::dds_::Wrench_"):
    force: Vector3
    torque: Vector3


@dataclass
@annotate.final
class WrenchStamped(IdlStruct, typename="geometry_msgs::msg::dds_::WrenchStamped_"):
    header: Header
    wrench: Wrench


@dataclass
@annotate.final
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header
    name: t.sequence[str]
    position: t.sequence[t.float64]
    velocity: t.sequence[t.float64]
    effort: t.sequence[t.float64]


@dataclass
@annotate.final
class JointTrajectoryPoint(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectoryPoint_"):
    positions: t.sequence[t.float64]
    velocities: t.sequence[t.float64]
    accelerations: t.sequence[t.float64]
    effort: t.sequence[t.float64]
    time_from_start: RosDuration


@dataclass
@annotate.final
class JointTrajectory(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectory_"):
    header: Header
    joint_names: t.sequence[str]
    points: t.sequence[JointTrajectoryPoint]


@dataclass
@annotate.final
class Clock(IdlStruct, typename="rosgraph_msgs::msg::dds_::Clock_"):
    clock: Time


def ns(stamp):
    return stamp.sec * 1_000_000_000 + stamp.nanosec


def reliable(depth):
    return Qos(Policy.Reliability.Reliable(duration(seconds=1)),
               Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


def best_effort(depth):
    return Qos(Policy.Reliability.BestEffort,
               Policy.Durability.Volatile,
               Policy.History.KeepLast(depth))


def listen(args):
    dp = DomainParticipant(args.domain)
    # The rig offers sensor-data QoS (BestEffort) on the wrench: a Reliable reader would
    # not match, so read it BestEffort with a deep queue.
    wr = DataReader(dp, Topic(dp, "rt/robofly/wrench", WrenchStamped), qos=best_effort(5000))
    js = DataReader(dp, Topic(dp, "rt/robofly/joint_states", JointState), qos=reliable(5000))
    wrenches, states = [], []
    end = time.time() + args.seconds
    while time.time() < end:
        for s in wr.take(N=1000):
            if not s.sample_info.valid_data:
                continue
            w = s.wrench
            wrenches.append([ns(s.header.stamp), s.header.frame_id,
                             w.force.x, w.force.y, w.force.z,
                             w.torque.x, w.torque.y, w.torque.z])
        for s in js.take(N=1000):
            if not s.sample_info.valid_data:
                continue
            states.append([ns(s.header.stamp), list(s.name), list(s.position), list(s.velocity)])
        time.sleep(0.002)
    with open(args.out, "w") as f:
        json.dump({"wrench": wrenches, "joint_states": states}, f)
    print(f"cyclone listen: {len(wrenches)} wrench, {len(states)} joint states", file=sys.stderr)


def publish(args):
    dp = DomainParticipant(args.domain)
    clock = DataReader(dp, Topic(dp, "rt/clock", Clock), qos=best_effort(100))
    w = DataWriter(dp, Topic(dp, "rt/robofly/joint_setpoints", JointTrajectory), qos=reliable(100))
    # Wait for the rig's clock (and for the rig's reader to match our writer).
    now = None
    deadline = time.time() + 20
    while now is None and time.time() < deadline:
        for s in clock.take(N=100):
            if s.sample_info.valid_data:
                now = ns(s.clock)
        time.sleep(0.01)
    if now is None:
        sys.exit("cyclone publish: no /clock from the rig")
    while not w.get_matched_subscriptions() and time.time() < deadline:
        time.sleep(0.01)
    time.sleep(0.3)  # let the rig's reader discover us too
    for s in clock.take(N=1000):
        if s.sample_info.valid_data:
            now = max(now, ns(s.clock))
    dt = 1_000_000
    start = now + 300_000_000
    n = args.points
    sent = []
    chunk = 20
    for c0 in range(0, n, chunk):
        pts = []
        for k in range(c0, min(n, c0 + chunk)):
            ts = k * dt * 1e-9
            pos = [0.3 * math.sin(2 * math.pi * 2.0 * ts + j) for j in range(6)]
            pos[2] += 1.5
            pos[5] += 1.5
            vel = [0.3 * 2 * math.pi * 2.0 * math.cos(2 * math.pi * 2.0 * ts + j) for j in range(6)]
            pts.append(JointTrajectoryPoint(pos, vel, [], [], RosDuration(0, (k - c0) * dt)))
            sent.append([start + k * dt, pos])
        stamp = start + c0 * dt
        w.write(JointTrajectory(Header(Time(stamp // 1_000_000_000, stamp % 1_000_000_000), ""),
                                JOINTS, pts))
    end = start + n * dt
    w.write(JointTrajectory(Header(Time(end // 1_000_000_000, end % 1_000_000_000), ""), JOINTS, []))
    time.sleep(0.5)  # keep the writer alive until delivery completes
    with open(args.out, "w") as f:
        json.dump({"setpoints": sent}, f)
    print(f"cyclone publish: {len(sent)} setpoints from t = {start} ns", file=sys.stderr)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("mode", choices=["listen", "publish"])
    ap.add_argument("--out", required=True)
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--points", type=int, default=400)
    ap.add_argument("--domain", type=int, default=0)
    args = ap.parse_args()
    {"listen": listen, "publish": publish}[args.mode](args)


if __name__ == "__main__":
    main()
