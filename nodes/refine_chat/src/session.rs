//! One turn of the conversation: the current prompt from the conversation file, the
//! history from the skill library, the refinement, the closest skill's checkpoint, and
//! the turn recorded.

use std::path::{Path, PathBuf};

use crate::conversation::{Conversation, Turn};
use crate::library::{self, HistoryEntry};
use crate::{RefineError, Refinement, Refiner, check_command};

/// One finished turn.
#[derive(Debug, Clone)]
pub struct Outcome {
    /// The command.
    pub command: String,
    /// The answer.
    pub refinement: Refinement,
    /// The closest skill, if it maps to one.
    pub closest: Option<HistoryEntry>,
    /// The prompt the command refined (the conversation's current one then).
    pub previous_prompt: Option<String>,
}

/// Refines one command against the conversation at `conversation` and the skill library
/// under `roots`; with `record`, appends the turn and saves the conversation, holding its
/// lock from load to save (the node and `wia refine` do; `wia refine --dry-run` does not,
/// and `wia learn` records with [`record`] once the skill is learned).
pub fn turn(
    refiner: &mut dyn Refiner,
    command: &str,
    conversation: &Path,
    roots: &[(PathBuf, &str)],
    record: bool,
) -> Result<Outcome, RefineError> {
    let command = check_command(command)?;
    let _lock = record
        .then(|| Conversation::lock(conversation))
        .transpose()?;
    let mut conv = Conversation::load(conversation)?;
    let entries = library::load(roots);
    let history = library::prompts(&entries);
    let current = conv.current_prompt.clone();
    let r = refiner.refine(current.as_deref(), command, &history)?;
    let closest = r
        .closest_prompt_in_history
        .as_deref()
        .and_then(|p| library::checkpoint_for(&entries, p))
        .cloned();
    let outcome = Outcome {
        command: command.to_string(),
        refinement: r,
        closest,
        previous_prompt: current,
    };
    if record {
        conv.push(outcome.turn());
        conv.save(conversation)?;
    }
    Ok(outcome)
}

/// Records the turn of an outcome that [`turn`] did not record (under the lock).
pub fn record(conversation: &Path, o: &Outcome) -> Result<(), RefineError> {
    Conversation::record(conversation, o.turn())
}

impl Outcome {
    /// The conversation turn this outcome makes.
    fn turn(&self) -> Turn {
        Turn::new(
            &self.command,
            self.previous_prompt.as_deref(),
            &self.refinement,
            self.closest
                .as_ref()
                .map(|e| e.checkpoint.display().to_string()),
        )
    }
}
