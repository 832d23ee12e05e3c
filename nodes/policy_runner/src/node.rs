//! The `policy_runner` ROS 2 node: a trained skill in closed loop on a Digit driver's
//! topics. Subscribes `joint_states`, `odom`, `policy_command` and (with
//! `follow_skill_ready`) `skill_ready`; publishes `joint_targets`
//! (trajectory_msgs/JointTrajectory), optionally the same targets as
//! std_msgs/Float64MultiArray on `command_topic` (a ros2_control forward command
//! controller), and `diagnostics` (diagnostic_msgs/DiagnosticArray).
//!
//! With `follow_skill_ready` a skill the trainer announces is loaded and blended into, as a
//! `switch` would; `/policy_command` still overrides: after `stop`, announced skills are not
//! started until the next `start`/`switch`. When several loads overlap, the one asked for
//! last wins.
//!
//! The loop runs on its own clock at `control_rate_hz`; skills load on a worker thread, so a
//! `start`/`switch` never stalls control or message handling.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::{Duration, Instant};

use digit_sim::{SimConfig, SimShared};
use msgs::diagnostic_msgs::DiagnosticArray;
use msgs::std_msgs;
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};
use trainer::policy::Policy;
use wia_runtime::node::drain;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, params::Parameters, qos, topics as table};

use crate::controller::{Controller, ControllerConfig, joint_order, trajectory_command};
use crate::error::{Result, RunnerError};
use crate::local::{percentile, push_sample};
use crate::state::StateAssembler;
use crate::topics;

/// Parameters of the node (`--ros-args -p name:=value`, `params/policy_runner.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PolicyRunnerParams {
    /// Skill (name in the skill library, or a checkpoint/skill directory) started at once;
    /// empty: wait for a `start` command.
    pub skill: String,
    /// Control rate (Hz).
    pub control_rate_hz: f64,
    /// State older than this (s) makes the runner hold the last targets.
    pub max_state_age_s: f64,
    /// Seconds to blend into a new skill.
    pub blend_s: f64,
    /// Largest change of a motor target per control period (rad).
    pub max_step_rad: f64,
    /// Also publish the targets as std_msgs/Float64MultiArray here (empty: off), e.g.
    /// `forward_position_controller/commands`.
    pub command_topic: String,
    /// Joint order of the `command_topic` array (the controller's `joints` list); empty:
    /// the motor order of `/joint_targets`.
    pub command_joint_order: Vec<String>,
    /// Rate of `diagnostics` (Hz).
    pub status_rate_hz: f64,
    /// Stop after this many seconds (0: run until shut down).
    pub max_seconds: f64,
    /// Start each skill announced on `skill_ready` (blending into it).
    pub follow_skill_ready: bool,
    /// Directories besides the skill library's roots (`WIA_SKILLS`/`skills`,
    /// `WIA_LOCAL_SKILLS`/`~/.local/share/wia/skills`) from which `policy_command` and
    /// `skill_ready` may load a skill; a skill elsewhere is refused.
    pub skill_roots: Vec<String>,
}

impl Default for PolicyRunnerParams {
    fn default() -> Self {
        Self {
            skill: String::new(),
            control_rate_hz: 50.0,
            max_state_age_s: 0.1,
            blend_s: ControllerConfig::default().blend_s,
            max_step_rad: ControllerConfig::default().max_step_rad,
            command_topic: String::new(),
            command_joint_order: Vec::new(),
            status_rate_hz: 2.0,
            max_seconds: 0.0,
            follow_skill_ready: false,
            skill_roots: Vec::new(),
        }
    }
}

impl Parameters for PolicyRunnerParams {
    fn dynamic() -> &'static [&'static str] {
        &["follow_skill_ready"]
    }

    fn validate(&self) -> std::result::Result<(), String> {
        for (name, v) in [
            ("control_rate_hz", self.control_rate_hz),
            ("max_state_age_s", self.max_state_age_s),
            ("max_step_rad", self.max_step_rad),
            ("status_rate_hz", self.status_rate_hz),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!("{name} must be positive, got {v}"));
            }
        }
        if !(self.blend_s.is_finite() && self.blend_s >= 0.0) {
            return Err(format!("blend_s must be ≥ 0, got {}", self.blend_s));
        }
        if self.control_rate_hz > 1000.0 {
            return Err(format!(
                "control_rate_hz {} is above 1000",
                self.control_rate_hz
            ));
        }
        Ok(())
    }
}

/// A parsed `policy_command`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum PolicyCommand {
    /// Start (or switch to) a skill.
    Start(String),
    /// Stop publishing.
    Stop,
}

impl PolicyCommand {
    /// Parses `start NAME`, `switch NAME` or `stop`.
    pub fn parse(text: &str) -> std::result::Result<Self, String> {
        let mut words = text.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("stop"), None, _) => Ok(PolicyCommand::Stop),
            (Some("start" | "switch"), Some(name), None) => Ok(PolicyCommand::Start(name.into())),
            _ => Err(format!(
                "unknown policy command '{text}' (expected 'start SKILL', 'switch SKILL' or 'stop')"
            )),
        }
    }
}

/// Finds a skill by library name or path.
pub fn resolve_skill(name_or_path: &str) -> Result<PathBuf> {
    trainer::skills::find(name_or_path, &trainer::skills::default_roots())
        .ok_or_else(|| RunnerError::UnknownSkill(name_or_path.into()))
}

/// The roots a skill named in a message must lie in: the library's and `extra`.
pub fn message_skill_roots(extra: &[String]) -> Vec<(PathBuf, &'static str)> {
    let mut roots = trainer::skills::default_roots();
    roots.extend(extra.iter().map(|r| (PathBuf::from(r), "parameter")));
    roots
}

/// Loads skills on one worker thread, so that a `start` never stalls the control loop and a
/// flood of `start`s never makes a thread each: requests that queued up while a load ran are
/// skipped but for the newest.
struct Loader {
    requests: mpsc::Sender<(u64, String, bool)>,
    results: mpsc::Receiver<(u64, std::result::Result<Policy, String>)>,
    asked: u64,
}

impl Loader {
    fn new(shared: std::sync::Arc<SimShared>, roots: Vec<(PathBuf, &'static str)>) -> Self {
        let (requests, rx) = mpsc::channel::<(u64, String, bool)>();
        let (tx, results) = mpsc::channel();
        std::thread::spawn(move || {
            while let Ok(mut request) = rx.recv() {
                while let Ok(newer) = rx.try_recv() {
                    request = newer;
                }
                let (seq, name, confined) = request;
                let dir = if confined {
                    trainer::skills::find_within(&name, &roots).map_err(|e| e.to_string())
                } else {
                    resolve_skill(&name).map_err(|e| e.to_string())
                };
                let r =
                    dir.and_then(|d| Policy::load(&d, None, &shared).map_err(|e| e.to_string()));
                if tx.send((seq, r)).is_err() {
                    break;
                }
            }
        });
        Self {
            requests,
            results,
            asked: 0,
        }
    }

    /// Asks for `name`, confined to the roots when it came in a message (the `skill`
    /// parameter is the operator's own choice, any path, as `wia run`); returns the
    /// request's sequence number.
    fn load(&mut self, name: String, confined: bool) -> u64 {
        self.asked += 1;
        let _ = self.requests.send((self.asked, name, confined));
        self.asked
    }
}

/// What the node measured while it ran.
#[derive(Clone, Debug, Default, Serialize, Deserialize, PartialEq)]
pub struct NodeStats {
    /// Control periods run.
    pub periods: u64,
    /// Periods that started more than one period late.
    pub missed_periods: u64,
    /// Target sets published.
    pub targets_published: u64,
    /// Time from the newest state (taken from DDS) to the targets' publication (µs):
    /// observation, policy, safety filter, serialisation and the DDS write; p50.
    pub latency_us_p50: f64,
    /// The same, p99.
    pub latency_us_p99: f64,
    /// Mode at the end.
    pub final_mode: String,
}

/// Runs the node until `shutdown` (or `max_seconds`).
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<NodeStats> {
    let (mut node, p): (Node, PolicyRunnerParams) = Node::with_parameters("policy_runner", args)?;
    let shared = SimShared::new(RobotModel::digit(), SimConfig::default())?;
    let states = node
        .subscription::<msgs::sensor_msgs::JointState>(topics::JOINT_STATES, qos::sensor_data())?;
    let odom = node.subscription::<msgs::nav_msgs::Odometry>(topics::ODOM, qos::reliable())?;
    let commands =
        node.subscription::<std_msgs::String>(topics::POLICY_COMMAND, qos::reliable())?;
    let targets_pub = node.publisher::<msgs::trajectory_msgs::JointTrajectory>(
        topics::JOINT_TARGETS,
        qos::reliable(),
    )?;
    let forward = if p.command_topic.is_empty() {
        None
    } else {
        Some(node.publisher::<std_msgs::Float64MultiArray>(&p.command_topic, qos::reliable())?)
    };
    let status_pub = node.publisher::<DiagnosticArray>(topics::DIAGNOSTICS, qos::reliable())?;
    let clock = node.clock();
    let ready = node.subscribe_to(&table::SKILL_READY)?;
    let live = node.live_parameters::<PolicyRunnerParams>();
    let (mut following, mut version) = (p.follow_skill_ready, 0);
    // A `stop` on /policy_command pauses following until the next start.
    let mut follow = p.follow_skill_ready;

    let mut controller = Controller::new(
        shared.clone(),
        ControllerConfig {
            blend_s: p.blend_s,
            max_step_rad: p.max_step_rad,
        },
    );
    let names = controller.motor_names().to_vec();
    let order = joint_order(&names, &p.command_joint_order).map_err(RunnerError::Config)?;
    let mut assembler = StateAssembler::new(&shared.model, p.max_state_age_s);
    let mut wanted = 0u64;
    let mut last_error = String::new();
    let mut loader = Loader::new(shared.clone(), message_skill_roots(&p.skill_roots));
    if !p.skill.is_empty() {
        wanted = loader.load(p.skill.clone(), false);
    }
    tracing::info!(node = node.fully_qualified_name(), "policy_runner running");

    let period = Duration::from_secs_f64(1.0 / p.control_rate_hz);
    let status_every = (p.control_rate_hz / p.status_rate_hz).round().max(1.0) as u64;
    let start = Instant::now();
    let mut next = start;
    let mut stats = NodeStats::default();
    let mut latency = Vec::new();
    let now_s = |t: Instant| t.duration_since(start).as_secs_f64();
    while !shutdown.is_requested() {
        let ahead = next.saturating_duration_since(Instant::now());
        if !ahead.is_zero() && !shutdown.sleep(ahead) {
            break;
        }
        let t0 = Instant::now();
        if t0.duration_since(next) > period {
            stats.missed_periods += 1;
            next = t0;
        }
        next += period;
        let now = now_s(t0);
        for m in drain(&states, topics::JOINT_STATES) {
            assembler.joint_states(m, now);
        }
        for m in drain(&odom, topics::ODOM) {
            assembler.odometry(m, now);
        }
        for m in drain(&commands, topics::POLICY_COMMAND) {
            match PolicyCommand::parse(&m.data) {
                Ok(PolicyCommand::Stop) => {
                    tracing::info!("stop");
                    controller.stop();
                    // Loads in flight are dropped; announced skills wait for a start.
                    wanted = u64::MAX;
                    follow = false;
                }
                Ok(PolicyCommand::Start(name)) => {
                    tracing::info!("loading skill {name}");
                    wanted = loader.load(name, true);
                    follow = following;
                }
                Err(e) => {
                    tracing::error!("{e}");
                    last_error = e;
                }
            }
        }
        if let Some(l) = live.as_ref().filter(|l| l.version() != version) {
            version = l.version();
            following = l.get().follow_skill_ready;
            follow = following;
        }
        for m in drain(&ready, table::SKILL_READY.name) {
            if !following {
                continue;
            }
            if follow {
                tracing::info!(
                    request = m.request_id,
                    skill = m.skill_name,
                    checkpoint = m.checkpoint,
                    "new skill ready; switching to it"
                );
                wanted = loader.load(m.checkpoint, true);
            } else {
                tracing::info!(
                    skill = m.skill_name,
                    "new skill ready; not started (stopped by /policy_command)"
                );
            }
        }
        for (seq, r) in loader.results.try_iter() {
            match r {
                Ok(policy) if seq == wanted => {
                    tracing::info!(skill = policy.name, "skill started");
                    controller.start(policy, now);
                }
                Ok(policy) => {
                    tracing::info!(
                        skill = policy.name,
                        "skill loaded but superseded; not started"
                    )
                }
                Err(e) if seq == wanted => {
                    tracing::error!("cannot start skill: {e}");
                    last_error = format!("cannot start skill: {e}");
                }
                Err(e) => tracing::warn!("superseded skill load failed: {e}"),
            }
        }
        // Latency is measured from here: the newest state is in, the observation is next.
        let t_obs = Instant::now();
        let tick = controller.tick(now, assembler.state(now));
        if let Some(t) = &tick.targets {
            targets_pub
                .publish(trajectory_command(
                    &names,
                    t,
                    controller.velocities(),
                    period.as_secs_f64(),
                ))
                .map_err(|e| RunnerError::Encode(format!("joint_targets: {e:?}")))?;
            if let Some(f) = &forward {
                f.publish(std_msgs::Float64MultiArray {
                    data: order.iter().map(|&k| t[k]).collect(),
                    ..Default::default()
                })
                .map_err(|e| RunnerError::Encode(format!("{}: {e:?}", p.command_topic)))?;
            }
            push_sample(&mut latency, t_obs.elapsed().as_secs_f64() * 1e6);
        }
        stats.periods += 1;
        if stats.periods % status_every == 1 || status_every == 1 {
            let status = DiagnosticArray {
                header: msgs::std_msgs::Header {
                    stamp: clock.now(),
                    frame_id: String::new(),
                },
                status: vec![with_last_error(
                    controller.status(assembler.age_s(now)),
                    &last_error,
                )],
            };
            status_pub
                .publish(status)
                .map_err(|e| RunnerError::Encode(format!("diagnostics: {e:?}")))?;
        }
        if p.max_seconds > 0.0 && now >= p.max_seconds {
            break;
        }
    }
    stats.targets_published = controller.published();
    stats.latency_us_p50 = percentile(&latency, 50.0);
    stats.latency_us_p99 = percentile(&latency, 99.0);
    stats.final_mode = controller.mode().name().into();
    tracing::info!(?stats, "policy_runner stopped");
    Ok(stats)
}

/// `status` with the node's last refused command or failed load as `last_error`, so a
/// `ros2 topic echo /diagnostics` shows why a `start` did nothing.
fn with_last_error(
    mut status: msgs::diagnostic_msgs::DiagnosticStatus,
    last_error: &str,
) -> msgs::diagnostic_msgs::DiagnosticStatus {
    status.values.push(msgs::diagnostic_msgs::KeyValue {
        key: "last_error".into(),
        value: last_error.into(),
    });
    status
}
