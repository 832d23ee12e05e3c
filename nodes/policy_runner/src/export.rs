//! Takes a trained policy out of the project: the actor as safetensors with everything a
//! Digit stack needs to run it exactly as [`trainer::policy::Policy`] does — the observation
//! normaliser, the reference motion the observation and the residual actions refer to, the
//! action map, the safety limits — a JSON description of the layout, and a short rollout on
//! the simulated Digit (observations, actions, targets) to check a reimplementation against.
//!
//! safetensors is an 8-byte little-endian header length, a JSON header naming each tensor's
//! dtype, shape and byte range, and the raw little-endian data; it is written here directly.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use digit_sim::{DigitEnv, SimShared};
use nalgebra::{Isometry3, Vector3};
use serde::Serialize;
use serde_json::{Value, json};
use trainer::config::ActionMode;
use trainer::normalizer::VAR_FLOOR;
use trainer::policy::Policy;

use crate::controller::ControllerConfig;
use crate::error::{Result, RunnerError};

/// The network and its constants.
pub const POLICY_FILE: &str = "policy.safetensors";
/// The JSON description.
pub const DESCRIPTION_FILE: &str = "policy.json";
/// The recorded rollout.
pub const RECORDED_FILE: &str = "recorded.safetensors";

/// One tensor: dtype name (`F32`, `F64`, `I64`), shape, little-endian bytes.
struct Tensor {
    dtype: &'static str,
    shape: Vec<usize>,
    bytes: Vec<u8>,
}

fn f64s(shape: &[usize], v: impl IntoIterator<Item = f64>) -> Tensor {
    Tensor {
        dtype: "F64",
        shape: shape.to_vec(),
        bytes: v.into_iter().flat_map(f64::to_le_bytes).collect(),
    }
}

fn f32s(shape: &[usize], v: impl IntoIterator<Item = f32>) -> Tensor {
    Tensor {
        dtype: "F32",
        shape: shape.to_vec(),
        bytes: v.into_iter().flat_map(f32::to_le_bytes).collect(),
    }
}

fn i64s(shape: &[usize], v: impl IntoIterator<Item = i64>) -> Tensor {
    Tensor {
        dtype: "I64",
        shape: shape.to_vec(),
        bytes: v.into_iter().flat_map(i64::to_le_bytes).collect(),
    }
}

/// A safetensors file of `tensors` (in name order) with string `metadata`.
fn safetensors(tensors: &BTreeMap<String, Tensor>, metadata: &BTreeMap<&str, String>) -> Vec<u8> {
    let mut header = serde_json::Map::new();
    header.insert("__metadata__".into(), json!(metadata));
    let mut at = 0;
    for (name, t) in tensors {
        debug_assert_eq!(
            t.bytes.len(),
            t.shape.iter().product::<usize>() * if t.dtype == "F32" { 4 } else { 8 }
        );
        header.insert(
            name.clone(),
            json!({"dtype": t.dtype, "shape": t.shape, "data_offsets": [at, at + t.bytes.len()]}),
        );
        at += t.bytes.len();
    }
    let mut h = Value::Object(header).to_string().into_bytes();
    // The format recommends the data start 8-byte aligned: pad the header with spaces.
    h.resize(h.len().div_ceil(8) * 8, b' ');
    let mut out = Vec::with_capacity(8 + h.len() + at);
    out.extend_from_slice(&(h.len() as u64).to_le_bytes());
    out.extend_from_slice(&h);
    for t in tensors.values() {
        out.extend_from_slice(&t.bytes);
    }
    out
}

/// What [`export`] wrote and measured.
#[derive(Clone, Debug, Serialize, PartialEq)]
pub struct ExportReport {
    /// The skill.
    pub skill: String,
    /// The directory written.
    pub out: String,
    /// Files written, in `out`.
    pub files: Vec<String>,
    /// Observation length.
    pub observation_dim: usize,
    /// Actions (motors).
    pub action_dim: usize,
    /// Control steps recorded.
    pub recorded_steps: usize,
    /// Whether the recorded rollout ended in a fall (it stops there).
    pub recorded_fell: bool,
}

/// Writes `policy` (loaded for the robot in `shared`) into `out`: [`POLICY_FILE`],
/// [`DESCRIPTION_FILE`] and [`RECORDED_FILE`], the last from a rollout of `steps` control
/// steps on the simulated Digit from the reference's first frame (placed 0.5 m ahead,
/// 0.3 m to the right and turned 0.7 rad, so the reference's anchor is not the identity). `controller` gives the
/// safety limits a deployment applies after the policy.
pub fn export(
    mut policy: Policy,
    shared: Arc<SimShared>,
    controller: &ControllerConfig,
    steps: usize,
    out: &Path,
) -> Result<ExportReport> {
    std::fs::create_dir_all(out).map_err(|source| RunnerError::Output {
        path: out.display().to_string(),
        source,
    })?;
    // The error names the file.
    let write =
        |name: &str, bytes: &[u8]| wia_runtime::bag::write_atomically(&out.join(name), bytes);
    let description = describe(&policy, &shared, controller);
    let mut meta = BTreeMap::new();
    meta.insert("format", "wia-policy 1".to_string());
    meta.insert("skill", policy.name.clone());
    write(
        POLICY_FILE,
        &safetensors(&policy_tensors(&policy, &shared), &meta),
    )?;
    write(
        DESCRIPTION_FILE,
        serde_json::to_string_pretty(&description)
            .expect("JSON values serialise")
            .as_bytes(),
    )?;
    let (recorded, fell) = record(&mut policy, &shared, steps)?;
    let n = recorded["frame"].shape[0];
    meta.insert("format", "wia-policy-recording 1".to_string());
    write(RECORDED_FILE, &safetensors(&recorded, &meta))?;
    Ok(ExportReport {
        skill: policy.name.clone(),
        out: out.display().to_string(),
        files: [POLICY_FILE, DESCRIPTION_FILE, RECORDED_FILE]
            .map(String::from)
            .to_vec(),
        observation_dim: description["observation"]["dim"]
            .as_u64()
            .unwrap_or_default() as usize,
        action_dim: shared.motors.len(),
        recorded_steps: n,
        recorded_fell: fell,
    })
}

/// The network, the normaliser, the action map, the safety limits and the reference.
fn policy_tensors(policy: &Policy, shared: &SimShared) -> BTreeMap<String, Tensor> {
    let mut t = BTreeMap::new();
    for (k, l) in policy.actor_layers().iter().enumerate() {
        // PyTorch's nn.Linear layout, [out, in]: y = x·Wᵀ + b.
        let (i, o) = (l.inputs, l.outputs);
        let transposed = (0..o).flat_map(|r| (0..i).map(move |c| l.weight[c * o + r]));
        t.insert(format!("actor.{k}.weight"), f32s(&[o, i], transposed));
        t.insert(
            format!("actor.{k}.bias"),
            f32s(&[o], l.bias.iter().copied()),
        );
    }
    let norm = policy.observation_normalizer();
    let d = norm.dim();
    t.insert(
        "obs_norm.mean".into(),
        f64s(&[d], norm.mean.iter().copied()),
    );
    t.insert("obs_norm.var".into(), f64s(&[d], norm.var.iter().copied()));
    let actions = policy.action_map();
    let m = actions.len();
    t.insert("action.scale".into(), f64s(&[m], actions.scales()));
    let (centre, half) = actions.range();
    t.insert("action.centre".into(), f64s(&[m], centre.iter().copied()));
    t.insert("action.half_range".into(), f64s(&[m], half.iter().copied()));
    let limits = &shared.motors.limits;
    t.insert("motor.lower".into(), f64s(&[m], limits.iter().map(|l| l.0)));
    t.insert("motor.upper".into(), f64s(&[m], limits.iter().map(|l| l.1)));
    let r = &policy.reference;
    let f = r.len();
    t.insert(
        "reference.motor_q".into(),
        f64s(&[f, m], r.motor_q.iter().flatten().copied()),
    );
    t.insert(
        "reference.motor_qd".into(),
        f64s(&[f, m], r.motor_qd.iter().flatten().copied()),
    );
    let roots = r.states.iter().map(|s| &s.root_pose);
    t.insert(
        "reference.root_position".into(),
        f64s(
            &[f, 3],
            roots.clone().flat_map(|p| p.translation.vector.data.0[0]),
        ),
    );
    t.insert(
        "reference.root_quaternion_xyzw".into(),
        f64s(&[f, 4], roots.flat_map(|p| p.rotation.coords.data.0[0])),
    );
    t
}

/// The JSON description: observation layout, network, action map, rates, joint order.
fn describe(policy: &Policy, shared: &SimShared, controller: &ControllerConfig) -> Value {
    let control_dt = shared.config.dt * shared.config.control_decimation as f64;
    let r = &policy.reference;
    json!({
        "format": "wia-policy",
        "version": 1,
        "skill": policy.name,
        "prompt": policy.prompt,
        "checkpoint": policy.checkpoint.display().to_string(),
        "control_rate_hz": 1.0 / control_dt,
        "motors": &shared.mechanism.motor_names,
        "observation": observation(policy, shared),
        "network": network(policy),
        "action": action(policy),
        "feedforward_velocity": {
            "enabled": policy.feedforward_velocity(),
            "formula": "when enabled, each motor's target velocity is reference.motor_qd[min(frame + 1, F - 1)] (rad/s), else 0",
        },
        "safety": {
            "lower": "motor.lower",
            "upper": "motor.upper",
            "max_step_rad": controller.max_step_rad,
            "blend_s": controller.blend_s,
            "formula": "each period, after the action map: clamp to [lower, upper], then to ±max_step_rad of the previous target; \
                        the first blend_s seconds blend from the measured motor positions with smoothstep weights",
        },
        "reference": {
            "frames": r.len(),
            "fps": r.motion.fps,
            "frame_of_time": "frame = round((t − t_start) · fps), clamped to frames − 1 (the skill holds its last frame)",
            "anchor": "at the first step: planar(robot root) ∘ planar(reference root at that frame)⁻¹, planar = ground position (x, y, 0) and heading (yaw); then fixed",
            "tensors": ["reference.motor_q", "reference.motor_qd", "reference.root_position", "reference.root_quaternion_xyzw"],
        },
    })
}

/// The observation: every slot named, the parts' ranges, units and frames, the normaliser.
fn observation(policy: &Policy, shared: &SimShared) -> Value {
    let motors = &shared.mechanism.motor_names;
    let robot = robot_model::observation::ObservationLayout::new(&shared.model);
    let cfg = policy.observation_config();
    let names = trainer::observation::slot_names(cfg, &robot.names, motors);
    let parts = observation_parts(policy, shared, &robot);
    debug_assert_eq!(
        parts
            .last()
            .and_then(|p| p["range"][1].as_u64())
            .unwrap_or(0) as usize,
        names.len()
    );
    json!({
        "dim": names.len(),
        "dtype": "float64 assembled, float32 after normalising",
        "names": names,
        "parts": parts,
        "normalizer": {
            "mean": "obs_norm.mean",
            "var": "obs_norm.var",
            "var_floor": VAR_FLOOR,
            "clip": policy.observation_normalizer().clip,
            "formula": "float32(clip((x − mean) / sqrt(max(var, var_floor)), −clip, clip)), in float64",
        },
    })
}

/// The observation's parts in order: the robot's state, the phase, the reference frames
/// ahead and (when the policy sees it) the previous action.
fn observation_parts(
    policy: &Policy,
    shared: &SimShared,
    robot: &robot_model::observation::ObservationLayout,
) -> Vec<Value> {
    let model = &shared.model;
    let cfg = policy.observation_config();
    let range = |r: &std::ops::Range<usize>| json!([r.start, r.end]);
    let state_dim = robot.dim();
    let m = shared.mechanism.motor_names.len();
    let mut parts = vec![
        json!({"name": "root_height", "range": range(&robot.root_height), "units": "m", "frame": "world (height above the ground)"}),
        json!({"name": "root_orientation", "range": range(&robot.root_orientation), "units": "1", "frame": "heading: the root's x axis (tangent) then z axis (normal), R_h⁻¹·R columns 0 and 2"}),
        json!({"name": "root_linear_velocity", "range": range(&robot.root_linear_velocity), "units": "m/s", "frame": "heading"}),
        json!({"name": "root_angular_velocity", "range": range(&robot.root_angular_velocity), "units": "rad/s", "frame": "heading"}),
        json!({"name": "joint_positions", "range": range(&robot.joint_positions), "units": "rad", "joints": model.joint_names(model.observed_joints())}),
        json!({"name": "joint_velocities", "range": range(&robot.joint_velocities), "units": "rad/s", "joints": model.joint_names(model.observed_joints())}),
        json!({"name": "end_effector_positions", "range": range(&robot.end_effector_positions), "units": "m", "frame": "heading, minus the root position", "links": model.link_names(model.end_effectors())}),
        json!({"name": "phase", "range": [state_dim, state_dim + 1], "units": "1", "formula": "frame / (reference frames - 1), frame clamped to the last"}),
    ];
    let mut at = state_dim + 1;
    for &k in &cfg.ahead {
        parts.push(json!({
            "name": format!("reference_ahead_{k}"),
            "range": [at, at + 9 + m],
            "formula": format!(
                "g = min(frame + {k}, F - 1); P = anchor ∘ reference root pose g; H = heading rotation of the robot's root (yaw only); \
                 H⁻¹·(P.position − root.position) (3, m), H⁻¹·P.rotation·x (3), H⁻¹·P.rotation·z (3), reference.motor_q[g] ({m}, rad)"
            ),
        }));
        at += 9 + m;
    }
    if cfg.previous_action {
        parts.push(json!({"name": "previous_action", "range": [at, at + m], "units": "policy units", "formula": "the previous step's action (zeros at the start)"}));
    }
    parts
}

/// The actor's layers, by the names of their tensors.
fn network(policy: &Policy) -> Value {
    let layers: Vec<Value> = policy
        .actor_layers()
        .iter()
        .enumerate()
        .map(|(k, l)| {
            json!({"weight": format!("actor.{k}.weight"), "bias": format!("actor.{k}.bias"), "in": l.inputs, "out": l.outputs})
        })
        .collect();
    let n_layers = layers.len();
    json!({
        "input": "the normalised observation, float32",
        "layers": layers,
        "activation": "relu after every layer but the last",
        "layout": "weight [out, in] (PyTorch nn.Linear): y = x·Wᵀ + b",
        "output": format!("the action mean, {} policy units, used as the action (deterministic)", layers_out(policy)),
        "hidden_layers": n_layers - 1,
    })
}

/// The action map: how an action becomes a motor target.
fn action(policy: &Policy) -> Value {
    let actions = policy.action_map();
    match actions.mode() {
        ActionMode::Residual => json!({
            "mode": "residual",
            "clip": actions.clip(),
            "scale": "action.scale",
            "formula": "target[m] = reference.motor_q[min(frame + 1, F - 1)][m] + action.scale[m] · clip(a[m], −clip, clip)",
        }),
        ActionMode::Absolute => json!({
            "mode": "absolute",
            "clip": 1.0,
            "formula": "target[m] = action.centre[m] + action.half_range[m] · clip(a[m], −1, 1)",
        }),
    }
}

fn layers_out(policy: &Policy) -> usize {
    policy.actor_layers().last().map_or(0, |l| l.outputs)
}

/// A rollout from the reference's first frame on a simulated Digit: the policy's raw
/// observations, actions and targets, and what a reimplementation needs to assemble the
/// observation itself (robot observation, root pose, anchor). Stops at a fall.
fn record(
    policy: &mut Policy,
    shared: &Arc<SimShared>,
    steps: usize,
) -> Result<(BTreeMap<String, Tensor>, bool)> {
    let mut env = DigitEnv::new(shared.clone(), 0)?;
    // Placed away from the reference's origin and turned, so that the anchor a
    // reimplementation computes is not the identity.
    let place = Isometry3::new(Vector3::new(0.5, -0.3, 0.0), Vector3::z() * 0.7);
    let mut start = policy.reference.states[0].clone();
    start.root_pose = place * start.root_pose;
    start.root_linear_velocity = place.rotation * start.root_linear_velocity;
    start.root_angular_velocity = place.rotation * start.root_angular_velocity;
    env.reset_to(&start)?;
    policy.restart();
    let control_dt = shared.config.dt * shared.config.control_decimation as f64;
    let fps = policy.reference.motion.fps;
    let (mut obs, mut robot, mut act, mut tgt) = (vec![], vec![], vec![], vec![]);
    let (mut frames, mut pos, mut quat) = (vec![], vec![], vec![]);
    let mut fell = false;
    let mut n = 0;
    for step in 0..steps {
        let state = env.state().clone();
        // As the controller: the frame of the time since the start.
        let frame = (step as f64 * control_dt * fps).round() as usize;
        let targets = policy.act(&state, frame);
        obs.extend_from_slice(policy.last_observation());
        robot.extend(robot_model::observe(&shared.model, &state));
        act.extend_from_slice(policy.last_action());
        tgt.extend_from_slice(&targets);
        frames.push(frame as i64);
        pos.extend_from_slice(state.root_pose.translation.vector.as_slice());
        quat.extend_from_slice(state.root_pose.rotation.coords.as_slice());
        n += 1;
        if policy.feedforward_velocity() {
            env.set_target_velocities(policy.reference_velocities(frame + 1))?;
        }
        let o = env.step(&targets)?;
        if o.fell || o.blew_up {
            fell = true;
            break;
        }
    }
    let anchor = policy.anchor().expect("acted at least once");
    let (d, r, m) = (obs.len() / n, robot.len() / n, act.len() / n);
    let mut t = BTreeMap::new();
    t.insert("observation".into(), f64s(&[n, d], obs));
    t.insert("robot_observation".into(), f64s(&[n, r], robot));
    t.insert("action".into(), f32s(&[n, m], act));
    t.insert("target".into(), f64s(&[n, m], tgt));
    t.insert("frame".into(), i64s(&[n], frames));
    t.insert("root_position".into(), f64s(&[n, 3], pos));
    t.insert("root_quaternion_xyzw".into(), f64s(&[n, 4], quat));
    let yaw = anchor.rotation.euler_angles().2;
    t.insert(
        "anchor_xy_yaw".into(),
        f64s(&[3], [anchor.translation.x, anchor.translation.y, yaw]),
    );
    Ok((t, fell))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn safetensors_layout_is_header_length_json_and_aligned_data() {
        let mut t = BTreeMap::new();
        t.insert("b".to_string(), f32s(&[2], [1.0, -2.0]));
        t.insert("a".to_string(), f64s(&[1, 1], [0.5]));
        let bytes = safetensors(&t, &BTreeMap::from([("k", "v".to_string())]));
        let n = u64::from_le_bytes(bytes[..8].try_into().unwrap()) as usize;
        assert_eq!(n % 8, 0);
        let h: Value = serde_json::from_slice(&bytes[8..8 + n]).unwrap();
        assert_eq!(h["a"]["data_offsets"], json!([0, 8]));
        assert_eq!(h["b"]["data_offsets"], json!([8, 16]));
        assert_eq!(h["b"]["dtype"], "F32");
        assert_eq!(h["__metadata__"]["k"], "v");
        let data = &bytes[8 + n..];
        assert_eq!(f64::from_le_bytes(data[..8].try_into().unwrap()), 0.5);
        assert_eq!(f32::from_le_bytes(data[12..16].try_into().unwrap()), -2.0);
    }
}
