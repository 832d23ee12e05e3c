//! Errors of the refine_chat library.

use std::path::PathBuf;

/// What can go wrong refining a command.
#[derive(Debug, thiserror::Error)]
pub enum RefineError {
    /// The command is empty or whitespace only.
    #[error("empty command: say what the robot should do, e.g. \"walk forward\" or \"slow down\"")]
    EmptyCommand,
    /// The command is longer than [`crate::MAX_COMMAND_CHARS`].
    #[error("a command of {0} characters; at most {max} (say what the robot should do in a sentence)", max = crate::MAX_COMMAND_CHARS)]
    CommandTooLong(usize),
    /// A command that only modifies (e.g. "slow down") arrived with no current prompt.
    #[error(
        "\"{command}\" changes the current motion, but there is none yet: start with an action such as \"walk forward\""
    )]
    NothingToRefine {
        /// The command.
        command: String,
    },
    /// The text encoder could not be loaded (its message names the missing file and
    /// `scripts/fetch-text-encoder.sh`).
    #[error(transparent)]
    TextEncoder(#[from] text_to_motion::Error),
    /// The chat server failed or gave an unusable answer.
    #[error("chat backend: {0}")]
    Chat(String),
    /// A configuration value is missing or wrong.
    #[error("configuration: {0}")]
    Config(String),
    /// The conversation file exists but is not a conversation.
    #[error(
        "conversation file {path} is corrupt ({reason}); it was left untouched: fix it, move it away or point WIA_CONVERSATION elsewhere"
    )]
    CorruptConversation {
        /// The file.
        path: PathBuf,
        /// The parse error.
        reason: String,
    },
    /// A data file (history, dialogues) is unreadable or malformed.
    #[error("{path}: {reason}")]
    Data {
        /// The file.
        path: PathBuf,
        /// What went wrong.
        reason: String,
    },
    /// File system errors.
    #[error("{path}: {source}")]
    Io {
        /// The file or directory.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
}
