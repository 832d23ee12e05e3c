#!/usr/bin/env python3
"""Runs a policy exported by `wia export SKILL --out DIR` with NumPy alone.

    python3 scripts/wia_policy.py DIR            # check against DIR/recorded.safetensors

As a library (a Digit stack in Python, once per 50 Hz control period):

    policy = WiaPolicy(DIR)
    policy.start(root_position, root_quaternion_xyzw, frame=0)      # when the skill starts
    obs = policy.observation(robot_observation, root_position, root_quaternion_xyzw, frame)
    action = policy.action(obs)
    targets = policy.targets(action, frame)                           # motor order, rad
    velocities = policy.target_velocities(frame)                      # rad/s (feed-forward)

`robot_observation` is the 69 numbers of policy.json's first seven observation parts
(root height and orientation, root velocities in the heading frame, the 22 observed joint
positions and velocities, the end effectors relative to the root), computed by the stack
from its state estimate and forward kinematics. Then clamp `targets` to
[motor.lower, motor.upper] and to ±safety.max_step_rad of the previous targets.
"""

import json
import math
import sys
from pathlib import Path

import numpy as np

DTYPES = {"F32": "<f4", "F64": "<f8", "I64": "<i8"}


def load_safetensors(path):
    """The tensors of a safetensors file: u64 header length, JSON header, raw data."""
    raw = Path(path).read_bytes()
    n = int.from_bytes(raw[:8], "little")
    header = json.loads(raw[8 : 8 + n])
    data = raw[8 + n :]
    out = {}
    for name, t in header.items():
        if name == "__metadata__":
            continue
        begin, end = t["data_offsets"]
        out[name] = np.frombuffer(data[begin:end], dtype=DTYPES[t["dtype"]]).reshape(t["shape"])
    return out


def quat_matrix(q):
    """Rotation matrix of a unit quaternion (x, y, z, w)."""
    x, y, z, w = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def yaw_matrix(yaw):
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def heading(rotation):
    """Yaw of a rotation matrix's x axis on the ground."""
    return math.atan2(rotation[1, 0], rotation[0, 0])


class WiaPolicy:
    """The exported policy: observation assembly, normaliser, actor, action map."""

    def __init__(self, directory):
        d = Path(directory)
        self.description = json.loads((d / "policy.json").read_text())
        self.t = load_safetensors(d / "policy.safetensors")
        obs = self.description["observation"]
        self.ahead = [int(p["name"].rsplit("_", 1)[1]) for p in obs["parts"] if p["name"].startswith("reference_ahead_")]
        self.previous_action = any(p["name"] == "previous_action" for p in obs["parts"])
        self.layers = [(self.t[l["weight"]], self.t[l["bias"]]) for l in self.description["network"]["layers"]]
        self.motor_q = self.t["reference.motor_q"]
        self.frames = self.motor_q.shape[0]
        self.last_action = np.zeros(len(self.description["motors"]), dtype=np.float32)
        self.anchor = (np.zeros(3), np.eye(3))

    def clamp(self, frame):
        return min(max(int(frame), 0), self.frames - 1)

    def start(self, root_position, root_quaternion_xyzw, frame=0):
        """Places the reference on the robot where it stands (same ground position and
        heading as the reference at `frame`) and forgets the previous action."""
        g = self.clamp(frame)
        ref_p = self.t["reference.root_position"][g]
        ref_yaw = heading(quat_matrix(self.t["reference.root_quaternion_xyzw"][g]))
        yaw = heading(quat_matrix(root_quaternion_xyzw))
        self.set_anchor(root_position[0], root_position[1], yaw, ref_p[0], ref_p[1], ref_yaw)
        self.last_action[:] = 0.0

    def set_anchor(self, x, y, yaw, ref_x=0.0, ref_y=0.0, ref_yaw=0.0):
        """anchor = planar(x, y, yaw) ∘ planar(ref_x, ref_y, ref_yaw)⁻¹."""
        r = yaw_matrix(yaw - ref_yaw)
        self.anchor = (np.array([x, y, 0.0]) - r @ np.array([ref_x, ref_y, 0.0]), r)

    def observation(self, robot_observation, root_position, root_quaternion_xyzw, frame):
        """The policy observation (float64): the robot observation, the phase, the
        reference frames ahead relative to the robot, the previous action."""
        f = self.clamp(frame)
        parts = [np.asarray(robot_observation, dtype=np.float64), [f / max(self.frames - 1, 1)]]
        h_inv = yaw_matrix(heading(quat_matrix(root_quaternion_xyzw))).T
        a_p, a_r = self.anchor
        for k in self.ahead:
            g = self.clamp(f + k)
            p = a_p + a_r @ self.t["reference.root_position"][g]
            r = a_r @ quat_matrix(self.t["reference.root_quaternion_xyzw"][g])
            local = h_inv @ r
            parts += [h_inv @ (p - np.asarray(root_position)), local[:, 0], local[:, 2], self.motor_q[g]]
        if self.previous_action:
            parts.append(self.last_action.astype(np.float64))
        return np.concatenate([np.asarray(p, dtype=np.float64) for p in parts])

    def normalise(self, obs):
        n = self.description["observation"]["normalizer"]
        sd = np.sqrt(np.maximum(self.t["obs_norm.var"], n["var_floor"]))
        return np.clip((obs - self.t["obs_norm.mean"]) / sd, -n["clip"], n["clip"]).astype(np.float32)

    def action(self, obs):
        """The action (policy units) for one raw observation (or a batch, one a row); it
        becomes the previous action of the next observation."""
        h = self.normalise(np.asarray(obs, dtype=np.float64))
        for k, (w, b) in enumerate(self.layers):
            h = h @ w.T + b
            if k + 1 < len(self.layers):
                h = np.maximum(h, 0.0)
        if h.ndim == 1:
            self.last_action = h.astype(np.float32)
        return h

    def targets(self, action, frame):
        """Motor position targets (rad, motor order) for `action` at reference `frame`."""
        a = self.description["action"]
        x = np.asarray(action, dtype=np.float64)
        if a["mode"] == "residual":
            nxt = self.motor_q[np.minimum(np.asarray(frame) + 1, self.frames - 1)]
            return nxt + self.t["action.scale"] * np.clip(x, -a["clip"], a["clip"])
        return self.t["action.centre"] + self.t["action.half_range"] * np.clip(x, -1.0, 1.0)

    def target_velocities(self, frame):
        """The motors' target velocities (rad/s): the reference's when the skill was trained
        with them, else zeros."""
        if not self.description["feedforward_velocity"]["enabled"]:
            return np.zeros(len(self.description["motors"]))
        return self.t["reference.motor_qd"][self.clamp(frame + 1)]


def check(directory):
    """Reproduces the recorded rollout: the observations assembled from the recorded robot
    observations and root poses, the actions from the recorded observations, the targets
    from the recorded actions. Returns the largest differences."""
    p = WiaPolicy(directory)
    r = load_safetensors(Path(directory) / "recorded.safetensors")
    frames = r["frame"]
    actions = p.action(r["observation"])
    targets = p.targets(r["action"], frames)
    p.start(r["root_position"][0], r["root_quaternion_xyzw"][0], frames[0])
    ax, ay, ayaw = r["anchor_xy_yaw"]
    anchor = np.concatenate([p.anchor[0][:2], [math.atan2(p.anchor[1][1, 0], p.anchor[1][0, 0])]])
    obs_diff = 0.0
    for k in range(len(frames)):
        o = p.observation(r["robot_observation"][k], r["root_position"][k], r["root_quaternion_xyzw"][k], frames[k])
        obs_diff = max(obs_diff, float(np.max(np.abs(o - r["observation"][k]))))
        p.last_action = r["action"][k].copy()
    return {
        "steps": int(len(frames)),
        "max_abs_diff_action": float(np.max(np.abs(actions - r["action"]))),
        "max_abs_diff_target_rad": float(np.max(np.abs(targets - r["target"]))),
        "max_abs_diff_observation": obs_diff,
        "max_abs_diff_anchor": float(np.max(np.abs(anchor - [ax, ay, ayaw]))),
    }


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(f"usage: {sys.argv[0]} DIR   (a directory written by `wia export`)")
    print(json.dumps(check(sys.argv[1])))
