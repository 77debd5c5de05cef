"""Read a robofly rosbag2 folder with two independent readers and print a JSON summary.

1. `rosbags` (pure-Python rosbag2 reader): opens the folder through metadata.yaml, registers
   the message types from the bag's own ros2msg schemas, deserializes every message.
2. `mcap` + `mcap-ros2-support`: decodes the .mcap with the ros2msg schemas; also lists the
   MCAP metadata records and attachments.

The test compares the summary with what the Rust side wrote.
"""

import json
import sys
from pathlib import Path


def batch_samples(msg):
    """The samples of a robofly_msgs/WrenchBatch in either form, decoded here on our own: the
    force/torque arrays, or the gauge form's C · (code · lsb − tare) (msg/.../WrenchBatch.msg)."""
    codes = list(msg.gauge_code) if hasattr(msg, "gauge_code") else []
    if not codes:
        return [[f.x, f.y, f.z, q.x, q.y, q.z] for f, q in zip(msg.force, msg.torque)]
    c = [float(v) for v in msg.calibration]
    tare = [float(v) for v in msg.gauge_tare_v]
    lsb = float(msg.gauge_lsb_v)
    out = []
    for k in range(len(codes) // 6):
        g = [int(codes[6 * k + j]) * lsb - tare[j] for j in range(6)]
        out.append([sum(c[6 * i + j] * g[j] for j in range(6)) for i in range(6)])
    return out


def with_rosbags(path):
    from rosbags.highlevel import AnyReader
    from rosbags.typesys import Stores, get_typestore, get_types_from_msg

    store = get_typestore(Stores.ROS2_JAZZY)
    out = {"counts": {}, "types": {}, "wrench": [], "batch": [], "setpoints": 0, "chunks": 0}
    with AnyReader([Path(path)], default_typestore=store) as reader:
        # Custom robofly_msgs types: register from the schema text stored in the bag.
        extra = {}
        for c in reader.connections:
            if c.msgtype.startswith("robofly_msgs/") and c.msgdef:
                text = c.msgdef.data if hasattr(c.msgdef, "data") else c.msgdef
                parts = text.split("=" * 80 + "\n")
                extra.update(get_types_from_msg(parts[0], c.msgtype))
                for p in parts[1:]:
                    head, _, body = p.partition("\n")
                    name = head.replace("MSG: ", "").strip()
                    if name.startswith("robofly_msgs/"):
                        extra.update(get_types_from_msg(body, name.replace("/", "/msg/", 1)))
        if extra:
            store.register(extra)
        for c in reader.connections:
            out["types"][c.topic] = c.msgtype
        for c, t, raw in reader.messages():
            msg = store.deserialize_cdr(raw, c.msgtype)
            out["counts"][c.topic] = out["counts"].get(c.topic, 0) + 1
            if c.topic == "/robofly/wrench":
                w = msg.wrench
                out["wrench"].append([msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec,
                                      w.force.x, w.force.y, w.force.z,
                                      w.torque.x, w.torque.y, w.torque.z])
            elif c.topic == "/robofly/wrench_batch":
                t0 = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
                for k, w in enumerate(batch_samples(msg)):
                    out["batch"].append([int(msg.first_index) + k, t0 + k * int(msg.sample_period_ns)]
                                        + w)
            elif c.topic == "/robofly/joint_setpoints":
                out["chunks"] += 1
                out["setpoints"] += len(msg.points)
    return out


def with_mcap(path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    mcaps = sorted(Path(path).glob("*.mcap"))
    out = {"counts": {}, "metadata": {}, "attachments": [], "schemas": {}, "profile": None}
    with open(mcaps[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        out["profile"] = reader.get_header().profile
        for schema, channel, message, decoded in reader.iter_decoded_messages():
            out["counts"][channel.topic] = out["counts"].get(channel.topic, 0) + 1
            out["schemas"][channel.topic] = [schema.name, schema.encoding, channel.message_encoding]
        f.seek(0)
        reader = make_reader(f)
        for m in reader.iter_metadata():
            out["metadata"][m.name] = dict(m.metadata)
        for a in reader.iter_attachments():
            out["attachments"].append([a.name, a.media_type, a.data.decode("utf-8", "replace")])
    return out


def main():
    path = sys.argv[1]
    json.dump({"rosbags": with_rosbags(path), "mcap": with_mcap(path)}, sys.stdout)


if __name__ == "__main__":
    main()
