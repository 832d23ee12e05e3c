//! Language-guided iterative motion refinement, after *Words into Action* (section 4).
//!
//! For each user command a [`Refiner`] does two tasks:
//!
//! 1. create or update the prompt for text-to-motion so that it incorporates the command
//!    ("walk forward", then "slow down" → "a person walks forward slowly");
//! 2. choose `closest_prompt_in_history`: the prompt of an already trained skill that is
//!    similar enough to warm-start training from, or none ("jumping is very different from
//!    walking, but walking slow is similar to walking fast").
//!
//! Backends: [`EmbeddedRefiner`] (offline and deterministic: rules over the corpus
//! vocabulary for task 1, MiniLM sentence similarity plus an action-compatibility rule for
//! task 2) and [`ChatRefiner`] (an OpenAI-compatible chat-completions server, with the
//! embedded refiner as fallback). [`Conversation`] keeps the current prompt and the turns
//! on disk; [`library`] turns the skill library into the history.

pub mod chat;
pub mod conversation;
pub mod embedded;
pub mod error;
pub mod eval;
pub mod intent;
pub mod library;
#[cfg(feature = "node")]
pub mod node;
pub mod pipeline;
pub mod session;

use serde::{Deserialize, Serialize};

pub use chat::{ChatConfig, ChatRefiner};
pub use conversation::{Conversation, Turn};
pub use embedded::{DEFAULT_THRESHOLD, EmbeddedRefiner};
pub use error::RefineError;
pub use intent::actions_for_prompt;
pub use library::history_from_skills;

/// The answer of a refiner, in the paper's JSON: `prompt`, `closest_prompt_in_history`
/// (null when none), `motion_history` (the history plus the new prompt); `backend` says
/// which backend answered ("embedded", "openai", or "embedded (fallback: …)").
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Refinement {
    /// The new text-to-motion prompt.
    pub prompt: String,
    /// The history prompt to warm-start from, or `None`.
    pub closest_prompt_in_history: Option<String>,
    /// The history with the new prompt appended (once).
    pub motion_history: Vec<String>,
    /// Which backend produced the answer.
    #[serde(default)]
    pub backend: String,
}

/// Something that refines prompts from commands.
pub trait Refiner {
    /// Refines `current_prompt` (none at the start of a conversation) with `command`,
    /// choosing the closest prompt among `history` (prompts of trained skills).
    fn refine(
        &mut self,
        current_prompt: Option<&str>,
        command: &str,
        history: &[String],
    ) -> Result<Refinement, RefineError>;
    /// Backend name ("embedded", "openai").
    fn name(&self) -> &str;
}

/// `history` with `prompt` appended unless it is already there.
pub fn history_with(history: &[String], prompt: &str) -> Vec<String> {
    let mut h = history.to_vec();
    if !h.iter().any(|p| p == prompt) {
        h.push(prompt.to_string());
    }
    h
}

/// Rejects empty, whitespace-only and over-long commands; returns the trimmed command.
pub fn check_command(command: &str) -> Result<&str, RefineError> {
    let c = command.trim();
    let chars = c.chars().count();
    if c.is_empty() {
        Err(RefineError::EmptyCommand)
    } else if chars > MAX_COMMAND_CHARS {
        Err(RefineError::CommandTooLong(chars))
    } else {
        Ok(c)
    }
}

/// The longest command accepted, in characters (a prompt the motion model reads is at most
/// 256 tokens; a command is a sentence).
pub const MAX_COMMAND_CHARS: usize = 1000;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn commands_are_trimmed_and_empty_or_over_long_ones_refused() {
        assert_eq!(check_command("  slow down ").unwrap(), "slow down");
        assert!(matches!(check_command(" "), Err(RefineError::EmptyCommand)));
        let long = "walk ".repeat(300);
        let e = check_command(&long).unwrap_err();
        assert!(matches!(e, RefineError::CommandTooLong(1499)), "{e}");
        assert!(e.to_string().contains("at most 1000"), "{e}");
    }
}
