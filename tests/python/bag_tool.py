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


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["read", "read-linear", "write"])
    p.add_argument("path")
    p.add_argument("--count", type=int, default=10)
    a = p.parse_args()
    if a.mode == "write":
        write(a.path, a.count)
    else:
        read(a.path, a.mode == "read-linear")
    return 0


if __name__ == "__main__":
    sys.exit(main())
