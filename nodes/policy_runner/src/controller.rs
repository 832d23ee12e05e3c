//! The control loop's brain, without any transport: which skill runs, blending between
//! skills, holding on stale state, refusing to act on bad state, and the safety filter.
//! The node, `wia run` and the replay all call [`Controller::tick`] once per period.

use std::sync::Arc;
use std::time::Instant;

use digit_sim::SimShared;
use msgs::diagnostic_msgs::{DiagnosticStatus, KeyValue};
use robot_model::KinematicState;
use trainer::policy::Policy;

use crate::safety::SafetyFilter;
use crate::state::StateError;
use stats::push_sample;
use wia_runtime::params::InvalidParameter;

/// What the runner is doing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// No skill: nothing is published (the driver holds the robot on silence).
    Idle,
    /// A skill runs.
    Running,
    /// Moving smoothly from the previous skill (or the measured pose) to the new one.
    Blending,
    /// The state is stale: the last safe targets are held (the driver's PD damps motion).
    Holding,
    /// The state was invalid (NaN, out of range, missing joints): nothing is published
    /// until a new `start` or `stop` command.
    Fault,
}

impl Mode {
    /// Lower-case name, as the status topic reports it.
    pub fn name(self) -> &'static str {
        match self {
            Mode::Idle => "idle",
            Mode::Running => "running",
            Mode::Blending => "blending",
            Mode::Holding => "holding",
            Mode::Fault => "fault",
        }
    }
}

/// Controller settings.
#[derive(Clone, Debug, PartialEq)]
pub struct ControllerConfig {
    /// Seconds to blend from the previous skill or pose to a new skill.
    pub blend_s: f64,
    /// Largest change of a motor target per control period (rad).
    pub max_step_rad: f64,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            blend_s: 0.25,
            max_step_rad: 0.2,
        }
    }
}

struct Active {
    policy: Policy,
    start_s: f64,
}

impl Active {
    fn frame(&self, now_s: f64) -> usize {
        ((now_s - self.start_s).max(0.0) * self.policy.reference.motion.fps).round() as usize
    }
}

enum BlendFrom {
    /// The measured motor positions when the first valid state arrives.
    MeasuredPose,
    /// Fixed targets.
    Pose(Vec<f64>),
    /// The previous skill, still evaluated during the blend.
    Skill(Box<Active>),
}

/// One period's result.
#[derive(Clone, Debug, PartialEq)]
pub struct Tick {
    /// Motor targets to publish (motor order), or nothing.
    pub targets: Option<Vec<f64>>,
    /// Mode after the tick.
    pub mode: Mode,
}

/// The controller.
pub struct Controller {
    shared: Arc<SimShared>,
    cfg: ControllerConfig,
    filter: SafetyFilter,
    active: Option<Active>,
    blend: Option<(BlendFrom, f64)>,
    mode: Mode,
    detail: String,
    hold_since: Option<f64>,
    published: u64,
    inference_us: Vec<f64>,
    last_frame: usize,
    velocities: Vec<f64>,
}

impl Controller {
    /// A controller for the robot in `shared`, idle.
    pub fn new(shared: Arc<SimShared>, cfg: ControllerConfig) -> Self {
        let filter = SafetyFilter::new(&shared.motors.limits, cfg.max_step_rad);
        Self {
            shared,
            cfg,
            filter,
            active: None,
            blend: None,
            mode: Mode::Idle,
            detail: "no skill".into(),
            hold_since: None,
            published: 0,
            inference_us: Vec::new(),
            last_frame: 0,
            velocities: Vec::new(),
        }
    }

    /// Motor names in target order.
    pub fn motor_names(&self) -> &[String] {
        &self.shared.mechanism.motor_names
    }

    /// Current mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Why the controller is in its mode.
    pub fn detail(&self) -> &str {
        &self.detail
    }

    /// Name of the running skill.
    pub fn skill(&self) -> Option<&str> {
        self.active.as_ref().map(|a| a.policy.name.as_str())
    }

    /// The motor target velocities (rad/s, motor order) that go with the last targets: the
    /// skill's reference velocities when it was trained with them as the PD feed-forward
    /// (scaled by the blend weight while blending in), zeros otherwise.
    pub fn velocities(&self) -> &[f64] {
        &self.velocities
    }

    /// Target sets published so far.
    pub fn published(&self) -> u64 {
        self.published
    }

    /// Policy inference times (µs) of the ticks that ran a policy (the newest 100,000).
    pub fn inference_us(&self) -> &[f64] {
        &self.inference_us
    }

    /// Starts `policy` at `now_s`, blending from the running skill (a switch) or from the
    /// measured pose. Clears a fault.
    pub fn start(&mut self, policy: Policy, now_s: f64) {
        let from = match self.active.take() {
            Some(prev) => BlendFrom::Skill(Box::new(prev)),
            None => match self.filter.last() {
                Some(last) if self.mode == Mode::Holding => BlendFrom::Pose(last.to_vec()),
                _ => BlendFrom::MeasuredPose,
            },
        };
        self.detail = format!("starting {}", policy.name);
        self.active = Some(Active {
            policy,
            start_s: now_s,
        });
        self.blend = Some((from, now_s));
        self.mode = Mode::Blending;
        self.hold_since = None;
    }

    /// Stops the skill: nothing more is published (the driver holds the robot). Clears a
    /// fault.
    pub fn stop(&mut self) {
        self.active = None;
        self.blend = None;
        self.mode = Mode::Idle;
        self.detail = "stopped".into();
        self.hold_since = None;
    }

    /// One control period at `now_s` with the state (or why there is none).
    pub fn tick(&mut self, now_s: f64, state: Result<KinematicState, StateError>) -> Tick {
        let targets = self.step(now_s, state);
        if targets.is_some() {
            self.published += 1;
        }
        Tick {
            targets,
            mode: self.mode,
        }
    }

    fn step(&mut self, now_s: f64, state: Result<KinematicState, StateError>) -> Option<Vec<f64>> {
        if self.mode == Mode::Fault {
            return None;
        }
        self.active.as_ref()?;
        let state = match state {
            Ok(s) => s,
            Err(e) => return self.without_state(now_s, e),
        };
        if let Some(since) = self.hold_since.take() {
            self.resume(now_s, since);
        }
        let measured = self.shared.motor_positions(&state);
        if self.filter.last().is_none() {
            self.filter.reset(&measured);
        }
        let t0 = Instant::now();
        let mut targets = self.act(now_s, &state);
        let blending = self.blend_in(now_s, &state, &measured, &mut targets);
        if !blending {
            self.blend = None;
        }
        push_sample(&mut self.inference_us, t0.elapsed().as_secs_f64() * 1e6);
        let report = self.filter.apply(&mut targets)?;
        self.mode = if blending {
            Mode::Blending
        } else {
            Mode::Running
        };
        self.detail = if report.limited + report.rate_limited > 0 {
            format!(
                "{} targets clamped to joint limits, {} rate-limited",
                report.limited, report.rate_limited
            )
        } else {
            String::new()
        };
        Some(targets)
    }

    /// No usable state: hold on a stale or missing one, refuse to act on a bad one.
    fn without_state(&mut self, now_s: f64, e: StateError) -> Option<Vec<f64>> {
        match e {
            StateError::Stale { .. } | StateError::Missing(_) => {
                // Hold what was last published; before anything was, there is nothing safe
                // to hold and the driver's own hold applies.
                if self.hold_since.is_none() {
                    tracing::warn!("holding: {e}");
                    self.hold_since = Some(now_s);
                }
                self.mode = Mode::Holding;
                self.detail = e.to_string();
                self.filter.last().map(<[f64]>::to_vec)
            }
            e => {
                tracing::error!("refusing to act: {e}");
                self.mode = Mode::Fault;
                self.detail = e.to_string();
                None
            }
        }
    }

    /// Fresh state again after holding since `since`: the skill's clock skips the held time
    /// and the targets blend back from the held pose.
    fn resume(&mut self, now_s: f64, since: f64) {
        let held = now_s - since;
        if let Some(a) = self.active.as_mut() {
            a.start_s += held;
        }
        let from = match self.filter.last() {
            Some(l) => BlendFrom::Pose(l.to_vec()),
            None => BlendFrom::MeasuredPose,
        };
        self.blend = Some((from, now_s));
        tracing::info!("state fresh again after {held:.2} s; resuming");
    }

    /// The running skill's targets at `now_s`, and their target velocities into
    /// `self.velocities`.
    fn act(&mut self, now_s: f64, state: &KinematicState) -> Vec<f64> {
        let active = self.active.as_mut().expect("checked by step");
        let frame = active.frame(now_s);
        let targets = active.policy.act(state, frame);
        self.velocities.clear();
        if active.policy.feedforward_velocity() {
            self.velocities
                .extend_from_slice(active.policy.reference_velocities(frame + 1));
        } else {
            self.velocities.resize(targets.len(), 0.0);
        }
        self.last_frame = frame;
        targets
    }

    /// Blends `targets` from the blend's source while the blend lasts; whether it does.
    fn blend_in(
        &mut self,
        now_s: f64,
        state: &KinematicState,
        measured: &[f64],
        targets: &mut [f64],
    ) -> bool {
        let Some((from, t_start)) = &mut self.blend else {
            return false;
        };
        let alpha = if self.cfg.blend_s > 0.0 {
            ((now_s - *t_start) / self.cfg.blend_s).clamp(0.0, 1.0)
        } else {
            1.0
        };
        // NaN (a clock gone wrong) ends the blend, as reaching 1 does.
        if alpha < 1.0 {
            let source = match from {
                BlendFrom::MeasuredPose => {
                    *from = BlendFrom::Pose(measured.to_vec());
                    measured.to_vec()
                }
                BlendFrom::Pose(p) => p.clone(),
                BlendFrom::Skill(prev) => {
                    let f = prev.frame(now_s);
                    prev.policy.act(state, f)
                }
            };
            // Smoothstep: zero velocity at both ends of the blend.
            let w = alpha * alpha * (3.0 - 2.0 * alpha);
            for (t, s) in targets.iter_mut().zip(&source) {
                *t = (1.0 - w) * s + w * *t;
            }
            for v in &mut self.velocities {
                *v *= w;
            }
            true
        } else {
            false
        }
    }

    /// The status as `diagnostic_msgs/DiagnosticStatus` (level OK / WARN / ERROR / STALE).
    pub fn status(&self, state_age_s: f64) -> DiagnosticStatus {
        let level = match self.mode {
            Mode::Idle | Mode::Running | Mode::Blending => DiagnosticStatus::OK,
            Mode::Holding => DiagnosticStatus::STALE,
            Mode::Fault => DiagnosticStatus::ERROR,
        };
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let frames = self.active.as_ref().map(|a| a.policy.frames()).unwrap_or(0);
        DiagnosticStatus {
            level,
            name: "policy_runner".into(),
            message: if self.detail.is_empty() {
                self.mode.name().into()
            } else {
                format!("{}: {}", self.mode.name(), self.detail)
            },
            hardware_id: "digit".into(),
            values: vec![
                kv("mode", self.mode.name().into()),
                kv("skill", self.skill().unwrap_or("").into()),
                kv("reference_frame", format!("{}/{}", self.last_frame, frames)),
                kv("state_age_s", format!("{state_age_s:.4}")),
                kv("targets_published", self.published.to_string()),
                kv("targets_clamped", self.filter.clamped_total().to_string()),
            ],
        }
    }
}

/// The `trajectory_msgs/JointTrajectory` a Digit driver consumes: one point, position
/// targets by motor name and their target velocities (the PD law's feed-forward; zeros:
/// hold-with-damping semantics). `velocities` shorter than `targets` is padded with zeros.
pub fn joint_targets(
    names: &[String],
    targets: &[f64],
    velocities: &[f64],
    stamp: msgs::builtin_interfaces::Time,
) -> msgs::trajectory_msgs::JointTrajectory {
    let mut v = velocities.to_vec();
    v.resize(targets.len(), 0.0);
    msgs::trajectory_msgs::JointTrajectory {
        header: msgs::std_msgs::Header {
            stamp,
            frame_id: String::new(),
        },
        joint_names: names.to_vec(),
        points: vec![msgs::trajectory_msgs::JointTrajectoryPoint {
            positions: targets.to_vec(),
            velocities: v,
            ..Default::default()
        }],
    }
}

/// The targets as a command that ros2_control's JointTrajectoryController accepts: header
/// stamp zero ("start now"), one point reached one control period (`period_s`) later,
/// positions and target velocities by motor name.
pub fn trajectory_command(
    names: &[String],
    targets: &[f64],
    velocities: &[f64],
    period_s: f64,
) -> msgs::trajectory_msgs::JointTrajectory {
    let mut m = joint_targets(
        names,
        targets,
        velocities,
        msgs::builtin_interfaces::Time::default(),
    );
    let ns = (period_s.max(0.0) * 1e9).round() as u64;
    m.points[0].time_from_start = msgs::builtin_interfaces::Duration {
        sec: (ns / 1_000_000_000) as i32,
        nanosec: (ns % 1_000_000_000) as u32,
    };
    m
}

/// Indices into the motor order for each name of `order` (a forward command controller's
/// joint order); empty `order` keeps the motor order. An unknown name is an error naming it.
pub fn joint_order(
    motor_names: &[String],
    order: &[String],
) -> Result<Vec<usize>, InvalidParameter> {
    if order.is_empty() {
        return Ok((0..motor_names.len()).collect());
    }
    order
        .iter()
        .map(|n| {
            motor_names.iter().position(|m| m == n).ok_or_else(|| {
                InvalidParameter::new(
                    "command_joint_order",
                    format!("'{n}' is not a motor (motors: {})", motor_names.join(", ")),
                )
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names() -> Vec<String> {
        ["a", "b", "c"].map(String::from).to_vec()
    }

    #[test]
    fn trajectory_command_starts_now_and_reaches_the_targets_in_one_period() {
        let m = trajectory_command(&names(), &[1.0, 2.0, 3.0], &[], 0.02);
        assert_eq!(m.header.stamp, msgs::builtin_interfaces::Time::default());
        assert_eq!(m.points.len(), 1);
        assert_eq!(m.points[0].time_from_start.sec, 0);
        assert_eq!(m.points[0].time_from_start.nanosec, 20_000_000);
        assert_eq!(m.points[0].positions, vec![1.0, 2.0, 3.0]);
        assert_eq!(m.joint_names, names());
    }

    #[test]
    fn joint_order_maps_names_and_names_an_unknown_one() {
        assert_eq!(joint_order(&names(), &[]).unwrap(), vec![0, 1, 2]);
        let order = ["c", "a"].map(String::from);
        assert_eq!(joint_order(&names(), &order).unwrap(), vec![2, 0]);
        let e = joint_order(&names(), &["z".to_string()]).unwrap_err();
        assert_eq!(e.name, "command_joint_order");
        assert!(e.to_string().contains("'z' is not a motor"), "{e}");
    }
}
