"""Read a robofly sweep bag as a pandas or plotting user would, with `rosbags` only: open the
folder through its metadata.yaml, decode `/robofly/wrench` (geometry_msgs/msg/WrenchStamped)
and `/robofly/joint_states` (sensor_msgs/msg/JointState) with rosbags' own Jazzy type store
(no robofly type, no hand-written decoder), and print a JSON summary on stdout.
"""

import json
import sys
from pathlib import Path

from rosbags.highlevel import AnyReader
from rosbags.typesys import Stores, get_typestore


def main(path):
    store = get_typestore(Stores.ROS2_JAZZY)
    out = {"wrench": [], "joint_states": [], "qos": {}, "start_ns": None, "duration_ns": None}
    with AnyReader([Path(path)], default_typestore=store) as reader:
        out["start_ns"] = reader.start_time
        out["duration_ns"] = reader.duration
        conns = [c for c in reader.connections
                 if c.topic in ("/robofly/wrench", "/robofly/joint_states")]
        for c in conns:
            out["qos"][c.topic] = [str(q) for q in getattr(c.ext, "offered_qos_profiles", [])]
        for c, t, raw in reader.messages(connections=conns):
            msg = store.deserialize_cdr(raw, c.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            if c.topic == "/robofly/wrench":
                f, q = msg.wrench.force, msg.wrench.torque
                out["wrench"].append([t, stamp, msg.header.frame_id,
                                      [f.x, f.y, f.z, q.x, q.y, q.z]])
            else:
                out["joint_states"].append([stamp, list(msg.name),
                                            [float(x) for x in msg.position]])
    json.dump(out, sys.stdout)


if __name__ == "__main__":
    main(sys.argv[1])
