//! Reference motions prepared for imitation, and the generator of the first skill's
//! reference ("stand still and raise your right hand") until retargeting produces them.

use std::path::Path;

use nalgebra::Vector3;
use robot_model::reference::{Provenance, ReferenceMotion};
use robot_model::{KinematicState, RobotModel, observe};
use sha2::{Digest, Sha256};

use crate::error::{Result, TrainError, io_err};

/// The prompt of the first skill.
pub const RAISE_HAND_PROMPT: &str = "stand still and raise your right hand";

/// Builds "stand still and raise your right hand" as a reference motion: the standing pose,
/// the right shoulder pitch and elbow moved over `raise_s` seconds (smoothstep) to the
/// pose that puts the right hand highest (a grid search over both joints, 0.15 rad inside
/// their limits, through forward kinematics), then held until `total_s`. 50 frames/s,
/// velocities by finite differences, both feet in contact.
pub fn raise_right_hand(model: &RobotModel, raise_s: f64, total_s: f64) -> Result<ReferenceMotion> {
    let fps = 50.0;
    let stand = model.standing_state();
    let sp = joint(model, "right_shoulder_pitch")?;
    let el = joint(model, "right_elbow")?;
    let hand = right_hand(model)?;
    let lim = |j: usize| {
        let jt = model.joint(j);
        if jt.lower.is_finite() && jt.upper.is_finite() && jt.upper > jt.lower {
            (jt.lower + 0.15, jt.upper - 0.15)
        } else {
            (-1.5, 1.5)
        }
    };
    let (sl, el_l) = (lim(sp), lim(el));
    let mut best = (f64::NEG_INFINITY, stand.q[sp], stand.q[el]);
    for i in 0..=40 {
        for k in 0..=20 {
            let a = sl.0 + (sl.1 - sl.0) * i as f64 / 40.0;
            let b = el_l.0 + (el_l.1 - el_l.0) * k as f64 / 20.0;
            let mut s = stand.clone();
            s.q[sp] = a;
            s.q[el] = b;
            let z = model.forward_kinematics(&s)[hand].translation.z;
            if z > best.0 {
                best = (z, a, b);
            }
        }
    }
    let n = (total_s * fps).round() as usize + 1;
    let states: Vec<KinematicState> = (0..n)
        .map(|i| {
            let t = i as f64 / fps;
            let u = (t / raise_s).clamp(0.0, 1.0);
            let w = u * u * (3.0 - 2.0 * u);
            let mut s = stand.clone();
            s.q[sp] = stand.q[sp] + w * (best.1 - stand.q[sp]);
            s.q[el] = stand.q[el] + w * (best.2 - stand.q[el]);
            s
        })
        .collect();
    let mut r = ReferenceMotion::from_states(model, fps, &states, &[]);
    r.fill_velocities();
    r.prompt = Some(RAISE_HAND_PROMPT.to_owned());
    r.provenance = Provenance {
        created_by: format!(
            "trainer {} (reference::raise_right_hand)",
            env!("CARGO_PKG_VERSION")
        ),
        source: None,
        source_sha256: None,
        notes: vec![format!(
            "standing pose; right_shoulder_pitch {:.3} -> {:.3} rad, right_elbow {:.3} -> {:.3} rad over {raise_s} s (smoothstep), held to {total_s} s; hand height {:.3} m",
            stand.q[sp], best.1, stand.q[el], best.2, best.0
        )],
    };
    Ok(r)
}

fn joint(model: &RobotModel, name: &str) -> Result<usize> {
    model
        .joint_index(name)
        .map_err(|e| TrainError::Config(format!("joint {name}: {e}")))
}

/// Link index of the right hand (the end effector whose name has `right` and `hand`/`arm`).
pub fn right_hand(model: &RobotModel) -> Result<usize> {
    let ee = model.end_effectors();
    model
        .link_names(ee)
        .iter()
        .position(|n| n.contains("right") && (n.contains("hand") || n.contains("arm")))
        .map(|k| ee[k])
        .ok_or_else(|| TrainError::Config("the robot has no right-hand end effector".into()))
}

/// Slot of the right hand's x coordinate in the observation (end-effector block).
pub fn right_hand_obs_slot(model: &RobotModel) -> Result<usize> {
    let hand = right_hand(model)?;
    let k = model
        .end_effectors()
        .iter()
        .position(|&l| l == hand)
        .expect("hand is an end effector");
    Ok(13 + 2 * model.observed_joints().len() + 3 * k)
}

/// A reference motion ready for training: frames as kinematic states, their observations
/// (THE observation function), motor positions, and where it came from.
#[derive(Clone, Debug)]
pub struct PreparedReference {
    /// The motion as loaded.
    pub motion: ReferenceMotion,
    /// Frames as kinematic states of the model.
    pub states: Vec<KinematicState>,
    /// `robot_model::observe` of every frame.
    pub observations: Vec<Vec<f64>>,
    /// Motor positions (motor order) of every frame.
    pub motor_q: Vec<Vec<f64>>,
    /// Motor velocities (motor order) of every frame.
    pub motor_qd: Vec<Vec<f64>>,
    /// World positions of the end effectors (hands, feet: the key bodies), relative to the
    /// root position, of every frame.
    pub key_positions: Vec<Vec<Vector3<f64>>>,
    /// SHA-256 (hex) of the file, or of its JSON when built in memory.
    pub sha256: String,
}

impl PreparedReference {
    /// Loads and validates a reference file.
    pub fn load(path: &Path, model: &RobotModel, motor_slots: &[usize]) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(io_err(path))?;
        let motion = ReferenceMotion::load(path)?;
        Self::new(motion, model, motor_slots, hex(&Sha256::digest(&bytes)))
    }

    /// Prepares an in-memory motion.
    pub fn from_motion(
        motion: ReferenceMotion,
        model: &RobotModel,
        motor_slots: &[usize],
    ) -> Result<Self> {
        let json = serde_json::to_vec(&motion).map_err(|e| TrainError::Config(e.to_string()))?;
        Self::new(motion, model, motor_slots, hex(&Sha256::digest(&json)))
    }

    fn new(
        motion: ReferenceMotion,
        model: &RobotModel,
        motor_slots: &[usize],
        sha256: String,
    ) -> Result<Self> {
        motion.validate(model)?;
        let mut states = (0..motion.frames.len())
            .map(|i| motion.state(model, i))
            .collect::<std::result::Result<Vec<_>, _>>()?;
        // The last frame is held after the clip (in training and by the runner), so it is at
        // rest: its velocities would otherwise be fed to the motors while the pose is held
        // (a T2M clip ends at up to 1.3 rad/s; 0.7 rad/s through the knee's kd 300 is 210 N·m).
        if let Some(last) = states.last_mut() {
            last.qd.fill(0.0);
            last.root_linear_velocity = Vector3::zeros();
            last.root_angular_velocity = Vector3::zeros();
        }
        let observations = states.iter().map(|s| observe(model, s)).collect();
        let motor_q = states
            .iter()
            .map(|s| motor_slots.iter().map(|&j| s.q[j]).collect())
            .collect();
        let motor_qd = states
            .iter()
            .map(|s| motor_slots.iter().map(|&j| s.qd[j]).collect())
            .collect();
        let key_positions = states.iter().map(|s| key_positions(model, s)).collect();
        Ok(Self {
            motion,
            states,
            observations,
            motor_q,
            motor_qd,
            key_positions,
            sha256,
        })
    }

    /// Number of frames.
    pub fn len(&self) -> usize {
        self.states.len()
    }

    /// Whether there are no frames.
    pub fn is_empty(&self) -> bool {
        self.states.is_empty()
    }

    /// Frame index clamped to the last frame (motions are held at their end).
    pub fn clamp(&self, frame: usize) -> usize {
        frame.min(self.states.len() - 1)
    }
}

/// World positions of the model's end effectors (the key bodies) relative to the root
/// position — the key-body term of the tracking reward compares these.
pub fn key_positions(model: &RobotModel, state: &KinematicState) -> Vec<Vector3<f64>> {
    let poses = model.forward_kinematics(state);
    let root = state.root_pose.translation.vector;
    model
        .end_effectors()
        .iter()
        .map(|&l| poses[l].translation.vector - root)
        .collect()
}

/// Lower-case hex of bytes.
pub fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}
