//! The `refine_chat` ROS 2 node (feature `node`) and the coordinator of the language →
//! skill pipeline. Subscribes `command` (std_msgs/String), refines on a worker thread (the
//! text encoder takes ~100 ms, an LLM seconds; the node keeps taking messages meanwhile),
//! and for each new command (a repeat within `repeat_window_s` is not one) gives a request
//! id that travels with it: `motion_prompt` (wia_msgs/MotionPrompt, for text_to_motion) →
//! `human_motion` → the retarget node's `reference_ready` → `train_request`
//! (wia_msgs/TrainRequest with the reference's path, warm-started from the closest skill's
//! checkpoint), sent only when that request's reference is ready and no other request is
//! training ([`crate::pipeline`] has the rules). `refine_status` (wia_msgs/RefineResult)
//! reports each request's state; `train_progress` closes it. The conversation (current
//! prompt, turns) is kept in the conversation file shared with `wia refine`; the history is
//! the skill library, re-read for every command. Empty commands are logged as errors and
//! publish nothing.

use std::collections::HashMap;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use msgs::builtin_interfaces::Time;
use msgs::std_msgs;
use msgs::wia_msgs::{MotionPrompt, ReferenceReady, RefineResult, TrainProgress, TrainRequest};
use serde::{Deserialize, Serialize};
use wia_runtime::clock::Clock;
use wia_runtime::node::{Publisher, Subscription, drain};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::worker::Worker;
use wia_runtime::{
    Node, RosArgs,
    params::{
        InvalidParameter, Parameters, require_at_least, require_in, require_positive,
        require_positive_at_most,
    },
    topics,
};

use crate::pipeline::{Action, Pipeline, PipelineConfig, RefineStatus, Status};

use crate::chat::{ChatConfig, ChatRefiner};
use crate::conversation::Conversation;
use crate::embedded::EmbeddedRefiner;
use crate::library;
use crate::session::{Outcome, turn};
use crate::{RefineError, Refiner, check_command};

/// Parameters of the node (`--ros-args -p name:=value`, `params/refine_chat.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefineChatParams {
    /// "embedded" (offline rules + MiniLM) or "openai" (an OpenAI-compatible server,
    /// falling back to embedded).
    pub backend: String,
    /// Chat server base URL ("" = `$WIA_LLM_BASE_URL` or OpenAI).
    pub base_url: String,
    /// Chat model ("" = `$WIA_LLM_MODEL` or gpt-4o-mini). The key comes from the
    /// environment only (`WIA_LLM_API_KEY` / `OPENAI_API_KEY`).
    pub model: String,
    /// Time limit of one chat request, seconds.
    pub timeout_s: f64,
    /// Chat retries before falling back.
    pub max_retries: i64,
    /// `budget_steps` of each train request.
    pub budget_steps: i64,
    /// Conversation file ("" = `$WIA_CONVERSATION` or
    /// `~/.local/share/wia/conversation.json`).
    pub conversation: String,
    /// Least sentence similarity for a closest prompt.
    pub similarity_threshold: f64,
    /// all-MiniLM-L6-v2 directory ("" = `$WIA_TEXT_ENCODER_DIR` or the cache).
    pub text_encoder_dir: String,
    /// Shipped skills ("" = `$WIA_SKILLS` or `./skills`).
    pub skills_dir: String,
    /// Locally trained skills ("" = `$WIA_LOCAL_SKILLS` or `~/.local/share/wia/skills`).
    pub local_skills_dir: String,
    /// A command equal to the previous one within this many seconds of its last copy is
    /// the same command (0: every copy is new).
    pub repeat_window_s: f64,
    /// Seconds to wait for a request's reference motion before it fails.
    pub reference_timeout_s: f64,
    /// Seconds to wait for the trainer's first answer to a train request before it fails.
    pub trainer_ack_timeout_s: f64,
    /// New commands accepted in any minute (repeats do not count; 0: no limit); beyond it a
    /// command is refused (`rate_limited` on `/refine_status`).
    pub max_commands_per_minute: i64,
    /// Commands that may wait while one is refined; more fail at once (`failed`, "queue full").
    pub max_queued: i64,
}

impl Default for RefineChatParams {
    fn default() -> Self {
        RefineChatParams {
            backend: "embedded".into(),
            base_url: String::new(),
            model: String::new(),
            timeout_s: 30.0,
            max_retries: 2,
            budget_steps: 409_600,
            conversation: String::new(),
            // The decimal the f32 constant was written as (0.24), not its binary widening
            // (0.23999999…): what params/refine_chat.yaml says, read back as the same f32.
            similarity_threshold: crate::DEFAULT_THRESHOLD
                .to_string()
                .parse()
                .expect("a float's decimal form parses"),
            text_encoder_dir: String::new(),
            skills_dir: String::new(),
            local_skills_dir: String::new(),
            repeat_window_s: PipelineConfig::default().repeat_window_s,
            reference_timeout_s: PipelineConfig::default().reference_timeout_s,
            trainer_ack_timeout_s: PipelineConfig::default().trainer_ack_timeout_s,
            max_commands_per_minute: PipelineConfig::default().max_commands_per_minute as i64,
            max_queued: 8,
        }
    }
}

impl Parameters for RefineChatParams {
    fn dynamic() -> &'static [&'static str] {
        &[
            "budget_steps",
            "repeat_window_s",
            "reference_timeout_s",
            "trainer_ack_timeout_s",
            "max_commands_per_minute",
        ]
    }

    fn validate(&self) -> Result<(), InvalidParameter> {
        if !matches!(self.backend.as_str(), "embedded" | "openai") {
            return Err(InvalidParameter::new(
                "backend",
                format!("must be \"embedded\" or \"openai\", got {:?}", self.backend),
            ));
        }
        require_positive_at_most("timeout_s", self.timeout_s, 600.0)?;
        require_in("max_retries", self.max_retries, 0..=10)?;
        require_at_least("budget_steps", self.budget_steps, 1)?;
        require_in("similarity_threshold", self.similarity_threshold, 0.0..=1.0)?;
        require_in("max_queued", self.max_queued, 1..=1024)?;
        require_in(
            "max_commands_per_minute",
            self.max_commands_per_minute,
            0..=100_000,
        )?;
        require_in("repeat_window_s", self.repeat_window_s, 0.0..=3600.0)?;
        for (name, v) in [
            ("reference_timeout_s", self.reference_timeout_s),
            ("trainer_ack_timeout_s", self.trainer_ack_timeout_s),
        ] {
            require_positive(name, v)?;
        }
        Ok(())
    }
}

impl RefineChatParams {
    /// The conversation file.
    pub fn conversation_path(&self) -> PathBuf {
        if self.conversation.is_empty() {
            crate::conversation::default_path()
        } else {
            PathBuf::from(&self.conversation)
        }
    }

    /// The pipeline's timing rules.
    pub fn pipeline_config(&self) -> PipelineConfig {
        PipelineConfig {
            repeat_window_s: self.repeat_window_s,
            reference_timeout_s: self.reference_timeout_s,
            trainer_ack_timeout_s: self.trainer_ack_timeout_s,
            max_commands_per_minute: self.max_commands_per_minute as u32,
        }
    }

    /// The skill roots.
    pub fn skill_roots(&self) -> Vec<(PathBuf, &'static str)> {
        let mut roots = library::default_roots();
        if !self.skills_dir.is_empty() {
            roots[0].0 = PathBuf::from(&self.skills_dir);
        }
        if !self.local_skills_dir.is_empty() {
            roots[1].0 = PathBuf::from(&self.local_skills_dir);
        }
        roots
    }

    /// The refiner these parameters ask for.
    pub fn refiner(&self) -> Result<Box<dyn Refiner + Send>, RefineError> {
        let dir =
            (!self.text_encoder_dir.is_empty()).then(|| PathBuf::from(&self.text_encoder_dir));
        let embedded =
            EmbeddedRefiner::load(dir.as_deref())?.with_threshold(self.similarity_threshold as f32);
        Ok(match self.backend.as_str() {
            "openai" => {
                let mut c = ChatConfig::new(Some(&self.base_url), Some(&self.model));
                c.timeout = Duration::from_secs_f64(self.timeout_s);
                c.max_retries = self.max_retries as u32;
                Box::new(ChatRefiner::new(c, Some(embedded)))
            }
            _ => Box::new(embedded),
        })
    }
}

/// Errors of the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// DDS, names, parameters.
    #[error(transparent)]
    Runtime(#[from] wia_runtime::RuntimeError),
    /// The refiner or conversation could not be set up.
    #[error(transparent)]
    Refine(#[from] RefineError),
    /// Publishing failed.
    #[error("publishing {0}: {1}")]
    Publish(&'static str, String),
}

fn header(stamp: Time) -> std_msgs::Header {
    std_msgs::Header {
        stamp,
        frame_id: String::new(),
    }
}

/// The messages for a refined request, stamped `stamp`: (motion_prompt, train_request
/// without its reference, refine_status `refined`).
pub fn messages(
    o: &Outcome,
    request_id: &str,
    budget_steps: u64,
    stamp: Time,
) -> (MotionPrompt, TrainRequest, RefineResult) {
    let r = &o.refinement;
    let init = o
        .closest
        .as_ref()
        .map(|e| e.checkpoint.display().to_string())
        .unwrap_or_default();
    (
        MotionPrompt {
            header: header(stamp),
            request_id: request_id.to_string(),
            prompt: r.prompt.clone(),
        },
        TrainRequest {
            header: header(stamp),
            request_id: request_id.to_string(),
            skill_name: robot_model::reference::slug(&r.prompt),
            prompt: r.prompt.clone(),
            reference_path: String::new(),
            init_checkpoint: init.clone(),
            budget_steps,
        },
        RefineResult {
            header: header(stamp),
            request_id: request_id.to_string(),
            status: RefineStatus::Refined.as_str().into(),
            message: "motion prompt sent; waiting for its reference motion".into(),
            command: o.command.clone(),
            prompt: r.prompt.clone(),
            has_closest: r.closest_prompt_in_history.is_some(),
            closest_prompt_in_history: r.closest_prompt_in_history.clone().unwrap_or_default(),
            init_checkpoint: init,
            motion_history: r.motion_history.clone(),
            backend: r.backend.clone(),
        },
    )
}

/// The /refine_status message of a pipeline status, stamped `stamp`.
pub fn status_message(s: &Status, stamp: Time) -> RefineResult {
    RefineResult {
        header: header(stamp),
        request_id: s.request_id.clone(),
        status: s.status.as_str().into(),
        message: s.message.clone(),
        command: s.command.clone(),
        prompt: s.prompt.clone(),
        ..Default::default()
    }
}

/// The node's publishers.
struct Outputs {
    prompts: Publisher<MotionPrompt>,
    requests: Publisher<TrainRequest>,
    status: Publisher<RefineResult>,
    clock: Clock,
}

/// Carries out the pipeline's actions: refinement jobs to the worker, train requests and
/// statuses to their topics. Returns the jobs the worker refused (request id, why).
fn act(
    actions: Vec<Action>,
    out: &Outputs,
    worker: &RefineWorker,
    pending: &mut HashMap<String, TrainRequest>,
) -> Result<Vec<(String, String)>, NodeError> {
    let mut refused = Vec::new();
    for a in actions {
        match a {
            Action::Refine {
                request_id,
                command,
            } => match worker.submit((request_id.clone(), command.clone())) {
                Ok(()) => tracing::info!(request = request_id, command, "command queued"),
                Err(e) => refused.push((request_id, e.to_string())),
            },
            Action::Train {
                request_id,
                reference_path,
            } => {
                let Some(mut t) = pending.remove(&request_id) else {
                    tracing::error!(request = request_id, "no train request kept; skipped");
                    continue;
                };
                t.header = header(out.clock.now());
                t.reference_path = reference_path;
                tracing::info!(
                    request = request_id,
                    reference = t.reference_path,
                    "train request sent"
                );
                out.requests.publish(t).map_err(|e| {
                    NodeError::Publish(topics::TRAIN_REQUEST.name, format!("{e:?}"))
                })?;
            }
            Action::Status(s) => {
                if s.status == RefineStatus::Failed {
                    tracing::error!(request = s.request_id, "{}", s.message);
                } else {
                    tracing::info!(request = s.request_id, status = %s.status, "{}", s.message);
                }
                if !matches!(
                    s.status,
                    RefineStatus::Queued | RefineStatus::Training | RefineStatus::Repeat
                ) {
                    pending.remove(&s.request_id);
                }
                out.status
                    .publish(status_message(&s, out.clock.now()))
                    .map_err(|e| {
                        NodeError::Publish(topics::REFINE_STATUS.name, format!("{e:?}"))
                    })?;
            }
        }
    }
    Ok(refused)
}

/// A refinement turn that failed: the command and why.
#[derive(Debug, thiserror::Error)]
#[error("{command:?}: {source}")]
struct TurnFailed {
    command: String,
    source: RefineError,
}

type Refined = (String, Result<Outcome, TurnFailed>);

/// The refinement worker: (request id, command) in, (request id, outcome) out, in order, so
/// each turn refines the conversation the previous one left.
type RefineWorker = Worker<(String, String), Refined>;

/// Sets up the refiner and the conversation and starts the worker; a missing encoder or a
/// corrupt conversation is a start-up error, not a silent node. Returns the worker and the
/// conversation file.
fn spawn_worker(p: &RefineChatParams) -> Result<(RefineWorker, PathBuf), NodeError> {
    let mut refiner = p.refiner()?;
    let conv_path = p.conversation_path();
    Conversation::load(&conv_path)?;
    let (conv, roots) = (conv_path.clone(), p.skill_roots());
    let worker = Worker::spawn(
        "refine worker",
        p.max_queued as usize,
        move |(id, command): (String, String)| {
            let r = turn(refiner.as_mut(), &command, &conv, &roots, true)
                .map_err(|source| TurnFailed { command, source });
            (id, r)
        },
    )?;
    Ok((worker, conv_path))
}

/// The node's subscriptions.
struct Inputs {
    commands: Subscription<std_msgs::String>,
    references: Subscription<ReferenceReady>,
    progress: Subscription<TrainProgress>,
}

impl Inputs {
    fn subscribe(node: &mut Node) -> Result<Inputs, NodeError> {
        Ok(Inputs {
            commands: node.subscribe_to(&topics::COMMAND)?,
            references: node.subscribe_to(&topics::REFERENCE_READY)?,
            progress: node.subscribe_to(&topics::TRAIN_PROGRESS)?,
        })
    }

    /// Hands what arrived (commands, references, training progress) to the pipeline;
    /// returns the actions it asks for.
    fn take(&self, pipeline: &mut Pipeline, now: f64) -> Vec<Action> {
        let mut actions = Vec::new();
        for msg in drain(&self.commands, topics::COMMAND.name) {
            match check_command(&msg.data) {
                Ok(c) => actions.push(pipeline.command(c, now)),
                Err(e) => tracing::error!("rejected command: {e}"),
            }
        }
        for r in drain(&self.references, topics::REFERENCE_READY.name) {
            let path = if r.reference_path.is_empty() {
                Err(r.message.as_str())
            } else {
                Ok(r.reference_path.as_str())
            };
            actions.extend(pipeline.reference(&r.request_id, path, now));
        }
        for m in drain(&self.progress, topics::TRAIN_PROGRESS.name) {
            actions.extend(pipeline.progress(&m.request_id, &m.state, &m.message, now));
        }
        actions
    }
}

impl Outputs {
    fn advertise(node: &mut Node) -> Result<Outputs, NodeError> {
        Ok(Outputs {
            prompts: node.publish_on(&topics::MOTION_PROMPT)?,
            requests: node.publish_on(&topics::TRAIN_REQUEST)?,
            status: node.publish_on(&topics::REFINE_STATUS)?,
            clock: node.clock(),
        })
    }

    /// Publishes a refined request's motion prompt and `refined` status; returns its train
    /// request, to be sent once its reference is ready.
    fn refined(&self, o: &Outcome, id: &str, budget_steps: u64) -> Result<TrainRequest, NodeError> {
        let (m, t, s) = messages(o, id, budget_steps, self.clock.now());
        self.prompts
            .publish(m)
            .map_err(|e| NodeError::Publish(topics::MOTION_PROMPT.name, format!("{e:?}")))?;
        self.status
            .publish(s)
            .map_err(|e| NodeError::Publish(topics::REFINE_STATUS.name, format!("{e:?}")))?;
        tracing::info!(
            request = id,
            command = o.command,
            prompt = o.refinement.prompt,
            closest = ?o.refinement.closest_prompt_in_history,
            backend = o.refinement.backend,
            "refined"
        );
        Ok(t)
    }
}

/// The prefix of this run's request ids: the start time in milliseconds, so ids of
/// different runs differ.
fn request_prefix() -> String {
    let start_ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis())
        .unwrap_or(0);
    format!("refine-{start_ms}")
}

/// Runs the node until `shutdown`.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p): (Node, RefineChatParams) = Node::with_parameters("refine_chat", args)?;
    let inputs = Inputs::subscribe(&mut node)?;
    let out = Outputs::advertise(&mut node)?;
    let (worker, conv_path) = spawn_worker(&p)?;
    tracing::info!(
        node = node.fully_qualified_name(),
        backend = p.backend,
        conversation = %conv_path.display(),
        repeat_window_s = p.repeat_window_s,
        "refine_chat running"
    );
    let mut pipeline = Pipeline::new(p.pipeline_config(), &request_prefix());
    let mut pending: HashMap<String, TrainRequest> = HashMap::new();
    let live = node.live_parameters::<RefineChatParams>();
    let (mut p, mut version) = (p, 0);
    let start = Instant::now();
    while !shutdown.is_requested() {
        let now = start.elapsed().as_secs_f64();
        if let Some(l) = live.as_ref().filter(|l| l.version() != version) {
            (p, version) = (l.get(), l.version());
            pipeline.set_config(p.pipeline_config());
        }
        let mut actions = inputs.take(&mut pipeline, now);
        for (id, done) in worker.finished() {
            match done {
                Ok(o) => {
                    let t = out.refined(&o, &id, p.budget_steps as u64)?;
                    pipeline.refined(&id, &o.refinement.prompt, now);
                    pending.insert(id, t);
                }
                Err(e) => actions.extend(pipeline.refine_failed(&id, &e.to_string())),
            }
        }
        actions.extend(pipeline.tick(now));
        for (id, why) in act(actions, &out, &worker, &mut pending)? {
            let failed = pipeline.refine_failed(&id, &why);
            act(failed, &out, &worker, &mut pending)?;
        }
        shutdown.sleep(Duration::from_millis(10));
    }
    drop(worker);
    Ok(())
}
