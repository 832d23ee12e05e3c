//! The `refine_chat` ROS 2 node (feature `node`): subscribes `command` (std_msgs/String),
//! refines on a worker thread (the text encoder takes ~100 ms, an LLM seconds; the node
//! keeps taking messages meanwhile) and publishes `motion_prompt` (std_msgs/String, for
//! text_to_motion), `train_request` (wia_msgs/TrainRequest, warm-started from the
//! closest skill's checkpoint) and `refine_status` (wia_msgs/RefineResult). The
//! conversation (current prompt, turns) is kept in the conversation file shared with
//! `wia refine`; the history is the skill library, re-read for every command. Empty
//! commands are logged as errors and publish nothing.

use std::path::PathBuf;
use std::sync::mpsc;
use std::time::Duration;

use msgs::std_msgs;
use msgs::wia_msgs::{RefineResult, TrainRequest};
use serde::{Deserialize, Serialize};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{Node, RosArgs, params::Parameters, qos};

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
            similarity_threshold: crate::DEFAULT_THRESHOLD as f64,
            text_encoder_dir: String::new(),
            skills_dir: String::new(),
            local_skills_dir: String::new(),
        }
    }
}

impl Parameters for RefineChatParams {
    fn validate(&self) -> Result<(), String> {
        if !matches!(self.backend.as_str(), "embedded" | "openai") {
            return Err(format!(
                "backend must be \"embedded\" or \"openai\", got {:?}",
                self.backend
            ));
        }
        if !(self.timeout_s > 0.0 && self.timeout_s <= 600.0) {
            return Err(format!(
                "timeout_s must be in (0, 600], got {}",
                self.timeout_s
            ));
        }
        if !(0..=10).contains(&self.max_retries) {
            return Err(format!(
                "max_retries must be in [0, 10], got {}",
                self.max_retries
            ));
        }
        if self.budget_steps <= 0 {
            return Err(format!(
                "budget_steps must be > 0, got {}",
                self.budget_steps
            ));
        }
        if !(0.0..=1.0).contains(&self.similarity_threshold) {
            return Err(format!(
                "similarity_threshold must be in [0, 1], got {}",
                self.similarity_threshold
            ));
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

/// The messages for an outcome: (motion_prompt, train_request, refine_status).
pub fn messages(
    o: &Outcome,
    request_id: &str,
    budget_steps: u64,
) -> (std_msgs::String, TrainRequest, RefineResult) {
    let header = std_msgs::Header {
        stamp: msgs::builtin_interfaces::Time::now(),
        frame_id: String::new(),
    };
    let r = &o.refinement;
    let init = o
        .closest
        .as_ref()
        .map(|e| e.checkpoint.display().to_string())
        .unwrap_or_default();
    (
        std_msgs::String {
            data: r.prompt.clone(),
        },
        TrainRequest {
            header: header.clone(),
            request_id: request_id.to_string(),
            skill_name: robot_model::reference::slug(&r.prompt),
            prompt: r.prompt.clone(),
            reference_path: String::new(),
            init_checkpoint: init.clone(),
            budget_steps,
        },
        RefineResult {
            header,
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

/// Runs the node until `shutdown`.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p): (Node, RefineChatParams) = Node::with_parameters("refine_chat", args)?;
    let commands = node.subscription::<std_msgs::String>("command", qos::reliable())?;
    let prompts = node.publisher::<std_msgs::String>("motion_prompt", qos::reliable())?;
    let requests = node.publisher::<TrainRequest>("train_request", qos::reliable())?;
    let status = node.publisher::<RefineResult>("refine_status", qos::reliable())?;
    // Set up before serving so a missing encoder or a corrupt conversation is a start-up
    // error, not a silent node.
    let mut refiner = p.refiner()?;
    let conv_path = p.conversation_path();
    Conversation::load(&conv_path)?;
    let roots = p.skill_roots();
    let (job_tx, job_rx) = mpsc::channel::<String>();
    let (done_tx, done_rx) = mpsc::channel::<Result<Outcome, String>>();
    let worker_path = conv_path.clone();
    let worker = std::thread::Builder::new()
        .name("refine worker".into())
        .spawn(move || {
            for command in job_rx {
                let r = turn(refiner.as_mut(), &command, &worker_path, &roots, true)
                    .map_err(|e| format!("{command:?}: {e}"));
                if done_tx.send(r).is_err() {
                    break;
                }
            }
        })
        .map_err(|e| wia_runtime::RuntimeError::Dds(e.to_string()))?;
    tracing::info!(
        node = node.fully_qualified_name(),
        backend = p.backend,
        conversation = %conv_path.display(),
        "refine_chat running"
    );
    let start_ms = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_millis())
        .unwrap_or(0);
    let mut index = 0usize;
    while !shutdown.is_requested() {
        loop {
            match commands.take() {
                Ok(Some((msg, _))) => match check_command(&msg.data) {
                    Ok(c) => {
                        tracing::info!(command = c, "command queued");
                        let _ = job_tx.send(c.to_string());
                    }
                    Err(e) => tracing::error!("rejected command: {e}"),
                },
                Ok(None) => break,
                Err(e) => {
                    tracing::error!("reading command: {e:?}");
                    break;
                }
            }
        }
        while let Ok(done) = done_rx.try_recv() {
            match done {
                Ok(o) => {
                    let id = format!("refine-{start_ms}-{index}");
                    index += 1;
                    let (m, t, s) = messages(&o, &id, p.budget_steps as u64);
                    prompts
                        .publish(m)
                        .map_err(|e| NodeError::Publish("motion_prompt", format!("{e:?}")))?;
                    requests
                        .publish(t)
                        .map_err(|e| NodeError::Publish("train_request", format!("{e:?}")))?;
                    status
                        .publish(s)
                        .map_err(|e| NodeError::Publish("refine_status", format!("{e:?}")))?;
                    tracing::info!(
                        command = o.command,
                        prompt = o.refinement.prompt,
                        closest = ?o.refinement.closest_prompt_in_history,
                        backend = o.refinement.backend,
                        "refined"
                    );
                }
                Err(e) => tracing::error!("refinement failed: {e}"),
            }
        }
        shutdown.sleep(Duration::from_millis(10));
    }
    drop(job_tx);
    let _ = worker.join();
    Ok(())
}
