"""Reads and writes ROS 2 MCAP bags with the `mcap` and `mcap-ros2-support` packages
(implementations we did not write), for the bag interoperability tests."""
import argparse
import json
import sys

from mcap.reader import make_reader, NonSeekingReader
from mcap_ros2.decoder import DecoderFactory
from mcap_ros2.writer import Writer


def to_plain(msg):
    if isinstance(msg, (list, tuple)):
        return [to_plain(m) for m in msg]
    if hasattr(msg, "__slots__"):
        return {k: to_plain(getattr(msg, k)) for k in msg.__slots__}
    if isinstance(msg, bytes):
        return list(msg)
    if isinstance(msg, float) and msg != msg:
        return None  # NaN ("not measured") is not JSON
    return msg


def read(path, linear):
    with open(path, "rb") as f:
        reader = NonSeekingReader(f, decoder_factories=[DecoderFactory()]) if linear else make_reader(f, decoder_factories=[DecoderFactory()])
        # A non-seeking reader can be read only once: its header comes with the messages.
        out = {"profile": None if linear else reader.get_header().profile, "messages": []}
        try:
            for schema, channel, message, decoded in reader.iter_decoded_messages(log_time_order=not linear):
                out["messages"].append({
                    "topic": channel.topic,
                    "type": schema.name,
                    "schema_encoding": schema.encoding,
                    "message_encoding": channel.message_encoding,
                    "log_time": message.log_time,
                    "data": to_plain(decoded),
                })
        except Exception as e:  # a truncated recording ends with an error after its last chunk
            if not linear:
                raise
            out["stopped_by"] = f"{type(e).__name__}: {e}"
    print(json.dumps(out))


def write(path, count):
    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("std_msgs/msg/String", "string data")
        for i in range(count):
            t = 1_700_000_000_000_000_000 + i * 20_000_000  # 50 Hz
            w.write_message(topic="/command", schema=schema, message={"data": f"python {i}"}, log_time=t, publish_time=t)
        w.finish()


# A type wia has no definition or Rust struct for, with a nested type of its own package and
# standard dependencies, as rosbag2 stores it: the type's text, then each dependency after a
# line of `=` and `MSG: pkg/Type`.
SEP = "=" * 80 + "\n"
BATTERY_MSGDEF = (
    "std_msgs/Header header\nfloat32 voltage\nacme_msgs/Cell[] cells\nstring[<=4] tags\n"
    + SEP + "MSG: acme_msgs/Cell\nstring name\nfloat64 charge\nint16[3] temperatures\n"
    + SEP + "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"
    + SEP + "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
)


def battery(i):
    return {
        "header": {"stamp": {"sec": 100 + i, "nanosec": 7}, "frame_id": "battery"},
        "voltage": 48.5 - i * 0.25,
        "cells": [
            {"name": f"cell{k}", "charge": 0.5 + 0.125 * k + i, "temperatures": [20 + k, 21 + k, -3]}
            for k in range(2)
        ],
        "tags": ["main"],
    }


def write_custom(path, count):
    with open(path, "wb") as f:
        w = Writer(f)
        schema = w.register_msgdef("acme_msgs/msg/Battery", BATTERY_MSGDEF)
        for i in range(count):
            t = 1_700_000_000_000_000_000 + i * 20_000_000  # 50 Hz
            w.write_message(topic="/battery", schema=schema, message=battery(i), log_time=t, publish_time=t)
        w.finish()


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["read", "read-linear", "write", "write-custom"])
    p.add_argument("path")
    p.add_argument("--count", type=int, default=10)
    a = p.parse_args()
    if a.mode == "write":
        write(a.path, a.count)
    elif a.mode == "write-custom":
        write_custom(a.path, a.count)
    else:
        read(a.path, a.mode == "read-linear")
    return 0


if __name__ == "__main__":
    sys.exit(main())
