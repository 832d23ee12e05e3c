//! The `trainer` ROS 2 node (feature `node`): trains skills on request.
//!
//! Subscribes `train_request` (wia_msgs/TrainRequest, reliable) and `train_cancel`
//! (std_msgs/String: a request id, or `""` / `"*"` for the running job); publishes
//! `train_progress` (wia_msgs/TrainProgress, reliable: one per state change and one per PPO
//! iteration) and `skill_ready` (wia_msgs/SkillReady, reliable + transient local).
//!
//! The same jobs can be asked for as the ROS 2 action `train_skill` (wia_msgs/action/
//! TrainSkill, see [`ACTION_NAME`]): a goal is a request (accepted, or rejected where a topic
//! request would fail at once), each progress message is also the goal's feedback, the job's
//! end its result (done → succeeded, cancelled → canceled, failed → aborted), and a cancel
//! request cancels as `train_cancel` does. Topics and action share one queue.
//!
//! One job runs at a time, on a worker thread; further requests wait in a FIFO queue of at
//! most `max_queued` (each gets a `queued` progress message). A job's run directory is `skills_dir/<skill_name>`: a
//! directory that already holds checkpoints resumes (so a cancelled job continues where it
//! stopped), otherwise `init_checkpoint` warm-starts. Cancel stops at the next iteration
//! boundary after writing a checkpoint. A finished job is evaluated (deterministic policy)
//! and announced on `skill_ready`. A request that cannot run (bad name, missing or corrupt
//! reference, unreadable init checkpoint, a failure while training) gets a `failed` progress
//! message naming the cause, and the node keeps serving.

use std::collections::{HashSet, VecDeque};
use std::ops::ControlFlow;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::{Duration, SystemTime};

use msgs::std_msgs;
use msgs::unique_identifier_msgs::UUID;
use msgs::wia_msgs::{
    SkillReady, TrainProgress, TrainRequest, TrainSkillFeedback, TrainSkillGoal, TrainSkillResult,
};
use serde::{Deserialize, Serialize};
use wia_runtime::action::{ActionRequest, ActionServer, GoalEnd, RpcMapping};
use wia_runtime::node::{Publisher, drain};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::worker::Worker;
use wia_runtime::{
    Node, RosArgs, RuntimeError,
    params::{
        InvalidParameter, Parameters, require_at_least, require_in, require_positive_at_most,
    },
    topics,
};

use crate::config::TrainConfig;
use crate::metrics::IterationMetrics;
use crate::reference::PreparedReference;
use crate::runner::Trainer;

/// The training action (relative: it resolves in the node's namespace).
pub const ACTION_NAME: &str = "train_skill";
/// The training action's type.
pub const ACTION_TYPE: &str = "wia_msgs/action/TrainSkill";

pub use msgs::wia_msgs::TrainState;

/// Parameters of the `trainer` node (`params/trainer.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrainerParams {
    /// Where skills are trained (`<skills_dir>/<skill_name>`); "" = `$WIA_LOCAL_SKILLS` or
    /// `~/.local/share/wia/skills` (the local root `wia skills` lists).
    pub skills_dir: String,
    /// Where the retarget node writes reference motions (`<prompt slug>.ref.json`), for
    /// requests without `reference_path`.
    pub reference_dir: String,
    /// Step budget of requests with `budget_steps` 0.
    pub default_budget_steps: i64,
    /// Largest budget a request may ask for; above it the request is refused (a message
    /// must not occupy the machine for days).
    pub max_budget_steps: i64,
    /// Parallel environments of a new run (a resumed run keeps its own).
    pub envs: i64,
    /// Simulation threads (training and evaluation).
    pub threads: i64,
    /// Evaluation episodes after training.
    pub eval_episodes: i64,
    /// Evaluation episode length (s).
    pub eval_seconds: f64,
    /// Seed of new runs and of the evaluation.
    pub seed: i64,
    /// Requests that may wait behind the running job; one more is refused (`failed`, or a
    /// rejected goal).
    pub max_queued: i64,
    /// Directories besides `reference_dir`, the skills directory and the skill library's
    /// roots from which a request's `reference_path` and `init_checkpoint` may come; a path
    /// elsewhere is refused.
    pub path_roots: Vec<String>,
    /// How the `train_skill` action's services frame a request's id on DDS, which must be
    /// what the clients' RMW does: `cyclone` (rmw_cyclonedds_cpp) or `enhanced`
    /// (rmw_fastrtps_cpp, ROS 2's default RMW; rmw_connextdds).
    pub action_rpc_mapping: String,
}

impl Default for TrainerParams {
    fn default() -> Self {
        TrainerParams {
            skills_dir: String::new(),
            reference_dir: "references".into(),
            default_budget_steps: 400_000,
            max_budget_steps: 50_000_000,
            envs: 32,
            threads: 2,
            eval_episodes: 4,
            eval_seconds: 5.0,
            seed: 1,
            max_queued: 8,
            path_roots: Vec::new(),
            action_rpc_mapping: "cyclone".into(),
        }
    }
}

impl Parameters for TrainerParams {
    fn validate(&self) -> Result<(), InvalidParameter> {
        require_at_least("default_budget_steps", self.default_budget_steps, 1)?;
        if self.max_budget_steps < self.default_budget_steps {
            return Err(InvalidParameter::new(
                "max_budget_steps",
                format!(
                    "({}) must be ≥ default_budget_steps ({})",
                    self.max_budget_steps, self.default_budget_steps
                ),
            ));
        }
        require_in("envs", self.envs, 1..=4096)?;
        require_in("threads", self.threads, 1..=256)?;
        require_in("eval_episodes", self.eval_episodes, 1..=1024)?;
        require_positive_at_most("eval_seconds", self.eval_seconds, 600.0)?;
        require_at_least("seed", self.seed, 0)?;
        require_in("max_queued", self.max_queued, 0..=1024)?;
        RpcMapping::parse(&self.action_rpc_mapping)
            .map_err(|e| InvalidParameter::new("action_rpc_mapping", e.to_string()))?;
        Ok(())
    }
}

impl TrainerParams {
    /// The skills directory these parameters select: `skills_dir` (a leading `~/` is the
    /// home directory), or `$WIA_LOCAL_SKILLS`, or `~/.local/share/wia/skills`.
    pub fn skills_root(&self) -> PathBuf {
        if self.skills_dir.is_empty() {
            return skill_catalogue::local_root();
        }
        match self.skills_dir.strip_prefix("~/") {
            Some(rest) => skill_catalogue::home().join(rest),
            None => PathBuf::from(&self.skills_dir),
        }
    }

    /// Where paths named in requests must lie: `reference_dir`, the skills directory, the
    /// skill library's roots and `path_roots`.
    pub fn path_roots(&self) -> Vec<PathBuf> {
        let mut roots = vec![PathBuf::from(&self.reference_dir), self.skills_root()];
        roots.extend(skill_catalogue::default_roots().into_iter().map(|(r, _)| r));
        roots.extend(self.path_roots.iter().map(PathBuf::from));
        roots
    }

    /// The training settings of a new run with this budget.
    pub fn train_config(&self, budget_steps: u64) -> TrainConfig {
        TrainConfig {
            envs: self.envs as usize,
            threads: self.threads as usize,
            seed: self.seed as u64,
            total_steps: budget_steps,
            ..TrainConfig::default()
        }
    }
}

/// Errors that stop the node (a bad request does not).
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// The node runtime failed.
    #[error(transparent)]
    Runtime(#[from] RuntimeError),
    /// Publishing failed.
    #[error("publishing {0}: {1}")]
    Publish(&'static str, String),
    /// The worker thread could not be started.
    #[error("starting the training worker: {0}")]
    Worker(String),
}

/// Why a training request cannot run: the message of its `failed` progress.
#[derive(Debug, PartialEq, Eq, thiserror::Error)]
pub enum RequestError {
    /// The skill name is empty.
    #[error("empty skill name")]
    EmptySkillName,
    /// The skill name would leave `skills_dir`.
    #[error("skill name '{0}' must not contain '/', '\\' or '..'")]
    SkillNameLeaves(String),
    /// The skill name would be hidden or unprintable.
    #[error("skill name '{0}' must not start with '.' or contain control characters")]
    SkillNameHidden(String),
    /// The request names no motion to train on.
    #[error("the request has neither reference_path nor prompt")]
    NoReference,
    /// The retarget node wrote no reference for the request's prompt.
    #[error(
        "no reference motion for prompt '{prompt}': {expected} does not exist and no *.ref.json in {dir} has that prompt (run the retarget node on it, or give reference_path)"
    )]
    NoReferenceForPrompt {
        /// The request's prompt.
        prompt: String,
        /// The file the retarget node would have written for it.
        expected: String,
        /// The node's `reference_dir`.
        dir: String,
    },
    /// The reference file the request names does not exist.
    #[error("reference motion {0} does not exist")]
    MissingReference(String),
    /// The warm-start checkpoint is neither a path nor a skill of the library.
    #[error("init checkpoint {name} does not exist (nor as a skill in {skills_dir})")]
    MissingInit {
        /// The request's `init_checkpoint`.
        name: String,
        /// Where skills are looked up by name.
        skills_dir: String,
    },
    /// The request asks for more steps than the node allows.
    #[error("budget_steps {asked} is above the node's max_budget_steps {max}")]
    OverBudget {
        /// The request's `budget_steps`.
        asked: u64,
        /// The node's `max_budget_steps`.
        max: i64,
    },
    /// A path the request names lies outside the node's roots.
    #[error("{field}: {source}")]
    Outside {
        /// The request's field.
        field: &'static str,
        /// Why it is refused.
        source: skill_catalogue::ConfinedSkillError,
    },
    /// The queue is full; the same request may be sent again later.
    #[error(
        "the queue is full ({waiting} request(s) waiting, max_queued {max}); send it again later"
    )]
    QueueFull {
        /// Requests waiting.
        waiting: usize,
        /// The node's `max_queued`.
        max: i64,
    },
}

/// Checks a skill name: it becomes a directory under `skills_dir`, so it must be one
/// non-empty path component (no `/`, `\`, `..`, leading `.` or control characters).
pub fn check_skill_name(name: &str) -> Result<(), RequestError> {
    if name.is_empty() {
        return Err(RequestError::EmptySkillName);
    }
    if name.contains('/') || name.contains('\\') || name.contains("..") {
        return Err(RequestError::SkillNameLeaves(name.into()));
    }
    if name.starts_with('.') || name.chars().any(char::is_control) {
        return Err(RequestError::SkillNameHidden(name.into()));
    }
    Ok(())
}

fn same_prompt(a: &str, b: &str) -> bool {
    let norm = |s: &str| {
        s.split_whitespace()
            .map(str::to_lowercase)
            .collect::<Vec<_>>()
            .join(" ")
    };
    norm(a) == norm(b)
}

/// The reference motion the retarget node wrote for `prompt` in `dir`: `<slug>.ref.json`,
/// else the newest `*.ref.json` whose stored prompt is `prompt` (case and spacing ignored).
pub fn find_reference(dir: &Path, prompt: &str) -> Result<PathBuf, RequestError> {
    if prompt.trim().is_empty() {
        return Err(RequestError::NoReference);
    }
    let by_slug = dir.join(format!("{}.ref.json", robot_model::reference::slug(prompt)));
    if by_slug.is_file() {
        return Ok(by_slug);
    }
    #[derive(Deserialize)]
    struct PromptOnly {
        prompt: Option<String>,
    }
    let mut best: Option<(SystemTime, PathBuf)> = None;
    if let Ok(rd) = std::fs::read_dir(dir) {
        for entry in rd.flatten() {
            let path = entry.path();
            if !path.to_string_lossy().ends_with(".ref.json") {
                continue;
            }
            let Ok(file) = std::fs::File::open(&path) else {
                continue;
            };
            let Ok(p) = serde_json::from_reader::<_, PromptOnly>(std::io::BufReader::new(file))
            else {
                continue;
            };
            if !p.prompt.is_some_and(|p| same_prompt(&p, prompt)) {
                continue;
            }
            let t = entry
                .metadata()
                .and_then(|m| m.modified())
                .unwrap_or(SystemTime::UNIX_EPOCH);
            if best.as_ref().is_none_or(|(bt, _)| t > *bt) {
                best = Some((t, path));
            }
        }
    }
    best.map(|(_, p)| p)
        .ok_or_else(|| RequestError::NoReferenceForPrompt {
            prompt: prompt.into(),
            expected: by_slug.display().to_string(),
            dir: dir.display().to_string(),
        })
}

/// One accepted request.
#[derive(Clone, Debug)]
struct Job {
    request_id: String,
    skill_name: String,
    prompt: String,
    reference_path: String,
    init_checkpoint: String,
    budget_steps: u64,
    cancel: Arc<AtomicBool>,
    /// Stamps of the job's messages.
    clock: wia_runtime::clock::Clock,
}

/// What the worker reports (published by the message thread, in order).
enum Event {
    Progress(Report),
    Ready(SkillReady),
}

/// One progress report of a job: its `train_progress` message, and what the action's
/// feedback and result carry beyond it.
#[derive(Clone, Debug)]
struct Report {
    progress: TrainProgress,
    /// The PPO iteration just ended (0 before the first).
    iteration: u32,
    /// Collection speed of that iteration (NaN outside iterations).
    steps_per_s: f64,
    /// The checkpoint directory a finished job left ("" if none).
    checkpoint: String,
}

impl From<TrainProgress> for Report {
    fn from(progress: TrainProgress) -> Report {
        Report {
            progress,
            iteration: 0,
            steps_per_s: f64::NAN,
            checkpoint: String::new(),
        }
    }
}

fn header(job: &Job) -> std_msgs::Header {
    job.clock.header("")
}

fn progress(job: &Job, state: TrainState, steps: u64, message: impl Into<String>) -> TrainProgress {
    TrainProgress {
        header: header(job),
        request_id: job.request_id.clone(),
        skill_name: job.skill_name.clone(),
        state: state.as_str().into(),
        steps,
        budget_steps: job.budget_steps,
        mean_reward: f64::NAN,
        tracking_error_m: f64::NAN,
        fall_fraction: f64::NAN,
        message: message.into(),
    }
}

type TrainSkillServer = ActionServer<TrainSkillGoal, TrainSkillResult, TrainSkillFeedback>;

/// Runs the node until `shutdown` is requested; the running job is then stopped at its next
/// iteration boundary with a checkpoint, and queued jobs are reported cancelled.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p) = Node::with_parameters::<TrainerParams>("trainer", args)?;
    let skills_dir = p.skills_root();
    let requests = node.subscribe_to(&topics::TRAIN_REQUEST)?;
    let cancels = node.subscribe_to(&topics::TRAIN_CANCEL)?;
    let progress_pub = node.publish_on(&topics::TRAIN_PROGRESS)?;
    let ready_pub = node.publish_on(&topics::SKILL_READY)?;
    let mapping = RpcMapping::parse(&p.action_rpc_mapping).expect("checked with the parameters");
    let mut action: TrainSkillServer = node.action_server(ACTION_NAME, ACTION_TYPE, mapping)?;
    let clock = node.clock();
    let (events_tx, events) = mpsc::channel::<Event>();
    let worker = spawn_worker(&p, &skills_dir, events_tx)?;
    tracing::info!(
        node = node.fully_qualified_name(),
        skills_dir = %skills_dir.display(),
        reference_dir = %p.reference_dir,
        action = action.name(),
        action_rpc_mapping = %p.action_rpc_mapping,
        "trainer ready"
    );
    let publish = |m: TrainProgress| {
        tracing::debug!(request = %m.request_id, state = %m.state, steps = m.steps, "{}", m.message);
        progress_pub
            .publish(m)
            .map_err(|e| NodeError::Publish(topics::TRAIN_PROGRESS.name, format!("{e:?}")))
    };
    let mut jobs = Jobs::default();
    let mut goals = Goals::default();
    while !shutdown.is_requested() {
        for msg in drain(&requests, topics::TRAIN_REQUEST.name) {
            admit_request(msg, &mut jobs, &p, &clock, &publish)?;
        }
        for msg in drain(&cancels, topics::TRAIN_CANCEL.name) {
            let c = jobs.cancel(msg.data.trim());
            if matches!(c, Cancel::Nothing) {
                tracing::warn!(
                    request = msg.data.trim(),
                    "cancel for no queued or running request; ignored"
                );
            }
            report_cancel(c, &jobs, &publish, &mut action, &mut goals)?;
        }
        serve_action(&mut action, &mut goals, &mut jobs, &p, &clock, &publish)?;
        for ev in worker_events(worker.finished(), &events) {
            handle_event(ev, &mut jobs, &publish, &ready_pub, &mut action, &mut goals)?;
        }
        start_next(&mut jobs, &worker, &mut goals, &mut action)?;
        shutdown.sleep(Duration::from_millis(10));
    }
    // Shutdown: stop the running job at its next iteration boundary (it checkpoints), report
    // the queued ones, and publish what the worker still says.
    if let Some(job) = &jobs.running {
        job.cancel.store(true, Ordering::SeqCst);
        tracing::info!(request = %job.request_id, "shutting down: stopping the running job");
    }
    for job in std::mem::take(&mut jobs.queue) {
        let why = "the trainer node shut down before it started";
        let m = progress(&job, TrainState::Cancelled, 0, why);
        goals.report(&mut action, &m.clone().into());
        publish(m)?;
    }
    for ev in worker_events(worker.finish(), &events) {
        handle_event(ev, &mut jobs, &publish, &ready_pub, &mut action, &mut goals)?;
    }
    Ok(())
}

/// The training worker: one job at a time (the node keeps the queue), each run by
/// [`execute`] with its progress sent on `events`; a failure or panic becomes the job's
/// `failed` report.
fn spawn_worker(
    p: &TrainerParams,
    skills_dir: &Path,
    events: mpsc::Sender<Event>,
) -> Result<Worker<Job, Report>, NodeError> {
    let (p, skills_dir) = (p.clone(), skills_dir.to_path_buf());
    let work = move |job: Job| {
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            execute(&job, &p, &skills_dir, &events)
        }));
        match r {
            Ok(Ok(report)) => report,
            Ok(Err(why)) => {
                tracing::error!(request = %job.request_id, "training request failed: {why}");
                progress(&job, TrainState::Failed, 0, why.to_string()).into()
            }
            Err(panic) => {
                let why = panic
                    .downcast_ref::<String>()
                    .cloned()
                    .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                    .unwrap_or_else(|| "unknown panic".into());
                tracing::error!(request = %job.request_id, "training panicked: {why}");
                let m = format!("training panicked: {why}");
                progress(&job, TrainState::Failed, 0, m).into()
            }
        }
    };
    Ok(Worker::spawn("trainer worker", 1, work)?)
}

/// What the worker said, in order: the progress it sent while running, then the final
/// reports of the jobs it `finished` (taken before the progress, which it sent earlier).
fn worker_events(finished: Vec<Report>, events: &mpsc::Receiver<Event>) -> Vec<Event> {
    let mut out: Vec<Event> = events.try_iter().collect();
    out.extend(finished.into_iter().map(Event::Progress));
    out
}

/// Queues a `train_request` (or refuses it with a `failed` report).
fn admit_request(
    msg: TrainRequest,
    jobs: &mut Jobs,
    p: &TrainerParams,
    clock: &wia_runtime::clock::Clock,
    publish: &dyn Fn(TrainProgress) -> Result<(), NodeError>,
) -> Result<(), NodeError> {
    match jobs.admit(msg, p, clock) {
        Ok((job, ahead)) => publish(queued(&job, ahead)),
        Err(Refusal::Duplicate(_)) => Ok(()),
        Err(Refusal::Invalid(job, why)) => {
            tracing::error!(request = %job.request_id, "rejected training request: {why}");
            publish(progress(&job, TrainState::Failed, 0, why.to_string()))
        }
    }
}

/// Hands the next queued job to the worker when none is running.
fn start_next(
    jobs: &mut Jobs,
    worker: &Worker<Job, Report>,
    goals: &mut Goals,
    action: &mut TrainSkillServer,
) -> Result<(), NodeError> {
    if jobs.running.is_some() {
        return Ok(());
    }
    let Some(job) = jobs.queue.pop_front() else {
        return Ok(());
    };
    jobs.last_steps = 0;
    worker
        .submit(job.clone())
        .map_err(|e| NodeError::Worker(format!("the training worker: {e}")))?;
    if let Some(id) = goals.of(&job.request_id) {
        log_action_error(action.execute(&id));
    }
    jobs.running = Some(job);
    Ok(())
}

fn queued(job: &Job, ahead: usize) -> TrainProgress {
    tracing::info!(request = %job.request_id, skill = %job.skill_name, budget = job.budget_steps, ahead, "training request queued");
    progress(job, TrainState::Queued, 0, format!("{ahead} job(s) ahead"))
}

/// The node's one job queue, which the topics and the action share.
#[derive(Default)]
struct Jobs {
    queue: VecDeque<Job>,
    running: Option<Job>,
    /// Every request id ever admitted (requests are idempotent).
    seen: HashSet<String>,
    /// Requests received, for the ids of requests without one.
    counter: u64,
    /// Steps of the running job's latest report.
    last_steps: u64,
}

/// Why a request was not queued.
#[derive(Debug)]
enum Refusal {
    /// Its request id was queued, running or handled before.
    Duplicate(String),
    /// It cannot run, for this reason.
    Invalid(Box<Job>, RequestError),
}

/// What a cancel did.
enum Cancel {
    /// The running job stops at its next iteration boundary (`true` the first time asked).
    Running(bool),
    /// A queued job was removed.
    Queued(Job),
    /// No such job.
    Nothing,
}

impl Jobs {
    /// Queues a request that can run; returns the job and how many are ahead of it.
    fn admit(
        &mut self,
        msg: TrainRequest,
        p: &TrainerParams,
        clock: &wia_runtime::clock::Clock,
    ) -> Result<(Job, usize), Refusal> {
        self.counter += 1;
        let job = accept(msg, p, self.counter, clock);
        if self.seen.contains(&job.request_id) {
            tracing::debug!(request = %job.request_id, "duplicate training request ignored");
            return Err(Refusal::Duplicate(job.request_id));
        }
        if let Err(why) = check_job(&job, p) {
            // For good: the same request would fail again.
            self.seen.insert(job.request_id.clone());
            return Err(Refusal::Invalid(Box::new(job), why));
        }
        // Not remembered: the same request may come again when the queue is shorter.
        if self.queue.len() >= p.max_queued as usize {
            let why = RequestError::QueueFull {
                waiting: self.queue.len(),
                max: p.max_queued,
            };
            return Err(Refusal::Invalid(Box::new(job), why));
        }
        self.seen.insert(job.request_id.clone());
        let ahead = self.queue.len() + usize::from(self.running.is_some());
        self.queue.push_back(job.clone());
        Ok((job, ahead))
    }

    /// Cancels the job `id` (`""` or `"*"`: the running one).
    fn cancel(&mut self, id: &str) -> Cancel {
        if let Some(job) = self
            .running
            .as_ref()
            .filter(|j| id.is_empty() || id == "*" || j.request_id == id)
        {
            return Cancel::Running(!job.cancel.swap(true, Ordering::SeqCst));
        }
        match self.queue.iter().position(|j| j.request_id == id) {
            Some(k) => Cancel::Queued(self.queue.remove(k).expect("index from position")),
            None => Cancel::Nothing,
        }
    }
}

/// Publishes what a cancel did (and ends a queued job's goal).
fn report_cancel(
    c: Cancel,
    jobs: &Jobs,
    publish: &dyn Fn(TrainProgress) -> Result<(), NodeError>,
    action: &mut TrainSkillServer,
    goals: &mut Goals,
) -> Result<(), NodeError> {
    match c {
        Cancel::Running(true) => {
            let job = jobs.running.as_ref().expect("a running job was cancelled");
            tracing::info!(request = %job.request_id, "cancel requested");
            let m = progress(
                job,
                TrainState::Running,
                jobs.last_steps,
                "cancel requested; stopping after this iteration",
            );
            goals.report(action, &m.clone().into());
            publish(m)
        }
        Cancel::Queued(job) => {
            tracing::info!(request = %job.request_id, "queued request cancelled");
            let m = progress(
                &job,
                TrainState::Cancelled,
                0,
                "cancelled before it started",
            );
            goals.report(action, &m.clone().into());
            publish(m)
        }
        Cancel::Running(false) | Cancel::Nothing => Ok(()),
    }
}

/// The action's goals by request id: which jobs answer to a goal.
#[derive(Default)]
struct Goals {
    by_request: std::collections::HashMap<String, UUID>,
}

impl Goals {
    fn of(&self, request_id: &str) -> Option<UUID> {
        self.by_request.get(request_id).copied()
    }

    fn request_of(&self, goal: &UUID) -> Option<String> {
        self.by_request
            .iter()
            .find(|(_, g)| *g == goal)
            .map(|(r, _)| r.clone())
    }

    /// Sends a report of a goal's job as feedback, or as its result when the job is over.
    fn report(&mut self, action: &mut TrainSkillServer, r: &Report) {
        let Some(id) = self.of(&r.progress.request_id) else {
            return;
        };
        if TrainState::is_terminal_word(&r.progress.state) {
            self.by_request.remove(&r.progress.request_id);
            let (end, result) = goal_result(r);
            log_action_error(action.finish(&id, end, result));
        } else {
            log_action_error(action.feedback(&id, goal_feedback(r)));
        }
    }
}

/// An action reply that cannot be sent is the client's loss, not a reason to stop training.
fn log_action_error(r: Result<(), RuntimeError>) {
    if let Err(e) = r {
        tracing::warn!("train_skill action: {e}");
    }
}

/// Answers the action's goal and cancel requests: a goal is a train request (rejected where
/// one would fail at once), a cancel request cancels as `train_cancel` does.
fn serve_action(
    action: &mut TrainSkillServer,
    goals: &mut Goals,
    jobs: &mut Jobs,
    p: &TrainerParams,
    clock: &wia_runtime::clock::Clock,
    publish: &dyn Fn(TrainProgress) -> Result<(), NodeError>,
) -> Result<(), NodeError> {
    loop {
        let request = match action.next_request() {
            Ok(Some(r)) => r,
            Ok(None) => return Ok(()),
            Err(e) => {
                tracing::error!("train_skill action: {e}");
                return Ok(());
            }
        };
        match request {
            ActionRequest::Goal(goal) => {
                let request = goal_request(&goal.goal, &goal.id);
                match jobs.admit(request, p, clock) {
                    Ok((job, ahead)) => {
                        tracing::info!(request = %job.request_id, goal = %goal.id.hex(), "goal accepted");
                        match action.accept(goal) {
                            Ok(id) => {
                                goals.by_request.insert(job.request_id.clone(), id);
                            }
                            Err(e) => tracing::warn!("train_skill action: {e}"),
                        }
                        let m = queued(&job, ahead);
                        goals.report(action, &m.clone().into());
                        publish(m)?;
                    }
                    Err(Refusal::Duplicate(id)) => {
                        tracing::warn!(request = %id, "goal rejected: request id {id} was queued, running or handled before");
                        log_action_error(action.reject(goal));
                    }
                    Err(Refusal::Invalid(job, why)) => {
                        tracing::error!(request = %job.request_id, "goal rejected: {why}");
                        log_action_error(action.reject(goal));
                        publish(progress(&job, TrainState::Failed, 0, why.to_string()))?;
                    }
                }
            }
            ActionRequest::Cancel(c) => {
                let (mut canceling, mut done) = (Vec::new(), Vec::new());
                for id in &c.goals {
                    let Some(request_id) = goals.request_of(id) else {
                        continue;
                    };
                    match jobs.cancel(&request_id) {
                        Cancel::Nothing => {}
                        d => {
                            canceling.push(*id);
                            done.push(d);
                        }
                    }
                }
                // The reply first: a queued job's goal ends (canceled) at once, and a client
                // expects the reply to name it as canceling before its result.
                log_action_error(action.answer_cancel(c, &canceling));
                for d in done {
                    report_cancel(d, jobs, publish, action, goals)?;
                }
            }
        }
    }
}

fn handle_event(
    ev: Event,
    jobs: &mut Jobs,
    publish: &dyn Fn(TrainProgress) -> Result<(), NodeError>,
    ready_pub: &Publisher<SkillReady>,
    action: &mut TrainSkillServer,
    goals: &mut Goals,
) -> Result<(), NodeError> {
    match ev {
        Event::Ready(r) => {
            tracing::info!(request = %r.request_id, skill = %r.skill_name, checkpoint = %r.checkpoint, fall_rate = r.fall_rate, tracking_error_m = r.tracking_error_m, "skill ready");
            ready_pub
                .publish(r)
                .map_err(|e| NodeError::Publish(topics::SKILL_READY.name, format!("{e:?}")))?;
        }
        Event::Progress(r) => {
            let m = &r.progress;
            jobs.last_steps = m.steps;
            if TrainState::is_terminal_word(&m.state)
                && jobs
                    .running
                    .as_ref()
                    .is_some_and(|j| j.request_id == m.request_id)
            {
                tracing::info!(request = %m.request_id, state = %m.state, steps = m.steps, "{}", m.message);
                jobs.running = None;
            }
            goals.report(action, &r);
            publish(r.progress)?;
        }
    }
    Ok(())
}

/// Normalises a request into a job: request id (`request_<counter>` when empty), skill name
/// (the prompt's slug when empty), budget (the default when 0).
fn accept(
    msg: TrainRequest,
    p: &TrainerParams,
    counter: u64,
    clock: &wia_runtime::clock::Clock,
) -> Job {
    let request_id = if msg.request_id.trim().is_empty() {
        format!("request_{counter}")
    } else {
        msg.request_id.trim().to_string()
    };
    let prompt = msg.prompt.trim().to_string();
    let skill_name = match msg.skill_name.trim() {
        "" if !prompt.is_empty() => robot_model::reference::slug(&prompt),
        s => s.to_string(),
    };
    Job {
        request_id,
        skill_name,
        prompt,
        reference_path: msg.reference_path.trim().to_string(),
        init_checkpoint: msg.init_checkpoint.trim().to_string(),
        budget_steps: if msg.budget_steps == 0 {
            p.default_budget_steps as u64
        } else {
            msg.budget_steps
        },
        cancel: Arc::new(AtomicBool::new(false)),
        clock: clock.clone(),
    }
}

/// Why a job cannot run, if it cannot: a bad skill name, no reference to train on, or a given
/// reference file that does not exist. (What only training finds out, such as a corrupt
/// file, fails the job later.)
fn check_job(job: &Job, p: &TrainerParams) -> Result<(), RequestError> {
    check_skill_name(&job.skill_name)?;
    if job.budget_steps > p.max_budget_steps as u64 {
        return Err(RequestError::OverBudget {
            asked: job.budget_steps,
            max: p.max_budget_steps,
        });
    }
    if job.reference_path.is_empty() && job.prompt.is_empty() {
        return Err(RequestError::NoReference);
    }
    if !job.reference_path.is_empty() && !Path::new(&job.reference_path).is_file() {
        return Err(RequestError::MissingReference(job.reference_path.clone()));
    }
    let roots = p.path_roots();
    let roots: Vec<&Path> = roots.iter().map(PathBuf::as_path).collect();
    let confined = |field: &'static str, path: &str| {
        skill_catalogue::confine(Path::new(path), &roots)
            .map(drop)
            .map_err(|source| RequestError::Outside { field, source })
    };
    if !job.reference_path.is_empty() {
        confined("reference_path", &job.reference_path)?;
    }
    // A bare skill name is looked up in the skills directory; an existing path is confined.
    if !job.init_checkpoint.is_empty() && Path::new(&job.init_checkpoint).exists() {
        confined("init_checkpoint", &job.init_checkpoint)?;
    }
    Ok(())
}

/// The train request a goal asks for; a goal without a request id is named after its goal id.
fn goal_request(goal: &TrainSkillGoal, id: &UUID) -> TrainRequest {
    let request_id = match goal.request_id.trim() {
        "" => format!("goal_{}", id.hex()),
        given => given.to_string(),
    };
    TrainRequest {
        header: std_msgs::Header::default(),
        request_id,
        skill_name: goal.skill_name.clone(),
        prompt: goal.prompt.clone(),
        reference_path: goal.reference_path.clone(),
        init_checkpoint: goal.init_checkpoint.clone(),
        budget_steps: goal.budget_steps,
    }
}

/// A goal's feedback: its job's progress message with the iteration's number and speed.
fn goal_feedback(r: &Report) -> TrainSkillFeedback {
    let m = &r.progress;
    TrainSkillFeedback {
        request_id: m.request_id.clone(),
        state: m.state.clone(),
        iteration: r.iteration,
        steps: m.steps,
        budget_steps: m.budget_steps,
        mean_reward: m.mean_reward,
        fall_fraction: m.fall_fraction,
        steps_per_s: r.steps_per_s,
        message: m.message.clone(),
    }
}

/// A goal's end and result from its job's terminal report: done → succeeded, cancelled →
/// canceled, failed → aborted.
fn goal_result(r: &Report) -> (GoalEnd, TrainSkillResult) {
    let m = &r.progress;
    let end = match TrainState::from_wire(&m.state) {
        Some(TrainState::Done) => GoalEnd::Succeeded,
        Some(TrainState::Cancelled) => GoalEnd::Canceled,
        _ => GoalEnd::Aborted,
    };
    let result = TrainSkillResult {
        request_id: m.request_id.clone(),
        skill_name: m.skill_name.clone(),
        state: m.state.clone(),
        checkpoint: r.checkpoint.clone(),
        steps: m.steps,
        budget_steps: m.budget_steps,
        mean_reward: m.mean_reward,
        fall_fraction: m.fall_fraction,
        tracking_error_m: m.tracking_error_m,
        message: m.message.clone(),
    };
    (end, result)
}

fn absolute(p: &Path) -> PathBuf {
    std::fs::canonicalize(p)
        .or_else(|_| std::path::absolute(p))
        .unwrap_or_else(|_| p.to_path_buf())
}

/// Why a training job failed (its `failed` report carries the message).
#[derive(Debug, thiserror::Error)]
pub enum JobError {
    /// The request names something that is not there or not allowed.
    #[error(transparent)]
    Request(#[from] RequestError),
    /// An input file the request names cannot be used.
    #[error("{what}: {source}")]
    Input {
        /// The input, e.g. `reference motion /path`.
        what: String,
        /// Why.
        #[source]
        source: crate::TrainError,
    },
    /// Training failed.
    #[error(transparent)]
    Train(#[from] crate::TrainError),
    /// The simulation could not be built.
    #[error(transparent)]
    Sim(#[from] digit_sim::SimError),
    /// Training finished but its evaluation failed.
    #[error("trained to {checkpoint} but evaluation failed: {source}")]
    Evaluation {
        /// The trained checkpoint.
        checkpoint: String,
        /// Why the evaluation failed.
        #[source]
        source: crate::TrainError,
    },
}

/// Runs one job on the worker thread: resolves its inputs, trains with progress and cancel,
/// evaluates and announces the skill. Returns the final (terminal) progress message.
fn execute(
    job: &Job,
    p: &TrainerParams,
    skills_dir: &Path,
    tx: &mpsc::Sender<Event>,
) -> Result<Report, JobError> {
    let send = |e: Event| {
        let _ = tx.send(e);
    };
    let ref_path = resolve_reference(job, p)?;
    let init = resolve_init(job, skills_dir)?;
    let run_dir = skills_dir.join(&job.skill_name);
    let (mut t, start_msg) = start_trainer(job, p, &ref_path, init.as_deref(), &run_dir)?;
    let reports = Reports {
        job,
        budget: t.cfg.total_steps,
        weights: (t.cfg.imitation.style_weight, t.cfg.imitation.task_weight),
    };
    tracing::info!(request = %job.request_id, run_dir = %run_dir.display(), budget = reports.budget, "{start_msg}");
    send(Event::Progress(
        reports
            .message(TrainState::Running, t.steps(), start_msg)
            .into(),
    ));
    if job.cancel.load(Ordering::SeqCst) {
        let m = "cancelled before the first iteration";
        return Ok(reports.message(TrainState::Cancelled, t.steps(), m).into());
    }
    let mut hook = |m: &IterationMetrics| {
        send(Event::Progress(reports.iteration(m)));
        if job.cancel.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let outcome = t.train_with(true, &mut hook)?;
    let checkpoint = absolute(&outcome.checkpoint);
    let last = t.manifest.history.last().cloned().unwrap_or_default();
    let steps = t.steps();
    drop(t);
    if outcome.stopped {
        return Ok(reports.cancelled(steps, &checkpoint, &last));
    }
    let eval = evaluate_trained(&checkpoint, &ref_path, p)?;
    send(Event::Ready(skill_ready(job, &checkpoint, steps, &eval)));
    Ok(reports.done(steps, &checkpoint, &last, &eval))
}

/// The job's reference motion: the one it names, or the retarget node's for its prompt.
fn resolve_reference(job: &Job, p: &TrainerParams) -> Result<PathBuf, JobError> {
    let ref_path = if job.reference_path.is_empty() {
        find_reference(Path::new(&p.reference_dir), &job.prompt)?
    } else {
        PathBuf::from(&job.reference_path)
    };
    if !ref_path.is_file() {
        return Err(RequestError::MissingReference(ref_path.display().to_string()).into());
    }
    Ok(absolute(&ref_path))
}

/// The job's warm-start checkpoint (a path, or a skill of the library), checked loadable.
fn resolve_init(job: &Job, skills_dir: &Path) -> Result<Option<PathBuf>, JobError> {
    if job.init_checkpoint.is_empty() {
        return Ok(None);
    }
    let given = PathBuf::from(&job.init_checkpoint);
    let by_name = skills_dir.join(&job.init_checkpoint);
    let found = if given.exists() {
        given
    } else if check_skill_name(&job.init_checkpoint).is_ok() && by_name.exists() {
        by_name
    } else {
        return Err(RequestError::MissingInit {
            name: job.init_checkpoint.clone(),
            skills_dir: skills_dir.display().to_string(),
        }
        .into());
    };
    crate::checkpoint::load(&found).map_err(|source| JobError::Input {
        what: format!("init checkpoint {}", found.display()),
        source,
    })?;
    Ok(Some(absolute(&found)))
}

/// A trainer for the job in `run_dir` (resumed when it holds a run) and the line that says
/// how it starts.
fn start_trainer(
    job: &Job,
    p: &TrainerParams,
    ref_path: &Path,
    init: Option<&Path>,
    run_dir: &Path,
) -> Result<(Trainer, String), JobError> {
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )?;
    let reference = PreparedReference::load(ref_path, &shared.model, &shared.motors.state_index)
        .map_err(|source| JobError::Input {
            what: format!("reference motion {}", ref_path.display()),
            source,
        })?;
    drop(shared);
    let resuming = crate::checkpoint::resolve(run_dir).is_ok();
    let mut t = Trainer::new(
        p.train_config(job.budget_steps),
        reference,
        &ref_path.display().to_string(),
        run_dir,
        init,
        &job.skill_name,
    )?;
    if !job.prompt.is_empty() {
        t.manifest.prompt = Some(job.prompt.clone());
    }
    // The request's budget is the run's total, also when resuming (`Trainer::new` keeps the
    // larger of the two, as `wia train` wants).
    t.cfg.total_steps = job.budget_steps;
    t.manifest.config.total_steps = job.budget_steps;
    let start_msg = match (resuming, init) {
        (true, _) => format!("resuming {} at {} steps", run_dir.display(), t.steps()),
        (false, Some(i)) => format!("warm start from {}", i.display()),
        (false, None) => "training from scratch".to_string(),
    };
    Ok((t, start_msg))
}

/// Evaluates a trained checkpoint with the node's evaluation settings and stores the result
/// in its manifest.
fn evaluate_trained(
    checkpoint: &Path,
    ref_path: &Path,
    p: &TrainerParams,
) -> Result<crate::eval::EvalResult, JobError> {
    let opts = crate::eval::EvalOptions {
        episodes: p.eval_episodes as usize,
        seconds: p.eval_seconds,
        threads: p.threads as usize,
        seed: p.seed as u64,
        ..Default::default()
    };
    let eval = crate::eval::evaluate_with(checkpoint, Some(ref_path), &opts).map_err(|source| {
        JobError::Evaluation {
            checkpoint: checkpoint.display().to_string(),
            source,
        }
    })?;
    if let Err(e) = crate::eval::save_in_manifest(checkpoint, &eval) {
        tracing::warn!("could not store the evaluation in the manifest: {e}");
    }
    Ok(eval)
}

/// The `skill_ready` announcement of a trained and evaluated job.
fn skill_ready(
    job: &Job,
    checkpoint: &Path,
    steps: u64,
    eval: &crate::eval::EvalResult,
) -> SkillReady {
    let prompt = crate::checkpoint::load(checkpoint)
        .ok()
        .and_then(|l| l.manifest.prompt)
        .unwrap_or_else(|| job.prompt.clone());
    SkillReady {
        header: header(job),
        request_id: job.request_id.clone(),
        skill_name: job.skill_name.clone(),
        prompt,
        checkpoint: checkpoint.display().to_string(),
        steps,
        fall_rate: eval.fall_rate,
        tracking_error_m: eval.tracking_error_m,
    }
}

/// The progress reports of one running job: its budget and reward weights fill every one.
struct Reports<'a> {
    job: &'a Job,
    budget: u64,
    /// Style and task reward weights (the mean reward is their weighted sum).
    weights: (f64, f64),
}

impl Reports<'_> {
    /// A progress message of this job with its budget.
    fn message(&self, state: TrainState, steps: u64, text: impl Into<String>) -> TrainProgress {
        let mut m = progress(self.job, state, steps, text);
        m.budget_steps = self.budget;
        m
    }

    /// The message's mean reward and fall fraction from an iteration's metrics.
    fn with_metrics(&self, mut m: TrainProgress, it: &IterationMetrics) -> TrainProgress {
        m.mean_reward = self.weights.0 * it.style_reward + self.weights.1 * it.task_reward;
        if it.episodes > 0 {
            m.fall_fraction = it.fall_frac;
        }
        m
    }

    /// The report of one finished iteration.
    fn iteration(&self, m: &IterationMetrics) -> Report {
        let episodes = if m.episodes == 0 {
            "no episode ended".to_string()
        } else {
            format!(
                "{} episodes ended (mean {:.2} s, {:.0} % fell)",
                m.episodes,
                m.mean_episode_len_s,
                100.0 * m.fall_frac
            )
        };
        let text = format!(
            "iteration {}: {episodes}, style {:.3}, task {:.3}, {:.0} steps/s",
            m.iteration, m.style_reward, m.task_reward, m.collect_steps_per_s
        );
        let msg = self.with_metrics(self.message(TrainState::Running, m.steps, text), m);
        Report {
            progress: msg,
            iteration: u32::try_from(m.iteration).unwrap_or(u32::MAX),
            steps_per_s: m.collect_steps_per_s,
            checkpoint: String::new(),
        }
    }

    /// The final report of a job cancelled while training.
    fn cancelled(&self, steps: u64, checkpoint: &Path, last: &IterationMetrics) -> Report {
        let text = format!(
            "cancelled at {steps} steps; checkpoint {} (a request with skill_name '{}' resumes it)",
            checkpoint.display(),
            self.job.skill_name
        );
        let m = self.with_metrics(self.message(TrainState::Cancelled, steps, text), last);
        Report {
            checkpoint: checkpoint.display().to_string(),
            ..m.into()
        }
    }

    /// The final report of a trained and evaluated job.
    fn done(
        &self,
        steps: u64,
        checkpoint: &Path,
        last: &IterationMetrics,
        eval: &crate::eval::EvalResult,
    ) -> Report {
        let text = format!(
            "checkpoint {}; evaluation: fall rate {:.2}, right-hand error {:.3} m ({} episodes of {} s)",
            checkpoint.display(),
            eval.fall_rate,
            eval.tracking_error_m,
            eval.episodes,
            eval.seconds
        );
        let mut m = self.message(TrainState::Done, steps, text);
        m.mean_reward = self.weights.0 * last.style_reward + self.weights.1 * last.task_reward;
        m.tracking_error_m = eval.tracking_error_m;
        m.fall_fraction = eval.fall_rate;
        Report {
            checkpoint: checkpoint.display().to_string(),
            ..m.into()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use wia_runtime::clock::Clock;

    /// The directory the tests' reference files live in (the only root they allow).
    fn test_root() -> PathBuf {
        let d = std::env::temp_dir().join(format!("wia-trainer-node-tests-{}", std::process::id()));
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn params() -> TrainerParams {
        TrainerParams {
            max_queued: 2,
            // The tests' references are temporary files in one directory.
            path_roots: vec![test_root().display().to_string()],
            ..TrainerParams::default()
        }
    }

    fn request(id: &str, skill: &str, reference: &str) -> TrainRequest {
        TrainRequest {
            request_id: id.into(),
            skill_name: skill.into(),
            reference_path: reference.into(),
            budget_steps: 128,
            ..TrainRequest::default()
        }
    }

    fn refusal(r: Result<(Job, usize), Refusal>) -> String {
        match r {
            Err(Refusal::Invalid(_, why)) => why.to_string(),
            other => panic!("not refused as invalid: {other:?}"),
        }
    }

    #[test]
    fn a_goal_becomes_the_job_a_train_request_would() {
        let id = UUID { uuid: [0xab; 16] };
        let goal = TrainSkillGoal {
            prompt: "  Wave to a friend ".into(),
            ..TrainSkillGoal::default()
        };
        let job = accept(goal_request(&goal, &id), &params(), 7, &Clock::wall());
        assert_eq!(job.request_id, format!("goal_{}", "ab".repeat(16)));
        assert_eq!(job.skill_name, "wave_to_a_friend");
        assert_eq!(job.prompt, "Wave to a friend");
        assert_eq!(job.budget_steps, 400_000, "budget 0 is the default");
        let named = TrainSkillGoal {
            request_id: "r1".into(),
            skill_name: "wave_again".into(),
            reference_path: " refs/wave.ref.json ".into(),
            init_checkpoint: "wave_to_a_friend".into(),
            budget_steps: 64,
            ..TrainSkillGoal::default()
        };
        let job = accept(goal_request(&named, &id), &params(), 8, &Clock::wall());
        assert_eq!(
            (
                job.request_id.as_str(),
                job.skill_name.as_str(),
                job.reference_path.as_str(),
                job.init_checkpoint.as_str(),
                job.budget_steps
            ),
            (
                "r1",
                "wave_again",
                "refs/wave.ref.json",
                "wave_to_a_friend",
                64
            )
        );
    }

    #[test]
    fn requests_that_cannot_run_are_refused_with_the_reason() {
        let reference = tempfile::NamedTempFile::new_in(test_root()).unwrap();
        let good = reference.path().to_str().unwrap();
        let (p, clock) = (params(), Clock::wall());
        let mut jobs = Jobs::default();
        let (job, ahead) = jobs.admit(request("a", "a", good), &p, &clock).unwrap();
        assert_eq!((job.request_id.as_str(), ahead), ("a", 0));
        assert!(matches!(
            jobs.admit(request("a", "a", good), &p, &clock),
            Err(Refusal::Duplicate(id)) if id == "a"
        ));
        let why = refusal(jobs.admit(request("b", "../evil", good), &p, &clock));
        assert!(why.contains("'../evil'") && why.contains(".."), "{why}");
        let why = refusal(jobs.admit(request("c", "c", "/no/such.ref.json"), &p, &clock));
        assert!(
            why.contains("/no/such.ref.json") && why.contains("does not exist"),
            "{why}"
        );
        let why = refusal(jobs.admit(request("d", "d", ""), &p, &clock));
        assert!(why.contains("neither reference_path nor prompt"), "{why}");
        // An existing file and directory outside every root are refused by field name.
        let elsewhere = tempfile::tempdir().unwrap();
        let outside = elsewhere.path().join("walk.ref.json");
        std::fs::write(&outside, "{}").unwrap();
        let outside = outside.to_str().unwrap();
        let why = refusal(jobs.admit(request("h", "h", outside), &p, &clock));
        assert!(
            why.starts_with("reference_path: ") && why.contains("outside the allowed"),
            "{why}"
        );
        let init_outside = TrainRequest {
            init_checkpoint: elsewhere.path().display().to_string(),
            ..request("i", "i", good)
        };
        let why = refusal(jobs.admit(init_outside, &p, &clock));
        assert!(why.starts_with("init_checkpoint: "), "{why}");
        let huge = TrainRequest {
            budget_steps: p.max_budget_steps as u64 + 1,
            ..request("g", "g", good)
        };
        let why = refusal(jobs.admit(huge, &p, &clock));
        assert!(why.contains("above the node's max_budget_steps"), "{why}");
        // A refused bad request stays refused (a duplicate)…
        assert!(matches!(
            jobs.admit(request("b", "../evil", good), &p, &clock),
            Err(Refusal::Duplicate(_))
        ));
        // …a request refused for a full queue may come again.
        jobs.admit(request("e", "e", good), &p, &clock).unwrap();
        let why = refusal(jobs.admit(request("f", "f", good), &p, &clock));
        assert!(
            why.contains("queue is full") && why.contains("max_queued 2"),
            "{why}"
        );
        jobs.queue.pop_front();
        let (_, ahead) = jobs.admit(request("f", "f", good), &p, &clock).unwrap();
        assert_eq!(ahead, 1);
    }

    #[test]
    fn cancel_removes_a_queued_job_and_stops_the_running_one_once() {
        let reference = tempfile::NamedTempFile::new_in(test_root()).unwrap();
        let good = reference.path().to_str().unwrap();
        let (p, clock) = (params(), Clock::wall());
        let mut jobs = Jobs::default();
        jobs.admit(request("run", "run", good), &p, &clock).unwrap();
        jobs.admit(request("wait", "wait", good), &p, &clock)
            .unwrap();
        jobs.running = jobs.queue.pop_front();
        assert!(matches!(jobs.cancel("wait"), Cancel::Queued(j) if j.request_id == "wait"));
        assert!(jobs.queue.is_empty());
        assert!(matches!(jobs.cancel("nope"), Cancel::Nothing));
        assert!(matches!(jobs.cancel("run"), Cancel::Running(true)));
        assert!(
            matches!(jobs.cancel("*"), Cancel::Running(false)),
            "asked once"
        );
        assert!(jobs.running.as_ref().unwrap().cancel.load(Ordering::SeqCst));
    }

    #[test]
    fn a_goal_ends_as_its_job_did_and_its_feedback_is_the_progress() {
        let job = accept(request("r", "s", ""), &params(), 1, &Clock::wall());
        for (s, end) in [
            (TrainState::Done, GoalEnd::Succeeded),
            (TrainState::Cancelled, GoalEnd::Canceled),
            (TrainState::Failed, GoalEnd::Aborted),
        ] {
            let mut m = progress(&job, s, 256, format!("{} message", s.as_str()));
            m.fall_fraction = 0.25;
            let r = Report {
                checkpoint: "/skills/s".into(),
                ..m.into()
            };
            let (e, result) = goal_result(&r);
            assert_eq!(e, end, "{s}");
            assert_eq!(result.state, s.as_str());
            assert_eq!(result.checkpoint, "/skills/s");
            assert_eq!((result.steps, result.budget_steps), (256, 128));
            assert_eq!(result.fall_fraction, 0.25);
            assert_eq!(result.message, format!("{} message", s.as_str()));
        }
        let r = Report {
            progress: progress(&job, TrainState::Running, 128, "iteration 1: …"),
            iteration: 1,
            steps_per_s: 3000.0,
            checkpoint: String::new(),
        };
        let f = goal_feedback(&r);
        assert_eq!((f.iteration, f.steps, f.budget_steps), (1, 128, 128));
        assert_eq!((f.state.as_str(), f.steps_per_s), ("running", 3000.0));
        assert_eq!(f.request_id, "r");
    }
}
