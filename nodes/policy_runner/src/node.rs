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
use std::sync::Arc;
use std::time::{Duration, Instant};

use digit_sim::{SimConfig, SimShared};
use msgs::diagnostic_msgs::DiagnosticArray;
use msgs::std_msgs;
use robot_model::RobotModel;
use serde::{Deserialize, Serialize};
use trainer::policy::Policy;
use wia_runtime::clock::Clock;
use wia_runtime::node::{Publisher, Subscription, drain};
use wia_runtime::params::Live;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::worker::Worker;
use wia_runtime::{
    Node, RosArgs,
    params::{
        InvalidParameter, Parameters, require_non_negative, require_positive,
        require_positive_at_most,
    },
    qos, topics,
};

use crate::controller::{Controller, ControllerConfig, joint_order, trajectory_command};
use crate::error::{Result, RunnerError};
use crate::local::resolve_skill;
use crate::state::StateAssembler;
use stats::{percentile, push_sample};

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

    fn validate(&self) -> std::result::Result<(), InvalidParameter> {
        for (name, v) in [
            ("max_state_age_s", self.max_state_age_s),
            ("max_step_rad", self.max_step_rad),
            ("status_rate_hz", self.status_rate_hz),
        ] {
            require_positive(name, v)?;
        }
        require_positive_at_most("control_rate_hz", self.control_rate_hz, 1000.0)?;
        require_non_negative("blend_s", self.blend_s)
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

/// A `policy_command` that is none of `start SKILL`, `switch SKILL` and `stop` (the text).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown policy command '{0}' (expected 'start SKILL', 'switch SKILL' or 'stop')")]
pub struct UnknownPolicyCommand(pub String);

impl PolicyCommand {
    /// Parses `start NAME`, `switch NAME` or `stop`.
    pub fn parse(text: &str) -> std::result::Result<Self, UnknownPolicyCommand> {
        let mut words = text.split_whitespace();
        match (words.next(), words.next(), words.next()) {
            (Some("stop"), None, _) => Ok(PolicyCommand::Stop),
            (Some("start" | "switch"), Some(name), None) => Ok(PolicyCommand::Start(name.into())),
            _ => Err(UnknownPolicyCommand(text.into())),
        }
    }
}

/// The roots a skill named in a message must lie in: the library's and `extra`.
pub fn message_skill_roots(extra: &[String]) -> Vec<(PathBuf, &'static str)> {
    let mut roots = skill_catalogue::default_roots();
    roots.extend(extra.iter().map(|r| (PathBuf::from(r), "parameter")));
    roots
}

/// A skill to load: its sequence number, the name or path asked for, and whether it came in
/// a message (then it must lie within the roots).
struct LoadRequest {
    seq: u64,
    name: String,
    confined: bool,
}

/// A finished load: the request's sequence number and the skill, or why it did not load.
type Loaded = (u64, Result<Policy>);

/// Loads skills on the runtime's worker thread, one at a time, so that a `start` never
/// stalls the control loop and a flood of `start`s never makes a thread each: a request
/// that comes while a load runs waits, replacing any older waiting one, so only the newest
/// is loaded next.
struct Loader {
    worker: Worker<LoadRequest, Loaded>,
    /// The newest request not yet handed to the worker.
    waiting: Option<LoadRequest>,
    /// A load is running on the worker.
    busy: bool,
    /// Requests the worker could not take (it has stopped), reported as failed loads.
    refused: Vec<Loaded>,
    asked: u64,
}

impl Loader {
    fn new(shared: Arc<SimShared>, roots: Vec<(PathBuf, &'static str)>) -> Result<Self> {
        let worker = Worker::spawn("skill loader", 1, move |r: LoadRequest| {
            (r.seq, load_skill(&r, &roots, &shared))
        })?;
        Ok(Self {
            worker,
            waiting: None,
            busy: false,
            refused: Vec::new(),
            asked: 0,
        })
    }

    /// Asks for `name`, confined to the roots when it came in a message (the `skill`
    /// parameter is the operator's own choice, any path, as `wia run`); returns the
    /// request's sequence number.
    fn load(&mut self, name: String, confined: bool) -> u64 {
        self.asked += 1;
        self.waiting = Some(LoadRequest {
            seq: self.asked,
            name,
            confined,
        });
        self.hand_over();
        self.asked
    }

    /// The loads finished since the last call, oldest first; then the waiting request, if
    /// any, goes to the worker.
    fn finished(&mut self) -> Vec<Loaded> {
        let mut done = std::mem::take(&mut self.refused);
        let loaded = self.worker.finished();
        // One load at a time: any result means the worker is free.
        self.busy &= loaded.is_empty();
        done.extend(loaded);
        self.hand_over();
        done
    }

    /// Hands the waiting request to the worker when it is free.
    fn hand_over(&mut self) {
        if self.busy {
            return;
        }
        let Some(request) = self.waiting.take() else {
            return;
        };
        let seq = request.seq;
        match self.worker.submit(request) {
            Ok(()) => self.busy = true,
            Err(e) => self.refused.push((seq, Err(RunnerError::Loader(e)))),
        }
    }
}

/// Finds and loads the skill `r` asks for.
fn load_skill(
    r: &LoadRequest,
    roots: &[(PathBuf, &'static str)],
    shared: &Arc<SimShared>,
) -> Result<Policy> {
    let dir = if r.confined {
        skill_catalogue::find_within(&r.name, roots)?
    } else {
        resolve_skill(&r.name)?
    };
    Ok(Policy::load(&dir, None, shared)?)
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
    let ports = Ports::new(&mut node, &p)?;
    let controller = Controller::new(
        shared.clone(),
        ControllerConfig {
            blend_s: p.blend_s,
            max_step_rad: p.max_step_rad,
        },
    );
    let names = controller.motor_names().to_vec();
    let order = joint_order(&names, &p.command_joint_order)?;
    let mut skills = Skills::new(
        Loader::new(shared.clone(), message_skill_roots(&p.skill_roots))?,
        p.follow_skill_ready,
    );
    if !p.skill.is_empty() {
        skills.wanted = skills.loader.load(p.skill.clone(), false);
    }
    tracing::info!(node = node.fully_qualified_name(), "policy_runner running");
    let period = Duration::from_secs_f64(1.0 / p.control_rate_hz);
    let mut runner = Runner {
        live: node.live_parameters::<PolicyRunnerParams>(),
        ports,
        assembler: StateAssembler::new(&shared.model, p.max_state_age_s),
        controller,
        skills,
        names,
        order,
        period_s: period.as_secs_f64(),
        status_every: (p.control_rate_hz / p.status_rate_hz).round().max(1.0) as u64,
        stats: NodeStats::default(),
        latency: Vec::new(),
    };
    let start = Instant::now();
    let mut next = start;
    while !shutdown.is_requested() {
        let ahead = next.saturating_duration_since(Instant::now());
        if !ahead.is_zero() && !shutdown.sleep(ahead) {
            break;
        }
        let t0 = Instant::now();
        if t0.duration_since(next) > period {
            runner.stats.missed_periods += 1;
            next = t0;
        }
        next += period;
        let now = t0.duration_since(start).as_secs_f64();
        runner.period(now)?;
        if p.max_seconds > 0.0 && now >= p.max_seconds {
            break;
        }
    }
    Ok(runner.finish())
}

/// The node's subscriptions, publishers and clock.
struct Ports {
    states: Subscription<msgs::sensor_msgs::JointState>,
    odom: Subscription<msgs::nav_msgs::Odometry>,
    commands: Subscription<std_msgs::String>,
    ready: Subscription<msgs::wia_msgs::SkillReady>,
    targets: Publisher<msgs::trajectory_msgs::JointTrajectory>,
    /// The forward command controller's topic and publisher, when one is set.
    forward: Option<(String, Publisher<std_msgs::Float64MultiArray>)>,
    status: Publisher<DiagnosticArray>,
    clock: Clock,
}

impl Ports {
    fn new(node: &mut Node, p: &PolicyRunnerParams) -> Result<Self> {
        // Best effort: the newest state matters, not every one, and it matches reliable and
        // best-effort drivers alike.
        let states = node.subscription(topics::JOINT_STATES.name, qos::sensor_data())?;
        let odom = node.subscribe_to(&topics::ODOM)?;
        let commands = node.subscribe_to(&topics::POLICY_COMMAND)?;
        let targets = node.publish_on(&topics::JOINT_TARGETS)?;
        let forward = if p.command_topic.is_empty() {
            None
        } else {
            let publisher = node.publisher(&p.command_topic, qos::reliable())?;
            Some((p.command_topic.clone(), publisher))
        };
        let status = node.publish_on(&topics::DIAGNOSTICS)?;
        let clock = node.clock();
        let ready = node.subscribe_to(&topics::SKILL_READY)?;
        Ok(Ports {
            states,
            odom,
            commands,
            ready,
            targets,
            forward,
            status,
            clock,
        })
    }
}

/// Which skill is to run: what `policy_command` and (when followed) `skill_ready` ask for,
/// and the loads that brings.
struct Skills {
    loader: Loader,
    /// The load whose skill is started when it arrives (`u64::MAX` after a stop: none).
    wanted: u64,
    /// The `follow_skill_ready` parameter.
    following: bool,
    /// Following, unless a `stop` paused it until the next start.
    follow: bool,
    /// The version of the live parameters last read.
    version: u64,
    /// The last refused command or failed load, shown in `/diagnostics`.
    last_error: String,
}

impl Skills {
    fn new(loader: Loader, following: bool) -> Self {
        Skills {
            loader,
            wanted: 0,
            following,
            follow: following,
            version: 0,
            last_error: String::new(),
        }
    }

    /// A `policy_command`.
    fn command(&mut self, text: &str, controller: &mut Controller) {
        match PolicyCommand::parse(text) {
            Ok(PolicyCommand::Stop) => {
                tracing::info!("stop");
                controller.stop();
                // Loads in flight are dropped; announced skills wait for a start.
                self.wanted = u64::MAX;
                self.follow = false;
            }
            Ok(PolicyCommand::Start(name)) => {
                tracing::info!("loading skill {name}");
                self.wanted = self.loader.load(name, true);
                self.follow = self.following;
            }
            Err(e) => {
                tracing::error!("{e}");
                self.last_error = e.to_string();
            }
        }
    }

    /// Takes up a changed `follow_skill_ready`.
    fn parameters(&mut self, live: Option<&Live<PolicyRunnerParams>>) {
        if let Some(l) = live.filter(|l| l.version() != self.version) {
            self.version = l.version();
            self.following = l.get().follow_skill_ready;
            self.follow = self.following;
        }
    }

    /// A skill announced on `skill_ready`.
    fn announced(&mut self, m: msgs::wia_msgs::SkillReady) {
        if !self.following {
            return;
        }
        if self.follow {
            tracing::info!(
                request = m.request_id,
                skill = m.skill_name,
                checkpoint = m.checkpoint,
                "new skill ready; switching to it"
            );
            self.wanted = self.loader.load(m.checkpoint, true);
        } else {
            tracing::info!(
                skill = m.skill_name,
                "new skill ready; not started (stopped by /policy_command)"
            );
        }
    }

    /// Starts the wanted skill if its load finished; other loads were superseded.
    fn start_loaded(&mut self, controller: &mut Controller, now: f64) {
        for (seq, r) in self.loader.finished() {
            match r {
                Ok(policy) if seq == self.wanted => {
                    tracing::info!(skill = policy.name, "skill started");
                    controller.start(policy, now);
                }
                Ok(policy) => {
                    tracing::info!(
                        skill = policy.name,
                        "skill loaded but superseded; not started"
                    )
                }
                Err(e) if seq == self.wanted => {
                    tracing::error!("cannot start skill: {e}");
                    self.last_error = format!("cannot start skill: {e}");
                }
                Err(e) => tracing::warn!("superseded skill load failed: {e}"),
            }
        }
    }
}

/// The node's control loop, one [`Runner::period`] per control period.
struct Runner {
    ports: Ports,
    live: Option<Live<PolicyRunnerParams>>,
    assembler: StateAssembler,
    controller: Controller,
    skills: Skills,
    names: Vec<String>,
    /// Motor index of each `command_topic` array element.
    order: Vec<usize>,
    period_s: f64,
    /// Control periods per `diagnostics` message.
    status_every: u64,
    stats: NodeStats,
    latency: Vec<f64>,
}

impl Runner {
    /// One period at `now` (s since the start): messages in, skills started, targets out,
    /// the status when due.
    fn period(&mut self, now: f64) -> Result<()> {
        let ports = &self.ports;
        for m in drain(&ports.states, topics::JOINT_STATES.name) {
            self.assembler.joint_states(m, now);
        }
        for m in drain(&ports.odom, topics::ODOM.name) {
            self.assembler.odometry(m, now);
        }
        for m in drain(&ports.commands, topics::POLICY_COMMAND.name) {
            self.skills.command(&m.data, &mut self.controller);
        }
        self.skills.parameters(self.live.as_ref());
        for m in drain(&ports.ready, topics::SKILL_READY.name) {
            self.skills.announced(m);
        }
        self.skills.start_loaded(&mut self.controller, now);
        self.control(now)?;
        self.stats.periods += 1;
        if self.stats.periods % self.status_every == 1 || self.status_every == 1 {
            self.publish_status(now)?;
        }
        Ok(())
    }

    /// Ticks the controller and publishes its targets.
    fn control(&mut self, now: f64) -> Result<()> {
        // Latency is measured from here: the newest state is in, the observation is next.
        let t_obs = Instant::now();
        let tick = self.controller.tick(now, self.assembler.state(now));
        let Some(t) = &tick.targets else {
            return Ok(());
        };
        let command =
            trajectory_command(&self.names, t, self.controller.velocities(), self.period_s);
        self.ports
            .targets
            .publish(command)
            .map_err(|e| RunnerError::Encode(format!("joint_targets: {e:?}")))?;
        if let Some((topic, f)) = &self.ports.forward {
            f.publish(std_msgs::Float64MultiArray {
                data: self.order.iter().map(|&k| t[k]).collect(),
                ..Default::default()
            })
            .map_err(|e| RunnerError::Encode(format!("{topic}: {e:?}")))?;
        }
        push_sample(&mut self.latency, t_obs.elapsed().as_secs_f64() * 1e6);
        Ok(())
    }

    fn publish_status(&self, now: f64) -> Result<()> {
        let status = DiagnosticArray {
            header: msgs::std_msgs::Header {
                stamp: self.ports.clock.now(),
                frame_id: String::new(),
            },
            status: vec![with_last_error(
                self.controller.status(self.assembler.age_s(now)),
                &self.skills.last_error,
            )],
        };
        self.ports
            .status
            .publish(status)
            .map_err(|e| RunnerError::Encode(format!("diagnostics: {e:?}")))
    }

    /// What was measured, once the loop ended.
    fn finish(mut self) -> NodeStats {
        self.stats.targets_published = self.controller.published();
        self.stats.latency_us_p50 = percentile(&self.latency, 50.0);
        self.stats.latency_us_p99 = percentile(&self.latency, 99.0);
        self.stats.final_mode = self.controller.mode().name().into();
        tracing::info!(stats = ?self.stats, "policy_runner stopped");
        self.stats
    }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn policy_commands_parse_and_unknown_ones_are_named() {
        assert_eq!(PolicyCommand::parse("stop"), Ok(PolicyCommand::Stop));
        assert_eq!(
            PolicyCommand::parse("switch wave"),
            Ok(PolicyCommand::Start("wave".into()))
        );
        let e = PolicyCommand::parse("jump now please").unwrap_err();
        assert!(e.to_string().contains("'jump now please'"), "{e}");
    }
}
