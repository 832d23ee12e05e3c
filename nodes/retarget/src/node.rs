//! The `retarget` ROS 2 node.
//!
//! Subscribes `human_motion` (wia_msgs/HumanMotion); for each clip, off the message thread,
//! retargets it, writes `<output_dir>/<prompt slug>.ref.json` and publishes
//! `reference_trajectory` (trajectory_msgs/JointTrajectory) and `reference_base_trajectory`
//! (trajectory_msgs/MultiDOFJointTrajectory, joint `base`), both reliable and latched so a
//! trainer that starts later still gets the last reference. Then it announces the file on
//! `reference_ready` (wia_msgs/ReferenceReady, with the clip's `request_id` and the file's
//! absolute path), which is what refine_chat waits for before it sends the train request. A
//! bad clip is logged with the reason and announced on `reference_ready` with an empty path
//! and the reason; the node keeps running. Topic names are relative (namespaces work).

use std::path::{Path, PathBuf};
use std::time::Duration;

use msgs::builtin_interfaces::Time;
use msgs::trajectory_msgs::{JointTrajectory, MultiDOFJointTrajectory};
use msgs::wia_msgs::{HumanMotion, ReferenceReady};
use robot_model::RobotModel;
use robot_model::reference::Provenance;
use serde::{Deserialize, Serialize};
use wia_runtime::clock::Clock;
use wia_runtime::node::{Publisher, drain};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::worker::Worker;
use wia_runtime::{
    Node, RosArgs, RuntimeError,
    params::{
        InvalidParameter, Parameters, require_in, require_positive, require_positive_at_most,
    },
    topics,
};

use crate::error::RetargetError;
use crate::input::motion_from_msg;
use crate::pipeline::{RetargetConfig, RetargetReport, Retargeter};
use crate::ros::{base_trajectory, joint_trajectory};

/// Parameters of the `retarget` node (`params/retarget.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RetargetParams {
    /// Where reference files are written (created if missing).
    pub output_dir: String,
    /// Reference rate, Hz.
    pub fps: f64,
    /// SQP iterations per frame.
    pub max_iterations: i64,
    /// World frame of the base trajectory.
    pub world_frame: String,
    /// End-effector error above which a frame counts as unreachable (warned), m.
    pub unreachable_error_m: f64,
    /// Clips that may wait while one is solved; more are refused (a failed reference_ready).
    pub max_queued: i64,
}

impl Default for RetargetParams {
    fn default() -> Self {
        RetargetParams {
            output_dir: "references".into(),
            fps: 50.0,
            max_iterations: 3,
            world_frame: "world".into(),
            unreachable_error_m: 0.05,
            max_queued: 8,
        }
    }
}

impl Parameters for RetargetParams {
    fn validate(&self) -> Result<(), InvalidParameter> {
        require_positive_at_most("fps", self.fps, 1000.0)?;
        require_in("max_iterations", self.max_iterations, 1..=100)?;
        require_in("max_queued", self.max_queued, 1..=1024)?;
        if self.output_dir.trim().is_empty() {
            return Err(InvalidParameter::new("output_dir", "must not be empty"));
        }
        require_positive("unreachable_error_m", self.unreachable_error_m)?;
        Ok(())
    }
}

impl RetargetParams {
    /// The retargeting settings these parameters select.
    pub fn config(&self) -> RetargetConfig {
        let mut c = RetargetConfig {
            fps: self.fps,
            unreachable_error_m: self.unreachable_error_m,
            ..Default::default()
        };
        c.solver.max_iterations = self.max_iterations as usize;
        c
    }
}

/// Errors that stop the node (bad clips do not).
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node runtime failed.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// Retargeting could not be set up.
    #[error(transparent)]
    Retarget(#[from] RetargetError),
    /// Publishing failed.
    #[error("publishing {topic}: {why}")]
    Publish {
        /// The topic.
        topic: String,
        /// The DDS error.
        why: String,
    },
    /// The output directory cannot be made.
    #[error("output_dir {path}: {why}")]
    OutputDir {
        /// The directory.
        path: String,
        /// The I/O error.
        why: String,
    },
}

/// What one clip produced.
#[derive(Debug, Clone)]
pub struct ClipOutput {
    /// The request the clip belongs to.
    pub request_id: String,
    /// The clip's prompt.
    pub prompt: String,
    /// The reference file written.
    pub path: PathBuf,
    /// The joint trajectory to publish.
    pub joints: JointTrajectory,
    /// The base trajectory to publish.
    pub base: MultiDOFJointTrajectory,
    /// Quality and speed.
    pub report: RetargetReport,
}

/// Handles one `/human_motion` message: checks it, retargets, writes the reference file
/// into `output_dir` and builds the two messages (stamped as the clip, or `now` when the
/// clip has no stamp). Errors name what is wrong with the clip.
pub fn handle_clip(
    r: &Retargeter,
    msg: &HumanMotion,
    output_dir: &Path,
    world_frame: &str,
    now: Time,
) -> Result<ClipOutput, RetargetError> {
    let motion = motion_from_msg(msg)?;
    let provenance = Provenance {
        created_by: format!("retarget node {}", env!("CARGO_PKG_VERSION")),
        source: Some(format!(
            "{} ({} frames at {} fps)",
            topics::HUMAN_MOTION.absolute(),
            msg.frame_count,
            msg.fps
        )),
        source_sha256: None,
        notes: Vec::new(),
    };
    let prompt = (!msg.prompt.is_empty()).then_some(msg.prompt.as_str());
    let out = r.retarget(&motion, prompt, provenance)?;
    let path = output_dir.join(format!(
        "{}.ref.json",
        robot_model::reference::slug(&msg.prompt)
    ));
    out.reference.save(&path)?;
    let path = std::path::absolute(&path).unwrap_or(path);
    let stamp = if msg.header.stamp == Time::default() {
        now
    } else {
        msg.header.stamp
    };
    Ok(ClipOutput {
        request_id: msg.request_id.clone(),
        prompt: msg.prompt.clone(),
        joints: joint_trajectory(&out.reference, stamp),
        base: base_trajectory(&out.reference, stamp, world_frame),
        path,
        report: out.report,
    })
}

/// The `/reference_ready` of a clip that gave no reference: an empty path and the reason.
fn not_ready(request_id: &str, prompt: &str, message: String, stamp: Time) -> ReferenceReady {
    ReferenceReady {
        header: header(stamp),
        request_id: request_id.into(),
        prompt: prompt.into(),
        message,
        ..Default::default()
    }
}

fn header(stamp: Time) -> msgs::std_msgs::Header {
    msgs::std_msgs::Header {
        stamp,
        frame_id: String::new(),
    }
}

/// What the solver thread gives back for one clip: the outputs, or the failed
/// `/reference_ready` to announce.
type ClipResult = Result<ClipOutput, Box<ReferenceReady>>;

/// Runs the node until `shutdown` is requested.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, params) = Node::with_parameters::<RetargetParams>("retarget", args)?;
    let output_dir = PathBuf::from(&params.output_dir);
    std::fs::create_dir_all(&output_dir).map_err(|e| NodeError::OutputDir {
        path: params.output_dir.clone(),
        why: e.to_string(),
    })?;
    let retargeter = Retargeter::new(&RobotModel::digit(), params.config())?;
    let sub = node.subscribe_to(&topics::HUMAN_MOTION)?;
    let outputs = Outputs::new(&mut node)?;
    tracing::info!(node = node.fully_qualified_name(), output_dir = %output_dir.display(), "retarget ready");
    let worker = spawn_solver(retargeter, &params, output_dir, outputs.clock.clone())?;
    while !shutdown.is_requested() {
        for msg in drain(&sub, topics::HUMAN_MOTION.name) {
            tracing::info!(request = %msg.request_id, prompt = %msg.prompt, frames = msg.frame_count, "human motion received");
            let (id, prompt) = (msg.request_id.clone(), msg.prompt.clone());
            if let Err(e) = worker.submit(msg) {
                tracing::error!(request = %id, "human motion refused: {e}");
                let why = format!("human motion refused: {e}");
                outputs.ready(not_ready(&id, &prompt, why, outputs.clock.now()))?;
            }
        }
        for out in worker.finished() {
            match out {
                Ok(o) => outputs.clip(o)?,
                Err(failed) => outputs.ready(*failed)?,
            }
        }
        shutdown.sleep(Duration::from_millis(10));
    }
    drop(worker);
    Ok(())
}

/// Solving runs on its own thread so the subscription keeps draining while a long clip is
/// solved; clips queue in order, at most `max_queued` of them.
fn spawn_solver(
    retargeter: Retargeter,
    params: &RetargetParams,
    output_dir: PathBuf,
    clock: Clock,
) -> Result<Worker<HumanMotion, ClipResult>, RuntimeError> {
    let world_frame = params.world_frame.clone();
    Worker::spawn(
        "retarget solver",
        params.max_queued as usize,
        move |msg: HumanMotion| {
            handle_clip(&retargeter, &msg, &output_dir, &world_frame, clock.now()).map_err(|e| {
                tracing::error!(request = %msg.request_id, prompt = %msg.prompt, "cannot retarget this human motion: {e}");
                Box::new(not_ready(
                    &msg.request_id,
                    &msg.prompt,
                    format!("cannot retarget this human motion: {e}"),
                    clock.now(),
                ))
            })
        },
    )
}

/// The node's publishers and its clock.
struct Outputs {
    joints: Publisher<JointTrajectory>,
    base: Publisher<MultiDOFJointTrajectory>,
    ready: Publisher<ReferenceReady>,
    clock: Clock,
}

impl Outputs {
    fn new(node: &mut Node) -> Result<Self, RuntimeError> {
        Ok(Outputs {
            joints: node.publish_on(&topics::REFERENCE_TRAJECTORY)?,
            base: node.publish_on(&topics::REFERENCE_BASE_TRAJECTORY)?,
            ready: node.publish_on(&topics::REFERENCE_READY)?,
            clock: node.clock(),
        })
    }

    /// Announces on `/reference_ready`.
    fn ready(&self, ready: ReferenceReady) -> Result<(), NodeError> {
        self.ready
            .publish(ready)
            .map_err(|e| publish_error(topics::REFERENCE_READY.name, e))
    }

    /// Publishes a retargeted clip's two trajectories, then announces its file.
    fn clip(&self, out: ClipOutput) -> Result<(), NodeError> {
        let r = &out.report;
        let ready = ReferenceReady {
            header: header(self.clock.now()),
            request_id: out.request_id.clone(),
            prompt: out.prompt.clone(),
            reference_path: out.path.display().to_string(),
            frames: r.frames as u32,
            ee_error_mean_m: r.ee_error_mean_m,
            message: String::new(),
        };
        let log = format!(
            "reference written to {} ({} frames, ee error mean {:.3} m / max {:.3} m, loop {:.1e} m, {:.0} frames/s)",
            out.path.display(),
            r.frames,
            r.ee_error_mean_m,
            r.ee_error_max_m,
            r.loop_error_max_m,
            r.frames_per_s
        );
        self.joints
            .publish(out.joints)
            .map_err(|e| publish_error(topics::REFERENCE_TRAJECTORY.name, e))?;
        self.base
            .publish(out.base)
            .map_err(|e| publish_error(topics::REFERENCE_BASE_TRAJECTORY.name, e))?;
        self.ready(ready)?;
        tracing::info!(request = %out.request_id, "{log}");
        Ok(())
    }
}

fn publish_error(topic: &str, e: impl std::fmt::Debug) -> NodeError {
    NodeError::Publish {
        topic: topic.into(),
        why: format!("{e:?}"),
    }
}
