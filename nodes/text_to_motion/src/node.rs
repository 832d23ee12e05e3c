//! The `text_to_motion` ROS 2 node (feature `node`): subscribes `motion_prompt`
//! (wia_msgs/MotionPrompt), generates on a worker thread (so the node keeps taking messages
//! while a motion is generated), publishes `human_motion` (wia_msgs/HumanMotion, with the
//! prompt's `request_id`; a prompt without one gets `t2m-<n>`) and writes each motion as
//! `.npy` (float32 (frames, 22, 3), z up) in `output_dir`.
//! Empty or whitespace prompts and prompts over [`MAX_PROMPT_CHARS`] are rejected with an
//! error; prompts longer than `max_prompt_tokens` are truncated with a warning; beyond
//! `max_queued` waiting prompts a new one is refused (logged, nothing published).

use std::path::PathBuf;
use std::time::Duration;

use burn::tensor::Device;
use human_motion::Motion;
use msgs::std_msgs;
use msgs::wia_msgs::HumanMotion;
use serde::{Deserialize, Serialize};
use wia_runtime::node::drain;
use wia_runtime::shutdown::Shutdown;
use wia_runtime::worker::Worker;
use wia_runtime::{
    Node, RosArgs,
    params::{InvalidParameter, Parameters, require_at_least, require_in, require_positive},
    topics,
};

use crate::model::{GenerateOptions, T2m, default_model_dir};

/// Parameters of the node (`--ros-args -p name:=value`, `params/text_to_motion.yaml`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TextToMotionParams {
    /// Model directory ("" = the shipped `models/t2m`).
    pub model_dir: String,
    /// all-MiniLM-L6-v2 directory ("" = `$WIA_TEXT_ENCODER_DIR` or the cache).
    pub text_encoder_dir: String,
    /// Where motion files go.
    pub output_dir: String,
    /// Seed of the first generation (incremented per prompt).
    pub seed: i64,
    /// Motion length in seconds; 0 lets the model end the motion.
    pub seconds: f64,
    /// Sampling temperature.
    pub temperature: f64,
    /// Sampling top-k.
    pub top_k: i64,
    /// Longer prompts are cut to this many tokens (with a warning).
    pub max_prompt_tokens: i64,
    /// Prompts that may wait while one is generated; more are refused.
    pub max_queued: i64,
}

impl Default for TextToMotionParams {
    fn default() -> Self {
        TextToMotionParams {
            model_dir: String::new(),
            text_encoder_dir: String::new(),
            output_dir: "/tmp/wia/motions".into(),
            seed: 0,
            seconds: 0.0,
            temperature: 1.0,
            top_k: 10,
            max_prompt_tokens: 64,
            max_queued: 8,
        }
    }
}

impl Parameters for TextToMotionParams {
    fn validate(&self) -> Result<(), InvalidParameter> {
        require_in("seconds", self.seconds, 0.0..=10.0)?;
        require_positive("temperature", self.temperature)?;
        require_at_least("top_k", self.top_k, 0)?;
        require_in("max_queued", self.max_queued, 1..=1024)?;
        require_at_least("max_prompt_tokens", self.max_prompt_tokens, 3)
    }
}

/// Errors of the node.
#[derive(Debug, thiserror::Error)]
pub enum NodeError {
    /// DDS, names, parameters.
    #[error(transparent)]
    Runtime(#[from] wia_runtime::RuntimeError),
    /// The model could not be loaded.
    #[error("loading the model: {0}")]
    Model(#[from] crate::Error),
    /// Publishing failed.
    #[error("publishing {0}: {1}")]
    Publish(&'static str, String),
}

/// The longest prompt accepted, in characters (the encoder reads at most 256 tokens).
pub const MAX_PROMPT_CHARS: usize = 2000;

/// Rejects empty and over-long prompts; returns the trimmed prompt.
pub fn check_prompt(prompt: &str) -> Result<&str, crate::Error> {
    let p = prompt.trim();
    let chars = p.chars().count();
    if p.is_empty() {
        Err(crate::Error::InvalidPrompt(
            "empty or whitespace-only prompt on motion_prompt; send a description such as \"a person waves with the right hand\"".into(),
        ))
    } else if chars > MAX_PROMPT_CHARS {
        Err(crate::Error::InvalidPrompt(format!(
            "prompt of {chars} characters on motion_prompt; at most {MAX_PROMPT_CHARS}"
        )))
    } else {
        Ok(p)
    }
}

/// The message for a motion of request `request_id`, stamped `stamp` in the world frame.
pub fn to_message(
    request_id: &str,
    prompt: &str,
    motion: &Motion,
    stamp: msgs::builtin_interfaces::Time,
) -> HumanMotion {
    let header = std_msgs::Header {
        stamp,
        frame_id: "world".into(),
    };
    motion.to_message(request_id, prompt, header)
}

struct Job {
    request_id: String,
    prompt: String,
    seed: u64,
    index: usize,
}

/// A generated motion: (prompt, motion, file, milliseconds), or why not.
type Generated = crate::Result<(String, Motion, PathBuf, f64)>;

/// Runs the node until `shutdown`.
pub fn run(args: &RosArgs, shutdown: &Shutdown) -> Result<(), NodeError> {
    let (mut node, p): (Node, TextToMotionParams) = Node::with_parameters("text_to_motion", args)?;
    let prompts = node.subscribe_to(&topics::MOTION_PROMPT)?;
    let out = node.publish_on(&topics::HUMAN_MOTION)?;
    let clock = node.clock();
    let model_dir = if p.model_dir.is_empty() {
        default_model_dir()
    } else {
        PathBuf::from(&p.model_dir)
    };
    let text_dir = if p.text_encoder_dir.is_empty() {
        crate::text::default_dir()
    } else {
        PathBuf::from(&p.text_encoder_dir)
    };
    // Load before serving so a missing model is a start-up error, not a silent node.
    let t2m = T2m::load(&model_dir, &text_dir, &Device::flex())?;
    let out_dir = PathBuf::from(&p.output_dir);
    let params = p.clone();
    let worker = Worker::spawn("t2m worker", p.max_queued as usize, move |job: Job| {
        let id = job.request_id.clone();
        (id, generate(&t2m, &params, &out_dir, job))
    })?;
    tracing::info!(node = node.fully_qualified_name(), model = %model_dir.display(), "text_to_motion running");
    let mut index = 0usize;
    while !shutdown.is_requested() {
        for msg in drain(&prompts, topics::MOTION_PROMPT.name) {
            let prompt = match check_prompt(&msg.prompt) {
                Ok(prompt) => prompt,
                Err(e) => {
                    tracing::error!("rejected prompt: {e}");
                    continue;
                }
            };
            let request_id = match msg.request_id.trim() {
                "" => format!("t2m-{index}"),
                id => id.to_string(),
            };
            let job = Job {
                request_id: request_id.clone(),
                prompt: prompt.to_string(),
                seed: p.seed as u64 + index as u64,
                index,
            };
            match worker.submit(job) {
                Ok(()) => {
                    tracing::info!(request = request_id, prompt, "prompt queued");
                    index += 1;
                }
                Err(e) => tracing::error!(request = request_id, "prompt refused: {e}"),
            }
        }
        for (request_id, done) in worker.finished() {
            match done {
                Ok((prompt, motion, path, ms)) => {
                    out.publish(to_message(&request_id, &prompt, &motion, clock.now()))
                        .map_err(|e| {
                            NodeError::Publish(topics::HUMAN_MOTION.name, format!("{e:?}"))
                        })?;
                    tracing::info!(request = request_id, prompt, frames = motion.num_frames(), ms, file = %path.display(), "motion published");
                }
                Err(e) => tracing::error!(request = request_id, "generation failed: {e}"),
            }
        }
        shutdown.sleep(Duration::from_millis(10));
    }
    drop(worker);
    Ok(())
}

fn generate(t2m: &T2m, p: &TextToMotionParams, out_dir: &std::path::Path, job: Job) -> Generated {
    let max = p.max_prompt_tokens as usize;
    let (prompt, cut) = t2m.text.truncate(&job.prompt, max)?;
    if cut {
        tracing::warn!(
            tokens = max,
            kept = prompt,
            "prompt longer than max_prompt_tokens; truncated"
        );
    }
    let g = t2m.generate(
        prompt,
        &GenerateOptions {
            seed: job.seed,
            seconds: (p.seconds > 0.0).then_some(p.seconds as f32),
            temperature: p.temperature as f32,
            top_k: p.top_k as usize,
        },
    )?;
    std::fs::create_dir_all(out_dir).map_err(|e| crate::Error::io(out_dir, e))?;
    let path = out_dir.join(format!("motion_{:04}.npy", job.index));
    g.motion.save_npy(&path)?;
    Ok((prompt.to_string(), g.motion.clone(), path, g.total_ms()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prompts_are_trimmed_and_empty_or_over_long_ones_refused() {
        assert_eq!(
            check_prompt("  a person waves \n").unwrap(),
            "a person waves"
        );
        assert!(check_prompt(" \t").is_err());
        let long = "a".repeat(MAX_PROMPT_CHARS + 1);
        let e = check_prompt(&long).unwrap_err().to_string();
        assert!(e.contains("2001 characters") && e.contains("2000"), "{e}");
        assert!(check_prompt(&"a".repeat(MAX_PROMPT_CHARS)).is_ok());
    }

    #[test]
    fn the_queue_limit_is_validated() {
        let ok = TextToMotionParams::default();
        assert!(ok.validate().is_ok());
        let none = TextToMotionParams {
            max_queued: 0,
            ..ok
        };
        let e = none.validate().unwrap_err();
        assert_eq!(e.name, "max_queued");
        assert!(
            e.to_string().contains("max_queued must be in [1, 1024]"),
            "{e}"
        );
    }
}
