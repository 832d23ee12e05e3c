"""ROS 2 message types declared for Eclipse Cyclone DDS's Python binding, by their DDS
type names, exactly as rmw_cyclonedds_cpp puts them on the wire. Written from the ROS 2
interface definitions, independently of the Rust code under test."""
from dataclasses import dataclass, field

import cyclonedds.idl.types as t
from cyclonedds.idl import IdlStruct


@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Duration(IdlStruct, typename="builtin_interfaces::msg::dds_::Duration_"):
    sec: t.int32 = 0
    nanosec: t.uint32 = 0


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class String(IdlStruct, typename="std_msgs::msg::dds_::String_"):
    data: str = ""


@dataclass
class JointTrajectoryPoint(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectoryPoint_"):
    positions: t.sequence[t.float64] = field(default_factory=list)
    velocities: t.sequence[t.float64] = field(default_factory=list)
    accelerations: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)
    time_from_start: Duration = field(default_factory=Duration)


@dataclass
class JointTrajectory(IdlStruct, typename="trajectory_msgs::msg::dds_::JointTrajectory_"):
    header: Header = field(default_factory=Header)
    joint_names: t.sequence[str] = field(default_factory=list)
    points: t.sequence[JointTrajectoryPoint] = field(default_factory=list)


@dataclass
class JointState(IdlStruct, typename="sensor_msgs::msg::dds_::JointState_"):
    header: Header = field(default_factory=Header)
    name: t.sequence[str] = field(default_factory=list)
    position: t.sequence[t.float64] = field(default_factory=list)
    velocity: t.sequence[t.float64] = field(default_factory=list)
    effort: t.sequence[t.float64] = field(default_factory=list)


@dataclass
class Log(IdlStruct, typename="rcl_interfaces::msg::dds_::Log_"):
    stamp: Time = field(default_factory=Time)
    level: t.uint8 = 0
    name: str = ""
    msg: str = ""
    file: str = ""
    function: str = ""
    line: t.uint32 = 0


@dataclass
class Cell(IdlStruct, typename="acme_msgs::msg::dds_::Cell_"):
    name: str = ""
    charge: t.float64 = 0.0
    temperatures: t.array[t.int16, 3] = field(default_factory=lambda: [0, 0, 0])


@dataclass
class Battery(IdlStruct, typename="acme_msgs::msg::dds_::Battery_"):
    """A type wia does not know (tests/python/bag_tool.py writes it into a bag)."""
    header: Header = field(default_factory=Header)
    voltage: t.float32 = 0.0
    cells: t.sequence[Cell] = field(default_factory=list)
    tags: t.sequence[str, 4] = field(default_factory=list)


TYPES = {
    "acme_msgs/msg/Battery": Battery,
    "rcl_interfaces/msg/Log": Log,
    "std_msgs/msg/String": String,
    "trajectory_msgs/msg/JointTrajectory": JointTrajectory,
    "sensor_msgs/msg/JointState": JointState,
}


def from_dict(cls, value):
    """Builds a message from plain data (as JSON gives it), recursively."""
    import dataclasses
    import typing

    if not dataclasses.is_dataclass(cls):
        return value
    hints = typing.get_type_hints(cls, include_extras=True)
    kwargs = {}
    for f in dataclasses.fields(cls):
        if f.name not in value:
            continue
        v = value[f.name]
        hint = hints[f.name]
        inner = getattr(hint, "__metadata__", [None])[0]
        sub = getattr(inner, "subtype", None)
        if isinstance(v, list) and dataclasses.is_dataclass(sub):
            kwargs[f.name] = [from_dict(sub, x) for x in v]
        elif isinstance(v, dict):
            kwargs[f.name] = from_dict(hint, v)
        else:
            kwargs[f.name] = v
    return cls(**kwargs)
