//! The request pipeline that refine_chat coordinates, as plain state (no transport, no
//! clock): which commands are new, when a request's train request may go out, and what
//! /refine_status says about each request.
//!
//! The rules:
//! - **Repeats.** A command equal to the previous one (case and spacing ignored) within
//!   `repeat_window_s` of that command's last copy is the same command: no new request, a
//!   `repeat` status naming the request it repeats. So `ros2 topic pub /command …` at 1 Hz
//!   is one command for as long as it keeps publishing.
//! - **No race with the reference.** A request's train request goes out only after the
//!   retarget node announced that request's reference (`/reference_ready` with its id), and
//!   it carries the reference's path. No reference within `reference_timeout_s`: `failed`.
//! - **One job at a time; the newest waiting one wins.** While a request trains (from its
//!   train request until the trainer reports it done, failed or cancelled) a request whose
//!   reference is ready waits (`queued`). A newer request that becomes ready replaces a
//!   waiting one (`superseded`): the conversation is cumulative, so the newer prompt already
//!   holds the earlier refinement. The running job is never interrupted.
//! - **The trainer answers.** A train request with no `/train_progress` for it within
//!   `trainer_ack_timeout_s` is `failed` (no trainer running), and the next one may go.

pub use msgs::wia_msgs::{RefineStatus, TrainState};

/// Timing rules of the pipeline.
#[derive(Clone, Debug, PartialEq)]
pub struct PipelineConfig {
    /// A command equal to the previous one within this many seconds of its last copy is a
    /// repeat (0: every copy is a new command).
    pub repeat_window_s: f64,
    /// Seconds from refinement to the reference before the request fails.
    pub reference_timeout_s: f64,
    /// Seconds from the train request to the trainer's first progress message before the
    /// request fails.
    pub trainer_ack_timeout_s: f64,
    /// New commands accepted in any 60 s (repeats do not count; 0: no limit). Each new
    /// command is a refinement, which with a hosted language model is a paid call.
    pub max_commands_per_minute: u32,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            repeat_window_s: 3.0,
            reference_timeout_s: 60.0,
            trainer_ack_timeout_s: 10.0,
            max_commands_per_minute: 30,
        }
    }
}

/// What the node is to do.
#[derive(Clone, Debug, PartialEq)]
pub enum Action {
    /// Refine `command` as request `request_id`.
    Refine {
        /// The new request's id.
        request_id: String,
        /// The command.
        command: String,
    },
    /// Send request `request_id`'s train request with this reference file.
    Train {
        /// The request.
        request_id: String,
        /// Its reference motion.
        reference_path: String,
    },
    /// Publish a status for a request.
    Status(Status),
}

/// One /refine_status report (other than the `refined` one, which carries the refinement).
#[derive(Clone, Debug, PartialEq)]
pub struct Status {
    /// The request.
    pub request_id: String,
    /// Its command.
    pub command: String,
    /// Its refined prompt ("" before refinement).
    pub prompt: String,
    /// What is said of it.
    pub status: RefineStatus,
    /// Why, in words.
    pub message: String,
}

#[derive(Clone, Debug, PartialEq)]
enum Stage {
    Refining,
    WaitingReference { since_s: f64 },
    Ready { reference_path: String },
    Sent { since_s: f64 },
    Training,
    Over,
}

#[derive(Clone, Debug)]
struct Job {
    id: String,
    command: String,
    prompt: String,
    stage: Stage,
}

/// Finished requests remembered (so late messages about them are recognised and ignored).
const KEEP_FINISHED: usize = 64;

/// The coordinator.
#[derive(Debug)]
pub struct Pipeline {
    cfg: PipelineConfig,
    id_prefix: String,
    next: u64,
    last_command: Option<(String, String, f64)>,
    jobs: Vec<Job>,
    /// When the new commands of the last minute arrived (oldest first).
    accepted_s: std::collections::VecDeque<f64>,
}

/// A command as compared for repeats: lower case, single spaces.
pub fn normalize(command: &str) -> String {
    command
        .split_whitespace()
        .map(str::to_lowercase)
        .collect::<Vec<_>>()
        .join(" ")
}

impl Pipeline {
    /// A pipeline whose request ids are `<id_prefix>-<n>`.
    pub fn new(cfg: PipelineConfig, id_prefix: &str) -> Self {
        Pipeline {
            cfg,
            id_prefix: id_prefix.to_string(),
            next: 0,
            last_command: None,
            jobs: Vec::new(),
            accepted_s: std::collections::VecDeque::new(),
        }
    }

    /// The rules in force.
    pub fn config(&self) -> &PipelineConfig {
        &self.cfg
    }

    /// Changes the rules (for parameters set at run time).
    pub fn set_config(&mut self, cfg: PipelineConfig) {
        self.cfg = cfg;
    }

    fn job(&mut self, id: &str) -> Option<&mut Job> {
        self.jobs.iter_mut().find(|j| j.id == id)
    }

    fn status(j: &Job, status: RefineStatus, message: impl Into<String>) -> Action {
        Action::Status(Status {
            request_id: j.id.clone(),
            command: j.command.clone(),
            prompt: j.prompt.clone(),
            status,
            message: message.into(),
        })
    }

    fn busy(&self) -> Option<&Job> {
        self.jobs
            .iter()
            .find(|j| matches!(j.stage, Stage::Sent { .. } | Stage::Training))
    }

    fn finish(&mut self, id: &str) {
        if let Some(j) = self.job(id) {
            j.stage = Stage::Over;
        }
        let over = self.jobs.iter().filter(|j| j.stage == Stage::Over).count();
        if over > KEEP_FINISHED
            && let Some(k) = self.jobs.iter().position(|j| j.stage == Stage::Over)
        {
            self.jobs.remove(k);
        }
    }

    /// A command arrived at `now_s` (already checked non-empty).
    pub fn command(&mut self, command: &str, now_s: f64) -> Action {
        let norm = normalize(command);
        if let Some((last, id, seen_s)) = &mut self.last_command
            && *last == norm
            && now_s - *seen_s <= self.cfg.repeat_window_s
        {
            let gap = now_s - *seen_s;
            *seen_s = now_s;
            let id = id.clone();
            let prompt = self
                .jobs
                .iter()
                .find(|j| j.id == id)
                .map(|j| j.prompt.clone())
                .unwrap_or_default();
            return Action::Status(Status {
                request_id: id,
                command: command.to_string(),
                prompt,
                status: RefineStatus::Repeat,
                message: format!(
                    "the same command {gap:.1} s after its last copy (repeat_window_s {}): one command",
                    self.cfg.repeat_window_s
                ),
            });
        }
        let id = format!("{}-{}", self.id_prefix, self.next);
        self.next += 1;
        while self.accepted_s.front().is_some_and(|t| now_s - t >= 60.0) {
            self.accepted_s.pop_front();
        }
        let limit = self.cfg.max_commands_per_minute;
        if limit > 0 && self.accepted_s.len() >= limit as usize {
            return Action::Status(Status {
                request_id: id,
                command: command.to_string(),
                prompt: String::new(),
                status: RefineStatus::RateLimited,
                message: format!(
                    "refused: {limit} new commands in the last minute (max_commands_per_minute); send it again later"
                ),
            });
        }
        self.accepted_s.push_back(now_s);
        self.last_command = Some((norm, id.clone(), now_s));
        self.jobs.push(Job {
            id: id.clone(),
            command: command.to_string(),
            prompt: String::new(),
            stage: Stage::Refining,
        });
        Action::Refine {
            request_id: id,
            command: command.to_string(),
        }
    }

    /// Request `id` was refined to `prompt` (its motion prompt is being published).
    pub fn refined(&mut self, id: &str, prompt: &str, now_s: f64) {
        if let Some(j) = self.job(id).filter(|j| j.stage == Stage::Refining) {
            j.prompt = prompt.to_string();
            j.stage = Stage::WaitingReference { since_s: now_s };
        }
    }

    /// Request `id` could not be refined.
    pub fn refine_failed(&mut self, id: &str, why: &str) -> Vec<Action> {
        let Some(j) = self.job(id).filter(|j| j.stage == Stage::Refining) else {
            return Vec::new();
        };
        let a = Self::status(j, RefineStatus::Failed, format!("refinement failed: {why}"));
        self.finish(id);
        vec![a]
    }

    /// The retarget node announced request `id`'s reference (`Err`: it could not make one).
    pub fn reference(&mut self, id: &str, path: Result<&str, &str>, now_s: f64) -> Vec<Action> {
        let Some(j) = self
            .job(id)
            .filter(|j| matches!(j.stage, Stage::WaitingReference { .. }))
        else {
            return Vec::new();
        };
        match path {
            Err(why) => {
                let a = Self::status(
                    j,
                    RefineStatus::Failed,
                    format!("no reference motion: {why}"),
                );
                self.finish(id);
                vec![a]
            }
            Ok(p) => {
                j.stage = Stage::Ready {
                    reference_path: p.to_string(),
                };
                self.schedule(now_s)
            }
        }
    }

    /// The trainer reported `state` (a `TrainProgress::state`) for request `id`.
    pub fn progress(&mut self, id: &str, state: &str, message: &str, now_s: f64) -> Vec<Action> {
        let Some(j) = self
            .job(id)
            .filter(|j| matches!(j.stage, Stage::Sent { .. } | Stage::Training))
        else {
            return Vec::new();
        };
        let terminal = match TrainState::from_wire(state) {
            Some(TrainState::Done) => Some(RefineStatus::Done),
            Some(TrainState::Failed) => Some(RefineStatus::Failed),
            Some(TrainState::Cancelled) => Some(RefineStatus::Cancelled),
            _ => None,
        };
        let Some(st) = terminal else {
            j.stage = Stage::Training;
            return Vec::new();
        };
        let mut out = vec![Self::status(j, st, format!("trainer: {message}"))];
        self.finish(id);
        out.extend(self.schedule(now_s));
        out
    }

    /// Time passed: requests whose reference or trainer answer is overdue fail.
    pub fn tick(&mut self, now_s: f64) -> Vec<Action> {
        let (rt, at) = (self.cfg.reference_timeout_s, self.cfg.trainer_ack_timeout_s);
        let mut out = Vec::new();
        let mut over = Vec::new();
        for j in &self.jobs {
            let why = match j.stage {
                Stage::WaitingReference { since_s } if now_s - since_s > rt => format!(
                    "no reference motion for this request within {rt} s (reference_timeout_s): are text_to_motion and retarget running?"
                ),
                Stage::Sent { since_s } if now_s - since_s > at => format!(
                    "the trainer did not answer the train request within {at} s (trainer_ack_timeout_s): is the trainer running?"
                ),
                _ => continue,
            };
            out.push(Self::status(j, RefineStatus::Failed, why));
            over.push(j.id.clone());
        }
        for id in &over {
            self.finish(id);
        }
        if !over.is_empty() {
            out.extend(self.schedule(now_s));
        }
        out
    }

    /// Sends the newest ready request when nothing trains; older ready ones are superseded.
    fn schedule(&mut self, now_s: f64) -> Vec<Action> {
        let ready: Vec<usize> = (0..self.jobs.len())
            .filter(|&k| matches!(self.jobs[k].stage, Stage::Ready { .. }))
            .collect();
        let Some(&newest) = ready.last() else {
            return Vec::new();
        };
        let mut out = Vec::new();
        let newest_id = self.jobs[newest].id.clone();
        for &k in &ready[..ready.len() - 1] {
            let msg = format!("replaced by the newer request {newest_id} before it trained");
            out.push(Self::status(&self.jobs[k], RefineStatus::Superseded, msg));
            self.jobs[k].stage = Stage::Over;
        }
        if let Some(running) = self.busy() {
            let msg = format!(
                "reference ready; waiting for request {} to finish training",
                running.id
            );
            out.push(Self::status(&self.jobs[newest], RefineStatus::Queued, msg));
            return out;
        }
        let j = &mut self.jobs[newest];
        let Stage::Ready { reference_path } =
            std::mem::replace(&mut j.stage, Stage::Sent { since_s: now_s })
        else {
            unreachable!("filtered on Ready");
        };
        let msg = format!("train request sent with reference {reference_path}");
        out.push(Self::status(j, RefineStatus::Training, msg));
        out.push(Action::Train {
            request_id: newest_id,
            reference_path,
        });
        out
    }
}

#[cfg(test)]
mod tests {

    #[test]
    fn new_commands_beyond_the_rate_limit_are_refused_and_repeats_do_not_count() {
        let mut p = Pipeline::new(
            PipelineConfig {
                max_commands_per_minute: 3,
                ..PipelineConfig::default()
            },
            "t",
        );
        for (k, c) in ["walk", "wave", "kick"].iter().enumerate() {
            assert!(matches!(p.command(c, k as f64), Action::Refine { .. }));
        }
        // A repeat within the window is not a new command.
        assert!(
            matches!(p.command("kick", 2.5), Action::Status(s) if s.status == RefineStatus::Repeat)
        );
        match p.command("hop", 10.0) {
            Action::Status(s) => {
                assert_eq!(s.status, RefineStatus::RateLimited);
                assert!(
                    s.message.contains("max_commands_per_minute"),
                    "{}",
                    s.message
                );
            }
            other => panic!("not refused: {other:?}"),
        }
        // A minute after the first, there is room again.
        assert!(matches!(p.command("hop", 60.0), Action::Refine { .. }));
        let unlimited = PipelineConfig {
            max_commands_per_minute: 0,
            ..PipelineConfig::default()
        };
        let mut p = Pipeline::new(unlimited, "u");
        for k in 0..1000 {
            assert!(matches!(
                p.command(&format!("c{k}"), 0.001 * k as f64),
                Action::Refine { .. }
            ));
        }
    }
    use super::*;

    fn pipeline() -> Pipeline {
        Pipeline::new(PipelineConfig::default(), "r")
    }

    fn refine_id(a: Action) -> String {
        match a {
            Action::Refine { request_id, .. } => request_id,
            other => panic!("expected Refine, got {other:?}"),
        }
    }

    fn statuses(actions: &[Action]) -> Vec<(&str, RefineStatus)> {
        actions
            .iter()
            .filter_map(|a| match a {
                Action::Status(s) => Some((s.request_id.as_str(), s.status)),
                _ => None,
            })
            .collect()
    }

    fn trains(actions: &[Action]) -> Vec<(&str, &str)> {
        actions
            .iter()
            .filter_map(|a| match a {
                Action::Train {
                    request_id,
                    reference_path,
                } => Some((request_id.as_str(), reference_path.as_str())),
                _ => None,
            })
            .collect()
    }

    /// Runs one command up to its reference; returns its id and the actions of the
    /// reference.
    fn to_reference(p: &mut Pipeline, cmd: &str, t: f64) -> (String, Vec<Action>) {
        let id = refine_id(p.command(cmd, t));
        p.refined(&id, &format!("a person {cmd}"), t + 0.1);
        let path = format!("/refs/{id}.ref.json");
        let a = p.reference(&id, Ok(&path), t + 1.0);
        (id, a)
    }

    #[test]
    fn one_per_second_for_twenty_seconds_is_one_command() {
        let mut p = pipeline();
        let first = refine_id(p.command("slow down", 0.0));
        for k in 1..20 {
            match p.command(" Slow  down ", k as f64) {
                Action::Status(s) => {
                    assert_eq!(s.status, RefineStatus::Repeat);
                    assert_eq!(s.request_id, first);
                }
                other => panic!("copy {k} became {other:?}"),
            }
        }
    }

    #[test]
    fn a_repeat_after_the_window_or_another_command_is_new() {
        let mut p = pipeline();
        let a = refine_id(p.command("slow down", 0.0));
        let b = refine_id(p.command("slow down", 3.5));
        assert_ne!(a, b);
        let _c = refine_id(p.command("wave", 4.0));
        // Not the previous command any more: new.
        let d = refine_id(p.command("slow down", 4.5));
        assert_ne!(b, d);
    }

    #[test]
    fn window_zero_makes_every_copy_new() {
        let mut p = Pipeline::new(
            PipelineConfig {
                repeat_window_s: 0.0,
                ..Default::default()
            },
            "r",
        );
        refine_id(p.command("hop", 0.0));
        refine_id(p.command("hop", 0.5));
    }

    #[test]
    fn the_train_request_waits_for_its_reference_and_carries_it() {
        let mut p = pipeline();
        let id = refine_id(p.command("raise the left hand", 0.0));
        p.refined(&id, "a person raises the left hand", 0.1);
        // Nothing before the reference.
        assert!(p.tick(5.0).is_empty());
        // Another request's reference does not release it.
        assert!(p.reference("other", Ok("/x.ref.json"), 5.0).is_empty());
        let a = p.reference(&id, Ok("/refs/left.ref.json"), 6.0);
        assert_eq!(trains(&a), vec![(id.as_str(), "/refs/left.ref.json")]);
        assert_eq!(statuses(&a), vec![(id.as_str(), RefineStatus::Training)]);
    }

    #[test]
    fn a_missing_reference_fails_after_the_timeout() {
        let mut p = pipeline();
        let id = refine_id(p.command("kick", 0.0));
        p.refined(&id, "a person kicks", 0.0);
        assert!(p.tick(59.0).is_empty());
        let a = p.tick(61.0);
        assert_eq!(statuses(&a), vec![(id.as_str(), RefineStatus::Failed)]);
        // A late reference is ignored.
        assert!(p.reference(&id, Ok("/late.ref.json"), 62.0).is_empty());
    }

    #[test]
    fn a_retarget_failure_fails_the_request() {
        let mut p = pipeline();
        let id = refine_id(p.command("kick", 0.0));
        p.refined(&id, "a person kicks", 0.0);
        let a = p.reference(&id, Err("clip too short"), 1.0);
        assert_eq!(statuses(&a), vec![(id.as_str(), RefineStatus::Failed)]);
    }

    #[test]
    fn while_one_trains_the_newest_ready_request_waits_and_older_ones_are_superseded() {
        let mut p = pipeline();
        let (a, _) = to_reference(&mut p, "wave", 0.0);
        assert!(p.progress(&a, "queued", "", 1.2).is_empty());
        assert!(p.progress(&a, "running", "", 1.5).is_empty());
        let (b, out_b) = to_reference(&mut p, "slow down", 2.0);
        assert_eq!(statuses(&out_b), vec![(b.as_str(), RefineStatus::Queued)]);
        assert!(trains(&out_b).is_empty());
        let (c, out_c) = to_reference(&mut p, "now with the left hand", 4.0);
        assert_eq!(
            statuses(&out_c),
            vec![
                (b.as_str(), RefineStatus::Superseded),
                (c.as_str(), RefineStatus::Queued)
            ]
        );
        // Long training is not a timeout.
        assert!(p.tick(500.0).is_empty());
        let done = p.progress(&a, "done", "checkpoint x", 600.0);
        assert_eq!(
            statuses(&done),
            vec![
                (a.as_str(), RefineStatus::Done),
                (c.as_str(), RefineStatus::Training)
            ]
        );
        assert_eq!(trains(&done).len(), 1);
        assert_eq!(trains(&done)[0].0, c);
    }

    #[test]
    fn a_silent_trainer_fails_the_request_and_frees_the_pipeline() {
        let mut p = pipeline();
        let (a, out) = to_reference(&mut p, "wave", 0.0);
        assert_eq!(trains(&out).len(), 1);
        let (b, out_b) = to_reference(&mut p, "hop", 2.0);
        assert_eq!(statuses(&out_b), vec![(b.as_str(), RefineStatus::Queued)]);
        let t = p.tick(11.5);
        assert_eq!(
            statuses(&t),
            vec![
                (a.as_str(), RefineStatus::Failed),
                (b.as_str(), RefineStatus::Training)
            ]
        );
    }

    #[test]
    fn trainer_failure_and_cancel_are_reported() {
        let mut p = pipeline();
        let (a, _) = to_reference(&mut p, "wave", 0.0);
        let f = p.progress(&a, "failed", "bad reference", 2.0);
        assert_eq!(statuses(&f), vec![(a.as_str(), RefineStatus::Failed)]);
        let (b, _) = to_reference(&mut p, "hop", 3.0);
        let c = p.progress(&b, "cancelled", "by request", 4.0);
        assert_eq!(statuses(&c), vec![(b.as_str(), RefineStatus::Cancelled)]);
        // Progress about a request that is over, or unknown, changes nothing.
        assert!(p.progress(&b, "done", "", 5.0).is_empty());
        assert!(p.progress("nobody", "done", "", 5.0).is_empty());
    }

    #[test]
    fn finished_requests_are_forgotten_beyond_a_bound() {
        let mut p = Pipeline::new(
            PipelineConfig {
                repeat_window_s: 0.0,
                max_commands_per_minute: 0,
                ..Default::default()
            },
            "r",
        );
        for k in 0..200 {
            let id = refine_id(p.command("x", k as f64));
            p.refine_failed(&id, "no encoder");
        }
        assert!(p.jobs.len() <= KEEP_FINISHED + 1);
    }
}
