"""A ROS 2 action client of wia_msgs/action/TrainSkill made of Eclipse Cyclone DDS, speaking
what rmw_cyclonedds_cpp puts on the wire, for the interoperability tests: goals, results and
cancels are requests and replies on `rq/<action>/_action/<service>Request` and
`rr/<action>/_action/<service>Reply`, each sample starting with rmw_cyclonedds's request header
(`cdds_request_header_t`: uint64 client id, int64 sequence number), which the server copies
into its reply; feedback and goal states are the topics `rt/<action>/_action/feedback` and
`…/status`. Types are written from ROS 2's interface definitions (action_msgs,
unique_identifier_msgs, rosidl's action wrappers), not from the Rust code under test.

    train_skill_client.py send --goal JSON [--cancel-after-feedback N] [--timeout S]

prints one JSON object a line: {"ready"}, {"accepted", "stamp"}, {"feedback"} for each of the
goal's feedback messages, {"status"} when its state changes, {"cancel_reply"}, {"result"}."""
import argparse
import dataclasses
import json
import math
import os
import random
import sys
import time
import uuid
from dataclasses import dataclass, field

import cyclonedds.idl.types as t
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from ros_types import Time

ACTION = "wia_msgs::action::dds_::TrainSkill"


@dataclass
class UUID(IdlStruct, typename="unique_identifier_msgs::msg::dds_::UUID_"):
    uuid: t.array[t.uint8, 16] = field(default_factory=lambda: [0] * 16)


@dataclass
class GoalInfo(IdlStruct, typename="action_msgs::msg::dds_::GoalInfo_"):
    goal_id: UUID = field(default_factory=UUID)
    stamp: Time = field(default_factory=Time)


@dataclass
class GoalStatus(IdlStruct, typename="action_msgs::msg::dds_::GoalStatus_"):
    goal_info: GoalInfo = field(default_factory=GoalInfo)
    status: t.int8 = 0


@dataclass
class GoalStatusArray(IdlStruct, typename="action_msgs::msg::dds_::GoalStatusArray_"):
    status_list: t.sequence[GoalStatus] = field(default_factory=list)


@dataclass
class Goal(IdlStruct, typename=ACTION + "_Goal_"):
    request_id: str = ""
    skill_name: str = ""
    prompt: str = ""
    reference_path: str = ""
    init_checkpoint: str = ""
    budget_steps: t.uint64 = 0


@dataclass
class Result(IdlStruct, typename=ACTION + "_Result_"):
    request_id: str = ""
    skill_name: str = ""
    state: str = ""
    checkpoint: str = ""
    steps: t.uint64 = 0
    budget_steps: t.uint64 = 0
    mean_reward: t.float64 = 0.0
    fall_fraction: t.float64 = 0.0
    tracking_error_m: t.float64 = 0.0
    message: str = ""


@dataclass
class Feedback(IdlStruct, typename=ACTION + "_Feedback_"):
    request_id: str = ""
    state: str = ""
    iteration: t.uint32 = 0
    steps: t.uint64 = 0
    budget_steps: t.uint64 = 0
    mean_reward: t.float64 = 0.0
    fall_fraction: t.float64 = 0.0
    steps_per_s: t.float64 = 0.0
    message: str = ""


@dataclass
class FeedbackMessage(IdlStruct, typename=ACTION + "_FeedbackMessage_"):
    goal_id: UUID = field(default_factory=UUID)
    feedback: Feedback = field(default_factory=Feedback)


# Requests and replies: rmw_cyclonedds's header (client id, sequence number) first. Its two
# 8-byte fields keep the message that follows 8-aligned, so one struct has the same bytes.


@dataclass
class SendGoalRequest(IdlStruct, typename=ACTION + "_SendGoal_Request_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    goal_id: UUID = field(default_factory=UUID)
    goal: Goal = field(default_factory=Goal)


@dataclass
class SendGoalReply(IdlStruct, typename=ACTION + "_SendGoal_Response_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    accepted: bool = False
    stamp: Time = field(default_factory=Time)


@dataclass
class GetResultRequest(IdlStruct, typename=ACTION + "_GetResult_Request_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    goal_id: UUID = field(default_factory=UUID)


@dataclass
class GetResultReply(IdlStruct, typename=ACTION + "_GetResult_Response_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    status: t.int8 = 0
    result: Result = field(default_factory=Result)


@dataclass
class CancelGoalRequest(IdlStruct, typename="action_msgs::srv::dds_::CancelGoal_Request_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    goal_info: GoalInfo = field(default_factory=GoalInfo)


@dataclass
class CancelGoalReply(IdlStruct, typename="action_msgs::srv::dds_::CancelGoal_Response_"):
    client: t.uint64 = 0
    sequence: t.int64 = 0
    return_code: t.int8 = 0
    goals_canceling: t.sequence[GoalInfo] = field(default_factory=list)


def qos(latched=False):
    """rcl_action's defaults: reliable, keep last 10, volatile; the status latched (depth 1)."""
    if latched:
        return Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(1),
                   Policy.Durability.TransientLocal)
    return Qos(Policy.Reliability.Reliable(duration(seconds=1)), Policy.History.KeepLast(10),
               Policy.Durability.Volatile)


class Service:
    """One of the action's services, as an rmw_cyclonedds client: a request writer and a reply
    reader that keeps the replies whose header carries this client's id."""

    def __init__(self, dp, action, name, request_type, reply_type, client):
        base = f"{action}/_action/{name}"
        self.writer = DataWriter(dp, Topic(dp, f"rq{base}Request", request_type, qos=qos()), qos=qos())
        self.reader = DataReader(dp, Topic(dp, f"rr{base}Reply", reply_type, qos=qos()), qos=qos())
        self.request_type, self.client, self.sequence = request_type, client, 0

    def matched(self):
        return bool(self.writer.get_matched_subscriptions()) and bool(self.reader.get_matched_publications())

    def send(self, **fields):
        self.sequence += 1
        self.writer.write(self.request_type(client=self.client, sequence=self.sequence, **fields))
        return self.sequence

    def reply(self, sequence):
        """The reply to request `sequence`, if it arrived."""
        for sample in self.reader.take(N=100):
            if sample.sample_info.valid_data and sample.client == self.client and sample.sequence == sequence:
                return sample
        return None


def json_safe(x):
    """NaN (a metric not measured) as null: JSON has no NaN."""
    if isinstance(x, float) and math.isnan(x):
        return None
    if isinstance(x, dict):
        return {k: json_safe(v) for k, v in x.items()}
    if isinstance(x, list):
        return [json_safe(v) for v in x]
    return x


def emit(**kv):
    print(json.dumps(json_safe(kv), allow_nan=False), flush=True)


def plain(x):
    return dataclasses.asdict(x) if dataclasses.is_dataclass(x) else x


def main():
    p = argparse.ArgumentParser()
    p.add_argument("mode", choices=["send"])
    p.add_argument("--action", default="/train_skill")
    p.add_argument("--goal", default="{}", help="the goal's fields as JSON")
    p.add_argument("--cancel-after-feedback", type=int, default=0,
                   help="cancel the goal after this many feedback messages of a running iteration")
    p.add_argument("--timeout", type=float, default=120.0)
    args = p.parse_args()
    deadline = time.time() + args.timeout

    dp = DomainParticipant(int(os.environ.get("ROS_DOMAIN_ID", "0")))
    client = random.getrandbits(63)
    send_goal = Service(dp, args.action, "send_goal", SendGoalRequest, SendGoalReply, client)
    get_result = Service(dp, args.action, "get_result", GetResultRequest, GetResultReply, client)
    cancel = Service(dp, args.action, "cancel_goal", CancelGoalRequest, CancelGoalReply, client)
    feedback = DataReader(dp, Topic(dp, f"rt{args.action}/_action/feedback", FeedbackMessage, qos=qos()), qos=qos())
    status = DataReader(dp, Topic(dp, f"rt{args.action}/_action/status", GoalStatusArray, qos=qos(True)),
                        qos=qos(True))
    services = [send_goal, get_result, cancel]
    while not (all(s.matched() for s in services) and feedback.get_matched_publications()):
        if time.time() > deadline:
            emit(error="no TrainSkill action server matched")
            return 1
        time.sleep(0.05)
    # The server's side of each match may lag ours; volatile requests before it are lost.
    time.sleep(1.0)
    emit(ready=True)

    mine_id = uuid.uuid4().bytes
    goal_id = UUID(uuid=list(mine_id))
    goal = Goal(**json.loads(args.goal))
    sequence = send_goal.send(goal_id=goal_id, goal=goal)
    reply = None
    while reply is None and time.time() < deadline:
        reply = send_goal.reply(sequence)
        time.sleep(0.01)
    if reply is None:
        emit(error="no reply to the goal")
        return 1
    emit(accepted=reply.accepted, stamp=plain(reply.stamp))
    if not reply.accepted:
        return 0

    # As rclpy's ActionClient: ask for the result at once; it comes when the goal ends.
    result_sequence = get_result.send(goal_id=goal_id)
    cancel_sequence, cancel_answered, running_feedback, last_status = None, False, 0, None
    while time.time() < deadline:
        for sample in feedback.take(N=100):
            if not sample.sample_info.valid_data or bytes(sample.goal_id.uuid) != mine_id:
                continue
            emit(feedback=plain(sample.feedback))
            if sample.feedback.state == "running" and sample.feedback.iteration > 0:
                running_feedback += 1
        for sample in status.take(N=100):
            if not sample.sample_info.valid_data:
                continue
            mine = [s.status for s in sample.status_list if bytes(s.goal_info.goal_id.uuid) == mine_id]
            if mine and mine[0] != last_status:
                last_status = mine[0]
                emit(status=last_status)
        if args.cancel_after_feedback and cancel_sequence is None and running_feedback >= args.cancel_after_feedback:
            cancel_sequence = cancel.send(goal_info=GoalInfo(goal_id=goal_id))
        if cancel_sequence is not None and not cancel_answered:
            r = cancel.reply(cancel_sequence)
            if r is not None:
                emit(cancel_reply={"return_code": r.return_code,
                                   "goals_canceling": [bytes(g.goal_id.uuid).hex() for g in r.goals_canceling]})
                cancel_answered = True
        r = get_result.reply(result_sequence)
        if r is not None:
            emit(result={"status": r.status, "result": plain(r.result)}, goal_id=mine_id.hex())
            return 0
        time.sleep(0.01)
    emit(error="no result before the timeout")
    return 1


if __name__ == "__main__":
    sys.exit(main())
