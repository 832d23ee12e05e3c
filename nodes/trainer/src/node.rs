//! The `trainer` ROS 2 node (feature `node`): trains skills on request.
//!
//! Subscribes `train_request` (wia_msgs/TrainRequest, reliable) and `train_cancel`
//! (std_msgs/String: a request id, or `""` / `"*"` for the running job); publishes
//! `train_progress` (wia_msgs/TrainProgress, reliable: one per state change and one per PPO
//! iteration) and `skill_ready` (wia_msgs/SkillReady, reliable + transient local).
//!
//! One job runs at a time, on a worker thread; further requests wait in a FIFO queue (each
//! gets a `queued` progress message). A job's run directory is `skills_dir/<skill_name>`: a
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
use msgs::wia_msgs::{SkillReady, TrainProgress, TrainRequest};
use serde::{Deserialize, Serialize};
use wia_runtime::node::Publisher;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, RuntimeError, params::Parameters, topics};

use crate::reference::PreparedReference;
use crate::runner::{IterationMetrics, TrainConfig, Trainer};

/// Request topic.
pub const REQUEST_TOPIC: &str = topics::TRAIN_REQUEST.name;
/// Cancel topic.
pub const CANCEL_TOPIC: &str = topics::TRAIN_CANCEL.name;
/// Progress topic.
pub const PROGRESS_TOPIC: &str = topics::TRAIN_PROGRESS.name;
/// Skill-ready topic.
pub const READY_TOPIC: &str = topics::SKILL_READY.name;

/// Progress states (`TrainProgress::state`).
pub mod state {
    /// Accepted, waiting for the worker.
    pub const QUEUED: &str = "queued";
    /// Training (one message per iteration).
    pub const RUNNING: &str = "running";
    /// Trained, evaluated, announced on `skill_ready`.
    pub const DONE: &str = "done";
    /// Stopped by `train_cancel` (or shutdown); a checkpoint was written if training had begun.
    pub const CANCELLED: &str = "cancelled";
    /// Could not run or failed while running; `message` says why.
    pub const FAILED: &str = "failed";

    /// Whether a job in this state is over.
    pub fn is_terminal(s: &str) -> bool {
        matches!(s, DONE | CANCELLED | FAILED)
    }
}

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
}

impl Default for TrainerParams {
    fn default() -> Self {
        TrainerParams {
            skills_dir: String::new(),
            reference_dir: "references".into(),
            default_budget_steps: 400_000,
            envs: 32,
            threads: 2,
            eval_episodes: 4,
            eval_seconds: 5.0,
            seed: 1,
        }
    }
}

impl Parameters for TrainerParams {
    fn validate(&self) -> Result<(), String> {
        if self.default_budget_steps < 1 {
            return Err(format!(
                "default_budget_steps must be ≥ 1, got {}",
                self.default_budget_steps
            ));
        }
        if !(1..=4096).contains(&self.envs) {
            return Err(format!("envs must be 1..=4096, got {}", self.envs));
        }
        if !(1..=256).contains(&self.threads) {
            return Err(format!("threads must be 1..=256, got {}", self.threads));
        }
        if !(1..=1024).contains(&self.eval_episodes) {
            return Err(format!(
                "eval_episodes must be 1..=1024, got {}",
                self.eval_episodes
            ));
        }
        if !(self.eval_seconds.is_finite() && self.eval_seconds > 0.0 && self.eval_seconds <= 600.0)
        {
            return Err(format!(
                "eval_seconds must be in (0, 600], got {}",
                self.eval_seconds
            ));
        }
        if self.seed < 0 {
            return Err(format!("seed must be ≥ 0, got {}", self.seed));
        }
        Ok(())
    }
}

impl TrainerParams {
    /// The skills directory these parameters select: `skills_dir` (a leading `~/` is the
    /// home directory), or `$WIA_LOCAL_SKILLS`, or `~/.local/share/wia/skills`.
    pub fn skills_root(&self) -> PathBuf {
        let home = || {
            std::env::var_os("HOME")
                .map(PathBuf::from)
                .unwrap_or_default()
        };
        if !self.skills_dir.is_empty() {
            return match self.skills_dir.strip_prefix("~/") {
                Some(rest) => home().join(rest),
                None => PathBuf::from(&self.skills_dir),
            };
        }
        std::env::var_os("WIA_LOCAL_SKILLS")
            .map(PathBuf::from)
            .unwrap_or_else(|| home().join(".local/share/wia/skills"))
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

/// Checks a skill name: it becomes a directory under `skills_dir`, so it must be one
/// non-empty path component (no `/`, `\`, `..`, leading `.` or control characters).
pub fn check_skill_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("empty skill name".into());
    }
    if name.contains('/') || name.contains('\\') || name.contains("..") {
        return Err(format!(
            "skill name '{name}' must not contain '/', '\\' or '..'"
        ));
    }
    if name.starts_with('.') || name.chars().any(char::is_control) {
        return Err(format!(
            "skill name '{name}' must not start with '.' or contain control characters"
        ));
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
pub fn find_reference(dir: &Path, prompt: &str) -> Result<PathBuf, String> {
    if prompt.trim().is_empty() {
        return Err("the request has neither reference_path nor prompt".into());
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
    best.map(|(_, p)| p).ok_or_else(|| {
        format!(
            "no reference motion for prompt '{prompt}': {} does not exist and no *.ref.json in {} has that prompt (run the retarget node on it, or give reference_path)",
            by_slug.display(),
            dir.display()
        )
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
    Progress(TrainProgress),
    Ready(SkillReady),
}

fn header(job: &Job) -> std_msgs::Header {
    job.clock.header("")
}

fn progress(job: &Job, state: &str, steps: u64, message: impl Into<String>) -> TrainProgress {
    TrainProgress {
        header: header(job),
        request_id: job.request_id.clone(),
        skill_name: job.skill_name.clone(),
        state: state.into(),
        steps,
        budget_steps: job.budget_steps,
        mean_reward: f64::NAN,
        tracking_error_m: f64::NAN,
        fall_fraction: f64::NAN,
        message: message.into(),
    }
}

/// Runs the node until `shutdown` is requested; the running job is then stopped at its next
/// iteration boundary with a checkpoint, and queued jobs are reported cancelled.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p) = Node::with_parameters::<TrainerParams>("trainer", args)?;
    let skills_dir = p.skills_root();
    let requests = node.subscribe_to(&topics::TRAIN_REQUEST)?;
    let cancels = node.subscribe_to(&topics::TRAIN_CANCEL)?;
    let progress_pub = node.publish_on(&topics::TRAIN_PROGRESS)?;
    let ready_pub = node.publish_on(&topics::SKILL_READY)?;
    let clock = node.clock();

    let (job_tx, job_rx) = mpsc::channel::<Job>();
    let (ev_tx, ev_rx) = mpsc::channel::<Event>();
    let worker_params = p.clone();
    let worker_dir = skills_dir.clone();
    let worker = std::thread::Builder::new()
        .name("trainer worker".into())
        .spawn(move || {
            for job in job_rx {
                let tx = ev_tx.clone();
                let j = job.clone();
                let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                    execute(&j, &worker_params, &worker_dir, &tx)
                }));
                let last = match r {
                    Ok(Ok(p)) => p,
                    Ok(Err(why)) => {
                        tracing::error!(request = %job.request_id, "training request failed: {why}");
                        progress(&job, state::FAILED, 0, why)
                    }
                    Err(panic) => {
                        let why = panic
                            .downcast_ref::<String>()
                            .cloned()
                            .or_else(|| panic.downcast_ref::<&str>().map(|s| s.to_string()))
                            .unwrap_or_else(|| "unknown panic".into());
                        tracing::error!(request = %job.request_id, "training panicked: {why}");
                        progress(&job, state::FAILED, 0, format!("training panicked: {why}"))
                    }
                };
                if ev_tx.send(Event::Progress(last)).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| NodeError::Worker(e.to_string()))?;
    tracing::info!(
        node = node.fully_qualified_name(),
        skills_dir = %skills_dir.display(),
        reference_dir = %p.reference_dir,
        "trainer ready"
    );

    let publish = |m: TrainProgress| {
        tracing::debug!(request = %m.request_id, state = %m.state, steps = m.steps, "{}", m.message);
        progress_pub
            .publish(m)
            .map_err(|e| NodeError::Publish(PROGRESS_TOPIC, format!("{e:?}")))
    };
    let mut queue: VecDeque<Job> = VecDeque::new();
    let mut running: Option<Job> = None;
    let mut seen: HashSet<String> = HashSet::new();
    let mut counter = 0u64;
    let mut last_steps = 0u64;
    while !shutdown.is_requested() {
        loop {
            match requests.take() {
                Ok(Some((msg, _))) => {
                    counter += 1;
                    let Some(job) = accept(msg, &p, counter, &mut seen, &clock) else {
                        continue;
                    };
                    if let Err(why) = check_skill_name(&job.skill_name) {
                        tracing::error!(request = %job.request_id, "rejected training request: {why}");
                        publish(progress(&job, state::FAILED, 0, why))?;
                        continue;
                    }
                    let ahead = queue.len() + usize::from(running.is_some());
                    tracing::info!(request = %job.request_id, skill = %job.skill_name, budget = job.budget_steps, ahead, "training request queued");
                    publish(progress(
                        &job,
                        state::QUEUED,
                        0,
                        format!("{ahead} job(s) ahead"),
                    ))?;
                    queue.push_back(job);
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::error!("cannot read a /{REQUEST_TOPIC} sample: {e:?}");
                    break;
                }
            }
        }
        loop {
            match cancels.take() {
                Ok(Some((msg, _))) => {
                    let id = msg.data.trim();
                    if let Some(job) = running
                        .as_ref()
                        .filter(|j| id.is_empty() || id == "*" || j.request_id == id)
                    {
                        if !job.cancel.swap(true, Ordering::SeqCst) {
                            tracing::info!(request = %job.request_id, "cancel requested");
                            publish(progress(
                                job,
                                state::RUNNING,
                                last_steps,
                                "cancel requested; stopping after this iteration",
                            ))?;
                        }
                    } else if let Some(k) = queue.iter().position(|j| j.request_id == id) {
                        let job = queue.remove(k).expect("index from position");
                        tracing::info!(request = %job.request_id, "queued request cancelled");
                        publish(progress(
                            &job,
                            state::CANCELLED,
                            0,
                            "cancelled before it started",
                        ))?;
                    } else {
                        tracing::warn!(
                            request = id,
                            "cancel for no queued or running request; ignored"
                        );
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    tracing::error!("cannot read a /{CANCEL_TOPIC} sample: {e:?}");
                    break;
                }
            }
        }
        while let Ok(ev) = ev_rx.try_recv() {
            handle_event(ev, &mut running, &publish, &ready_pub, &mut last_steps)?;
        }
        if running.is_none()
            && let Some(job) = queue.pop_front()
        {
            last_steps = 0;
            if job_tx.send(job.clone()).is_err() {
                return Err(NodeError::Worker("the training worker stopped".into()));
            }
            running = Some(job);
        }
        shutdown.sleep(Duration::from_millis(10));
    }
    // Shutdown: stop the running job at its next iteration boundary (it checkpoints), report
    // the queued ones, and publish what the worker still says.
    if let Some(job) = &running {
        job.cancel.store(true, Ordering::SeqCst);
        tracing::info!(request = %job.request_id, "shutting down: stopping the running job");
    }
    for job in queue.drain(..) {
        publish(progress(
            &job,
            state::CANCELLED,
            0,
            "the trainer node shut down before it started",
        ))?;
    }
    drop(job_tx);
    while running.is_some() {
        match ev_rx.recv() {
            Ok(ev) => handle_event(ev, &mut running, &publish, &ready_pub, &mut last_steps)?,
            Err(_) => break,
        }
    }
    let _ = worker.join();
    Ok(())
}

fn handle_event(
    ev: Event,
    running: &mut Option<Job>,
    publish: &dyn Fn(TrainProgress) -> Result<(), NodeError>,
    ready_pub: &Publisher<SkillReady>,
    last_steps: &mut u64,
) -> Result<(), NodeError> {
    match ev {
        Event::Ready(r) => {
            tracing::info!(request = %r.request_id, skill = %r.skill_name, checkpoint = %r.checkpoint, fall_rate = r.fall_rate, tracking_error_m = r.tracking_error_m, "skill ready");
            ready_pub
                .publish(r)
                .map_err(|e| NodeError::Publish(READY_TOPIC, format!("{e:?}")))?;
        }
        Event::Progress(m) => {
            *last_steps = m.steps;
            if state::is_terminal(&m.state)
                && running
                    .as_ref()
                    .is_some_and(|j| j.request_id == m.request_id)
            {
                tracing::info!(request = %m.request_id, state = %m.state, steps = m.steps, "{}", m.message);
                *running = None;
            }
            publish(m)?;
        }
    }
    Ok(())
}

/// Normalises a request into a job; `None` for a duplicate request id (already queued,
/// running or handled: requests are idempotent, so a sender may re-send until it sees
/// `queued`).
fn accept(
    msg: TrainRequest,
    p: &TrainerParams,
    counter: u64,
    seen: &mut HashSet<String>,
    clock: &wia_runtime::clock::Clock,
) -> Option<Job> {
    let request_id = if msg.request_id.trim().is_empty() {
        format!("request_{counter}")
    } else {
        msg.request_id.trim().to_string()
    };
    if !seen.insert(request_id.clone()) {
        tracing::debug!(request = %request_id, "duplicate training request ignored");
        return None;
    }
    let prompt = msg.prompt.trim().to_string();
    let skill_name = match msg.skill_name.trim() {
        "" if !prompt.is_empty() => robot_model::reference::slug(&prompt),
        s => s.to_string(),
    };
    Some(Job {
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
    })
}

fn absolute(p: &Path) -> PathBuf {
    std::fs::canonicalize(p)
        .or_else(|_| std::path::absolute(p))
        .unwrap_or_else(|_| p.to_path_buf())
}

/// Runs one job on the worker thread: resolves its inputs, trains with progress and cancel,
/// evaluates and announces the skill. Returns the final (terminal) progress message.
fn execute(
    job: &Job,
    p: &TrainerParams,
    skills_dir: &Path,
    tx: &mpsc::Sender<Event>,
) -> Result<TrainProgress, String> {
    let send = |e: Event| {
        let _ = tx.send(e);
    };
    // Inputs: reference (given, or the retarget node's for the prompt), init checkpoint.
    let ref_path = if job.reference_path.is_empty() {
        find_reference(Path::new(&p.reference_dir), &job.prompt)?
    } else {
        PathBuf::from(&job.reference_path)
    };
    if !ref_path.is_file() {
        return Err(format!(
            "reference motion {} does not exist",
            ref_path.display()
        ));
    }
    let ref_path = absolute(&ref_path);
    let init = if job.init_checkpoint.is_empty() {
        None
    } else {
        let given = PathBuf::from(&job.init_checkpoint);
        let by_name = skills_dir.join(&job.init_checkpoint);
        let found = if given.exists() {
            given
        } else if check_skill_name(&job.init_checkpoint).is_ok() && by_name.exists() {
            by_name
        } else {
            return Err(format!(
                "init checkpoint {} does not exist (nor as a skill in {})",
                job.init_checkpoint,
                skills_dir.display()
            ));
        };
        crate::checkpoint::load(&found)
            .map_err(|e| format!("init checkpoint {}: {e}", found.display()))?;
        Some(absolute(&found))
    };
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )
    .map_err(|e| e.to_string())?;
    let reference = PreparedReference::load(&ref_path, &shared.model, &shared.motors.state_index)
        .map_err(|e| format!("reference motion {}: {e}", ref_path.display()))?;
    drop(shared);
    let run_dir = skills_dir.join(&job.skill_name);
    let resuming = crate::checkpoint::resolve(&run_dir).is_ok();
    let mut t = Trainer::new(
        p.train_config(job.budget_steps),
        reference,
        &ref_path.display().to_string(),
        &run_dir,
        init.as_deref(),
        &job.skill_name,
    )
    .map_err(|e| e.to_string())?;
    if !job.prompt.is_empty() {
        t.manifest.prompt = Some(job.prompt.clone());
    }
    // The request's budget is the run's total, also when resuming (`Trainer::new` keeps the
    // larger of the two, as `wia train` wants).
    t.cfg.total_steps = job.budget_steps;
    t.manifest.config.total_steps = job.budget_steps;
    let budget = t.cfg.total_steps;
    let (ws, wt) = (t.cfg.imitation.style_weight, t.cfg.imitation.task_weight);
    let start_msg = match (resuming, &init) {
        (true, _) => format!("resuming {} at {} steps", run_dir.display(), t.steps()),
        (false, Some(i)) => format!("warm start from {}", i.display()),
        (false, None) => "training from scratch".to_string(),
    };
    tracing::info!(request = %job.request_id, run_dir = %run_dir.display(), budget, "{start_msg}");
    let mut first = progress(job, state::RUNNING, t.steps(), start_msg);
    first.budget_steps = budget;
    send(Event::Progress(first));
    if job.cancel.load(Ordering::SeqCst) {
        let mut m = progress(
            job,
            state::CANCELLED,
            t.steps(),
            "cancelled before the first iteration",
        );
        m.budget_steps = budget;
        return Ok(m);
    }
    let mut hook = |m: &IterationMetrics| {
        let mut msg = progress(
            job,
            state::RUNNING,
            m.steps,
            format!(
                "iteration {}: {}, style {:.3}, task {:.3}, {:.0} steps/s",
                m.iteration,
                if m.episodes == 0 {
                    "no episode ended".to_string()
                } else {
                    format!(
                        "{} episodes ended (mean {:.2} s, {:.0} % fell)",
                        m.episodes,
                        m.mean_episode_len_s,
                        100.0 * m.fall_frac
                    )
                },
                m.style_reward,
                m.task_reward,
                m.collect_steps_per_s
            ),
        );
        msg.budget_steps = budget;
        msg.mean_reward = ws * m.style_reward + wt * m.task_reward;
        if m.episodes > 0 {
            msg.fall_fraction = m.fall_frac;
        }
        send(Event::Progress(msg));
        if job.cancel.load(Ordering::SeqCst) {
            ControlFlow::Break(())
        } else {
            ControlFlow::Continue(())
        }
    };
    let outcome = t.train_with(true, &mut hook).map_err(|e| e.to_string())?;
    let checkpoint = absolute(&outcome.checkpoint);
    let last = t.manifest.history.last().cloned().unwrap_or_default();
    if outcome.stopped {
        let mut m = progress(
            job,
            state::CANCELLED,
            t.steps(),
            format!(
                "cancelled at {} steps; checkpoint {} (a request with skill_name '{}' resumes it)",
                t.steps(),
                checkpoint.display(),
                job.skill_name
            ),
        );
        m.budget_steps = budget;
        m.mean_reward = ws * last.style_reward + wt * last.task_reward;
        if last.episodes > 0 {
            m.fall_fraction = last.fall_frac;
        }
        return Ok(m);
    }
    let steps = t.steps();
    drop(t);
    let eval = crate::eval::evaluate(
        &checkpoint,
        Some(&ref_path),
        p.eval_episodes as usize,
        p.eval_seconds,
        p.threads as usize,
        p.seed as u64,
    )
    .map_err(|e| {
        format!(
            "trained to {} but evaluation failed: {e}",
            checkpoint.display()
        )
    })?;
    if let Err(e) = save_eval(&checkpoint, &eval) {
        tracing::warn!("could not store the evaluation in the manifest: {e}");
    }
    let prompt = crate::checkpoint::load(&checkpoint)
        .ok()
        .and_then(|l| l.manifest.prompt)
        .unwrap_or_else(|| job.prompt.clone());
    send(Event::Ready(SkillReady {
        header: header(job),
        request_id: job.request_id.clone(),
        skill_name: job.skill_name.clone(),
        prompt,
        checkpoint: checkpoint.display().to_string(),
        steps,
        fall_rate: eval.fall_rate,
        tracking_error_m: eval.tracking_error_m,
    }));
    let mut m = progress(
        job,
        state::DONE,
        steps,
        format!(
            "checkpoint {}; evaluation: fall rate {:.2}, right-hand error {:.3} m ({} episodes of {} s)",
            checkpoint.display(),
            eval.fall_rate,
            eval.tracking_error_m,
            eval.episodes,
            eval.seconds
        ),
    );
    m.budget_steps = budget;
    m.mean_reward = ws * last.style_reward + wt * last.task_reward;
    m.tracking_error_m = eval.tracking_error_m;
    m.fall_fraction = eval.fall_rate;
    Ok(m)
}

/// Stores an evaluation in a checkpoint's manifest (`eval`), as `wia eval --save` does.
fn save_eval(checkpoint: &Path, eval: &crate::eval::EvalResult) -> Result<(), String> {
    let path = checkpoint.join(crate::checkpoint::MANIFEST);
    let text = std::fs::read_to_string(&path).map_err(|e| format!("{}: {e}", path.display()))?;
    let mut m: serde_json::Value = serde_json::from_str(&text).map_err(|e| e.to_string())?;
    m["eval"] = serde_json::to_value(eval).map_err(|e| e.to_string())?;
    let bytes = serde_json::to_string_pretty(&m).map_err(|e| e.to_string())?;
    crate::checkpoint::write_atomic(&path, bytes.as_bytes()).map_err(|e| e.to_string())
}
