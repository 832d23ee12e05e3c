"""A ROS 2 peer made of Eclipse Cyclone DDS: listens to or publishes a topic, or prints the
CDR bytes of a message, for the interoperability tests. Output is one JSON object a line."""
import argparse
import dataclasses
import json
import os
import sys
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from ros_types import TYPES, from_dict


def qos(args):
    policies = [Policy.History.KeepLast(args.depth)]
    policies.append(Policy.Reliability.BestEffort if args.best_effort else Policy.Reliability.Reliable(duration(seconds=1)))
    policies.append(Policy.Durability.TransientLocal if args.transient_local else Policy.Durability.Volatile)
    return Qos(*policies)


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["listen", "publish", "serialize"])
    p.add_argument("--topic", help="ROS topic name, e.g. /command")
    p.add_argument("--type", required=True)
    p.add_argument("--json", default="{}", help="message to publish or serialize")
    p.add_argument("--count", type=int, default=1)
    p.add_argument("--rate", type=float, default=10.0)
    p.add_argument("--timeout", type=float, default=20.0)
    p.add_argument("--best-effort", action="store_true")
    p.add_argument("--transient-local", action="store_true")
    p.add_argument("--depth", type=int, default=100, help="keep-last history depth")
    p.add_argument("--settle", type=float, default=0.0,
                   help="seconds to wait after the first match before publishing (the other side matches us later)")
    args = p.parse_args()
    cls = TYPES[args.type]

    if args.mode == "serialize":
        print(json.dumps({"cdr_hex": from_dict(cls, json.loads(args.json)).serialize().hex()}), flush=True)
        return 0

    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    topic = Topic(dp, "rt" + args.topic, cls, qos=qos(args))
    deadline = time.time() + args.timeout
    if args.mode == "listen":
        reader = DataReader(dp, topic, qos=qos(args))
        print(json.dumps({"ready": True}), flush=True)
        got = 0
        while got < args.count and time.time() < deadline:
            for sample in reader.take(N=100):
                if not sample.sample_info.valid_data:
                    continue
                print(json.dumps({"message": dataclasses.asdict(sample)}), flush=True)
                got += 1
            time.sleep(0.005)
        return 0 if got >= args.count else 1

    writer = DataWriter(dp, topic, qos=qos(args))
    message = from_dict(cls, json.loads(args.json))
    # Wait for a matched subscriber: volatile samples sent before a match are lost.
    while writer.get_matched_subscriptions() == [] and time.time() < deadline:
        time.sleep(0.05)
    time.sleep(args.settle)
    for i in range(args.count):
        writer.write(message)
        print(json.dumps({"published": i + 1}), flush=True)
        time.sleep(1.0 / args.rate)
    time.sleep(0.5)
    return 0


if __name__ == "__main__":
    sys.exit(main())
