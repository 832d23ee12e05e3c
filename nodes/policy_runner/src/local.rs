//! Policy and simulated Digit in one process, without DDS (`wia run`), and the replay of a
//! recorded bag through the controller. Both go through the same messages, state assembly,
//! controller and safety filter as the node, so what they measure is what the node does.

use std::path::{Path, PathBuf};
use std::sync::Arc;

use digit_sim::SimShared;
use digit_sim::driver::{DriverConfig, SimDriver};
use msgs::Message;
use msgs::builtin_interfaces::Time;
use msgs::diagnostic_msgs::DiagnosticArray;
use msgs::nav_msgs::Odometry;
use msgs::sensor_msgs::JointState;
use msgs::trajectory_msgs::JointTrajectory;
use serde::{Deserialize, Serialize};
use trainer::animation::{AnimationReport, SkillAnimation};
use trainer::policy::Policy;
use wia_runtime::bag::BagWriter;
use wia_runtime::topics::{self, Topic};

use crate::controller::{Controller, ControllerConfig, joint_targets};
use crate::error::{Result, RunnerError};
use crate::state::StateAssembler;
use stats::percentile;

/// What `wia run --json` prints.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RunReport {
    /// The robot fell (or the simulation blew up) at least once.
    pub fell: bool,
    /// Falls (each resets the simulated robot to standing).
    pub falls: u64,
    /// Mean pelvis (base) height over the run (m).
    pub mean_pelvis_height_m: f64,
    /// Control periods per second of simulated time.
    pub control_rate_hz: f64,
    /// Median time from observation to filtered targets (µs): observation, policy, blend,
    /// safety filter.
    pub inference_us_p50: f64,
    /// 99th percentile of the same (µs).
    pub inference_us_p99: f64,
    /// Target sets published.
    pub targets_published: u64,
    /// Simulated seconds.
    pub seconds: f64,
    /// Skill that ran.
    pub skill: String,
    /// Wall-clock seconds the run took.
    pub wall_s: f64,
    /// Mean distance (m) of the simulated right hand from the reference, relative to the
    /// pelvis in the heading frame (as `wia eval` measures it), while the reference lasts.
    pub tracking_error_m: f64,
    /// The animation of the run, when one was asked for.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub animation: Option<AnimationReport>,
}

/// Files a local run writes besides its report.
#[derive(Clone, Copy, Debug, Default)]
pub struct RunFiles<'a> {
    /// An MCAP bag of what a user would see over DDS (see [`run_local`]).
    pub bag: Option<&'a Path>,
    /// An animated GIF of the simulated Digit and the skill's reference
    /// ([`trainer::animation`]).
    pub gif: Option<&'a Path>,
}

/// Finds a skill by library name or path (any path: the operator's own choice, as `wia run`
/// and the node's `skill` parameter take it).
pub fn resolve_skill(name_or_path: &str) -> Result<PathBuf> {
    skill_catalogue::find(name_or_path, &skill_catalogue::default_roots())
        .ok_or_else(|| RunnerError::UnknownSkill(name_or_path.into()))
}

struct Recorder {
    bag: BagWriter,
    epoch_ns: u64,
}

impl Recorder {
    /// A bag of what `wia run --bag` records: what the node and digit_sim publish, and what
    /// robot_state_publisher would add.
    fn new(path: &Path) -> Result<Self> {
        let mut bag = BagWriter::create(path)?;
        bag.add_table_topic(&topics::JOINT_STATES)?;
        bag.add_table_topic(&topics::ODOM)?;
        bag.add_table_topic(&topics::IMU)?;
        bag.add_table_topic(&topics::JOINT_TARGETS)?;
        bag.add_table_topic(&topics::DIAGNOSTICS)?;
        bag.add_table_topic(&topics::TF)?;
        bag.add_table_topic(&topics::ROBOT_DESCRIPTION)?;
        let epoch_ns = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_nanos() as u64)
            .unwrap_or(0);
        Ok(Self { bag, epoch_ns })
    }

    /// The log time of a message stamped `sim_ns` of simulated time: the recording's start
    /// on the wall clock plus the simulated time.
    fn log_time(&self, sim_ns: u64) -> u64 {
        self.epoch_ns + sim_ns
    }

    fn write<M: Message>(&mut self, topic: &Topic<M>, m: &M, sim_ns: u64) -> Result<()> {
        let t = self.log_time(sim_ns);
        self.bag.write_message(topic, m, t, t)?;
        Ok(())
    }
}

/// Runs `policy` on a simulated Digit for `seconds` of simulated time, starting from the
/// reference's first frame. `files.bag` records `/joint_states`, `/odom`, `/imu`,
/// `/joint_targets` and `/diagnostics` as a user would see them over DDS, and what
/// robot_state_publisher would add: `/robot_description` once and `/tf` of every link at each
/// control step; `files.gif` animates the run with the reference frame being tracked (its
/// last frame once the clip is over; its clock restarts after a fall, as tracking's).
pub fn run_local(
    shared: Arc<SimShared>,
    policy: Policy,
    cfg: ControllerConfig,
    seconds: f64,
    files: RunFiles<'_>,
) -> Result<RunReport> {
    let wall = std::time::Instant::now();
    let skill = policy.name.clone();
    let mut run = LocalRun::new(shared, policy, cfg, seconds, files)?;
    let control_dt = run.shared.config.dt * run.shared.config.control_decimation as f64;
    let steps = (seconds / control_dt).round() as usize;
    for step in 0..steps {
        run.step(step)?;
    }
    if let Some(r) = run.rec.take() {
        r.bag.finish()?;
    }
    let animation = match (&run.animation, files.gif) {
        (Some(a), Some(path)) => Some(a.write(&run.shared.model, path)?),
        _ => None,
    };
    let (driver, controller, tracking) = (&run.driver, &run.controller, &run.tracking);
    let inf = controller.inference_us();
    Ok(RunReport {
        fell: driver.resets() > 0,
        falls: driver.resets(),
        mean_pelvis_height_m: tracking.height_sum / steps.max(1) as f64,
        control_rate_hz: 1.0 / control_dt,
        inference_us_p50: percentile(inf, 50.0),
        inference_us_p99: percentile(inf, 99.0),
        targets_published: controller.published(),
        seconds: steps as f64 * control_dt,
        skill,
        wall_s: wall.elapsed().as_secs_f64(),
        tracking_error_m: tracking.error_sum / tracking.error_n.max(1) as f64,
        animation,
    })
}

/// What a local run measures: the pelvis height, and the right hand's distance from the
/// reference relative to the pelvis in the heading frame (as `wia eval` measures it).
struct Tracking {
    /// The reference's observations, one per frame.
    reference: Vec<Vec<f64>>,
    /// Where the right hand's position starts in an observation.
    hand: usize,
    fps: f64,
    /// When the reference's clock started (the start, or the last fall).
    start_s: f64,
    height_sum: f64,
    error_sum: f64,
    error_n: usize,
}

impl Tracking {
    /// The reference frame being tracked at `now` (past the end once the clip is over).
    fn frame(&self, now: f64) -> usize {
        ((now - self.start_s) * self.fps).round() as usize
    }

    /// Adds the state `s` at `now` to the measures.
    fn measure(
        &mut self,
        model: &robot_model::RobotModel,
        s: &robot_model::KinematicState,
        now: f64,
    ) {
        self.height_sum += s.root_pose.translation.vector.z;
        let f = self.frame(now);
        if f < self.reference.len() {
            let o = robot_model::observe(model, s);
            let (hand, reference) = (self.hand, &self.reference[f]);
            self.error_sum += (0..3)
                .map(|k| (o[hand + k] - reference[hand + k]).powi(2))
                .sum::<f64>()
                .sqrt();
            self.error_n += 1;
        }
    }
}

/// A local run in progress: the simulated driver, the node's path from its messages to its
/// targets, and what is recorded and measured.
struct LocalRun {
    shared: Arc<SimShared>,
    driver: SimDriver,
    assembler: StateAssembler,
    controller: Controller,
    names: Vec<String>,
    rec: Option<Recorder>,
    animation: Option<SkillAnimation>,
    /// The reference's states, for the animation's ghost.
    reference_states: Vec<robot_model::KinematicState>,
    tracking: Tracking,
    /// The odometry frame of the simulated driver: the bag's world frame.
    world_frame: String,
    falls_seen: u64,
}

impl LocalRun {
    /// The simulated robot in the reference's first frame and the skill started at t = 0;
    /// `/robot_description` recorded.
    fn new(
        shared: Arc<SimShared>,
        policy: Policy,
        cfg: ControllerConfig,
        seconds: f64,
        files: RunFiles<'_>,
    ) -> Result<Self> {
        let rec = files.bag.map(Recorder::new).transpose()?;
        let animation = files.gif.map(|_| {
            SkillAnimation::new(format!(
                "{}: {seconds:.1} s through the policy runner, simulated Digit",
                policy.name
            ))
        });
        let reference_states = policy.reference.states.clone();
        let mut driver = SimDriver::new(shared.clone(), DriverConfig::default())?;
        driver.reset_to(&policy.reference.states[0])?;
        let tracking = Tracking {
            reference: policy.reference.observations.clone(),
            hand: trainer::reference::right_hand_obs_slot(&shared.model)?,
            fps: policy.reference.motion.fps,
            start_s: 0.0,
            height_sum: 0.0,
            error_sum: 0.0,
            error_n: 0,
        };
        let control_dt = shared.config.dt * shared.config.control_decimation as f64;
        let assembler = StateAssembler::new(&shared.model, 3.0 * control_dt);
        let mut controller = Controller::new(shared.clone(), cfg);
        controller.start(policy, 0.0);
        let mut run = LocalRun {
            names: controller.motor_names().to_vec(),
            world_frame: DriverConfig::default().odom_frame,
            shared,
            driver,
            assembler,
            controller,
            rec,
            animation,
            reference_states,
            tracking,
            falls_seen: 0,
        };
        if let Some(r) = run.rec.as_mut() {
            let description = crate::tf::robot_description(&run.shared.model);
            r.write(
                &topics::ROBOT_DESCRIPTION,
                &description,
                run.driver.stamp().as_nanos(),
            )?;
        }
        Ok(run)
    }

    /// One control period: sense, record, measure, control, then the physics.
    fn step(&mut self, step: usize) -> Result<()> {
        let now = self.driver.time_s();
        let stamp = self.driver.stamp();
        let js = self.driver.joint_state(stamp);
        let od = self.driver.odometry(stamp);
        if let Some(r) = self.rec.as_mut() {
            r.write(&topics::JOINT_STATES, &js, stamp.as_nanos())?;
            r.write(&topics::ODOM, &od, stamp.as_nanos())?;
            r.write(&topics::IMU, &self.driver.imu(stamp), stamp.as_nanos())?;
            // Foxglove and RViz place transforms by their stamps on the playback clock,
            // which is the bag's log time: /tf is stamped with it.
            let log_stamp = Time::from_nanos(r.log_time(stamp.as_nanos()));
            let state = self.driver.env().state();
            let tf = crate::tf::robot_tf(&self.shared.model, state, log_stamp, &self.world_frame);
            r.write(&topics::TF, &tf, stamp.as_nanos())?;
        }
        if let Some(a) = self.animation.as_mut() {
            let f = self
                .tracking
                .frame(now)
                .min(self.reference_states.len() - 1);
            a.offer(
                now,
                self.driver.env().state(),
                Some(&self.reference_states[f]),
            );
        }
        self.assembler.joint_states(js, now);
        self.assembler.odometry(od, now);
        let state = self.assembler.state(now);
        if let Ok(s) = &state {
            self.tracking.measure(&self.shared.model, s, now);
        }
        let tick = self.controller.tick(now, state);
        if let Some(t) = &tick.targets {
            let msg = joint_targets(&self.names, t, self.controller.velocities(), stamp);
            if let Some(r) = self.rec.as_mut() {
                r.write(&topics::JOINT_TARGETS, &msg, stamp.as_nanos())?;
            }
            self.driver
                .apply_targets(&msg)
                .map_err(|e| RunnerError::Driver(e.to_string()))?;
        }
        // /diagnostics at 2 Hz, as the node's default.
        if let Some(r) = self.rec.as_mut().filter(|_| step.is_multiple_of(25)) {
            let status = DiagnosticArray {
                header: msgs::std_msgs::Header {
                    stamp,
                    frame_id: String::new(),
                },
                status: vec![self.controller.status(self.assembler.age_s(now))],
            };
            r.write(&topics::DIAGNOSTICS, &status, stamp.as_nanos())?;
        }
        self.driver.step()?;
        if self.driver.resets() > self.falls_seen {
            // The driver put the robot back standing; the skill keeps running (the safety
            // filter's rate bound moves the targets over), tracking restarts its clock.
            self.falls_seen = self.driver.resets();
            self.tracking.start_s = self.driver.time_s();
            tracing::warn!(t = self.driver.time_s(), "the robot fell");
        }
        Ok(())
    }
}

/// Result of replaying a bag through the controller.
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct ReplayReport {
    /// Recorded `/joint_targets` messages compared.
    pub targets_compared: u64,
    /// Largest difference between a recorded and a recomputed target (rad).
    pub max_abs_diff_rad: f64,
}

/// Feeds the recorded `/joint_states` and `/odom` of `bag` (as `wia run --bag` writes it)
/// to a fresh controller running `policy`, and compares its targets with the recorded
/// `/joint_targets`. Deterministic inference makes them equal.
pub fn replay(
    shared: Arc<SimShared>,
    policy: Policy,
    cfg: ControllerConfig,
    bag: &Path,
) -> Result<ReplayReport> {
    let control_dt = shared.config.dt * shared.config.control_decimation as f64;
    let mut assembler = StateAssembler::new(&shared.model, 3.0 * control_dt);
    let mut controller = Controller::new(shared, cfg);
    let mut policy = Some(policy);
    let (mut compared, mut max_diff) = (0u64, 0.0f64);
    // Streamed: a long recording is not held in memory.
    for m in wia_runtime::bag::messages(bag, false)? {
        let m = m?;
        // Bags name topics fully qualified (`/joint_states`); older ones relative.
        match m.topic.trim_start_matches('/') {
            t if t == topics::JOINT_STATES.name => {
                let js: JointState = msgs::cdr::from_bytes(&m.data)
                    .map_err(|e| RunnerError::Bag(format!("{}: {e}", m.topic)))?;
                let now = stamp_s(&js.header.stamp);
                assembler.joint_states(js, now);
            }
            t if t == topics::ODOM.name => {
                let od: Odometry = msgs::cdr::from_bytes(&m.data)
                    .map_err(|e| RunnerError::Bag(format!("{}: {e}", m.topic)))?;
                let now = stamp_s(&od.header.stamp);
                assembler.odometry(od, now);
            }
            t if t == topics::JOINT_TARGETS.name => {
                let rec: JointTrajectory = msgs::cdr::from_bytes(&m.data)
                    .map_err(|e| RunnerError::Bag(format!("{}: {e}", m.topic)))?;
                let now = stamp_s(&rec.header.stamp);
                if let Some(p) = policy.take() {
                    // As run_local: the skill starts at t = 0 with the first targets.
                    controller.start(p, 0.0);
                }
                let tick = controller.tick(now, assembler.state(now));
                let Some(t) = tick.targets else {
                    return Err(RunnerError::Bag(format!(
                        "the controller published nothing at t = {now:.3} s where the bag has targets ({})",
                        controller.detail()
                    )));
                };
                let recorded = rec.points.first().ok_or_else(|| {
                    RunnerError::Bag(format!("{}: a message without a point", m.topic))
                })?;
                for (a, b) in t.iter().zip(&recorded.positions) {
                    max_diff = max_diff.max((a - b).abs());
                }
                compared += 1;
            }
            _ => {}
        }
    }
    if compared == 0 {
        return Err(RunnerError::Bag(format!(
            "{} has no {} messages",
            bag.display(),
            topics::JOINT_TARGETS.name
        )));
    }
    Ok(ReplayReport {
        targets_compared: compared,
        max_abs_diff_rad: max_diff,
    })
}

fn stamp_s(t: &Time) -> f64 {
    t.as_nanos() as f64 * 1e-9
}
