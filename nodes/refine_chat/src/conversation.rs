//! The conversation on disk: the current prompt and the turns so far, as JSON at
//! `$WIA_CONVERSATION` or `~/.local/share/wia/conversation.json`, written atomically
//! (temporary file, fsync, rename). A file that exists but does not parse is an error
//! naming it; it is never overwritten silently. Whoever changes it (the refine_chat node,
//! `wia refine`, `wia learn`) holds its advisory lock ([`Conversation::lock`]) from load to
//! save, so two writers never lose each other's turns.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::{RefineError, Refinement};

/// Environment variable overriding the conversation file.
pub const CONVERSATION_ENV: &str = "WIA_CONVERSATION";

/// The default conversation file: `$WIA_CONVERSATION`, else
/// `~/.local/share/wia/conversation.json`.
pub fn default_path() -> PathBuf {
    std::env::var_os(CONVERSATION_ENV)
        .map(PathBuf::from)
        .unwrap_or_else(|| skill_catalogue::data_dir().join("conversation.json"))
}

/// One command and its answer.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Turn {
    /// The user's command.
    pub command: String,
    /// The prompt before the command.
    pub previous_prompt: Option<String>,
    /// The new prompt.
    pub prompt: String,
    /// The history prompt chosen to warm-start from.
    pub closest_prompt_in_history: Option<String>,
    /// Its checkpoint directory, if it maps to a trained skill.
    #[serde(default)]
    pub init_checkpoint: Option<String>,
    /// Which backend answered.
    pub backend: String,
    /// Seconds since the Unix epoch.
    pub unix_time_s: u64,
}

impl Turn {
    /// A turn from a refinement.
    pub fn new(
        command: &str,
        previous_prompt: Option<&str>,
        r: &Refinement,
        init_checkpoint: Option<String>,
    ) -> Turn {
        Turn {
            command: command.to_string(),
            previous_prompt: previous_prompt.map(str::to_string),
            prompt: r.prompt.clone(),
            closest_prompt_in_history: r.closest_prompt_in_history.clone(),
            init_checkpoint,
            backend: r.backend.clone(),
            unix_time_s: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs())
                .unwrap_or(0),
        }
    }
}

/// The conversation state.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Conversation {
    /// The prompt the next command refines.
    pub current_prompt: Option<String>,
    /// The turns so far.
    pub turns: Vec<Turn>,
}

/// The exclusive advisory lock on a conversation file, released when dropped. It is taken
/// on `<file>.lock` beside the file, which is never removed: the conversation itself is
/// replaced by a rename at every save, so a lock on it would lock the replaced file.
#[derive(Debug)]
pub struct ConversationLock {
    _file: std::fs::File,
}

/// The lock file of the conversation at `path`.
pub fn lock_path(path: &Path) -> PathBuf {
    let mut name = path.file_name().unwrap_or_default().to_os_string();
    name.push(".lock");
    path.with_file_name(name)
}

impl Conversation {
    /// Takes the conversation's lock, waiting while another writer holds it.
    pub fn lock(path: &Path) -> Result<ConversationLock, RefineError> {
        let lock = lock_path(path);
        let io = |source| RefineError::Io {
            path: lock.clone(),
            source,
        };
        if let Some(dir) = lock.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).map_err(io)?;
        }
        let file = std::fs::OpenOptions::new()
            .create(true)
            .truncate(false)
            .write(true)
            .open(&lock)
            .map_err(io)?;
        file.lock().map_err(io)?;
        Ok(ConversationLock { _file: file })
    }

    /// Appends a turn under the lock: the file is loaded again (another writer may have
    /// added turns since it was read), the turn pushed and the file saved.
    pub fn record(path: &Path, turn: Turn) -> Result<(), RefineError> {
        let _lock = Self::lock(path)?;
        let mut c = Self::load(path)?;
        c.push(turn);
        c.save(path)
    }

    /// Loads `path`; a missing file is an empty conversation, a corrupt one an error.
    pub fn load(path: &Path) -> Result<Conversation, RefineError> {
        let text = match std::fs::read_to_string(path) {
            Ok(t) => t,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
                return Ok(Conversation::default());
            }
            Err(source) => {
                return Err(RefineError::Io {
                    path: path.to_path_buf(),
                    source,
                });
            }
        };
        serde_json::from_str(&text).map_err(|e| RefineError::CorruptConversation {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })
    }

    /// Records a turn and makes its prompt the current one.
    pub fn push(&mut self, turn: Turn) {
        self.current_prompt = Some(turn.prompt.clone());
        self.turns.push(turn);
    }

    /// Saves atomically: a temporary file in the same directory, fsync, rename, fsync of
    /// the directory.
    pub fn save(&self, path: &Path) -> Result<(), RefineError> {
        let io = |p: &Path| {
            let p = p.to_path_buf();
            move |source| RefineError::Io { path: p, source }
        };
        let dir = path
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        std::fs::create_dir_all(dir).map_err(io(dir))?;
        let mut json = serde_json::to_string_pretty(self).expect("a conversation serialises");
        json.push('\n');
        atomic_file::write(path, json.as_bytes()).map_err(io(path))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_corrupt_file() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("sub/conversation.json");
        assert_eq!(Conversation::load(&path).unwrap(), Conversation::default());
        let mut c = Conversation::default();
        let r = Refinement {
            prompt: "a person walks forward".into(),
            closest_prompt_in_history: None,
            motion_history: vec!["a person walks forward".into()],
            backend: "embedded".into(),
        };
        c.push(Turn::new("walk forward", None, &r, None));
        c.save(&path).unwrap();
        let back = Conversation::load(&path).unwrap();
        assert_eq!(back, c);
        assert_eq!(
            back.current_prompt.as_deref(),
            Some("a person walks forward")
        );
        // No temporary files left behind.
        let names: Vec<_> = std::fs::read_dir(path.parent().unwrap())
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .collect();
        assert_eq!(names.len(), 1, "{names:?}");

        std::fs::write(&path, "{ not json").unwrap();
        let e = Conversation::load(&path).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("conversation.json") && msg.contains("corrupt"),
            "{msg}"
        );
        assert_eq!(std::fs::read_to_string(&path).unwrap(), "{ not json");
    }

    #[test]
    fn two_writers_lose_no_turns() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("conversation.json");
        let writer = |who: &'static str| {
            let path = path.clone();
            std::thread::spawn(move || {
                for k in 0..40 {
                    let r = Refinement {
                        prompt: format!("{who} {k}"),
                        closest_prompt_in_history: None,
                        motion_history: Vec::new(),
                        backend: "embedded".into(),
                    };
                    Conversation::record(&path, Turn::new(who, None, &r, None)).unwrap();
                }
            })
        };
        let (a, b) = (writer("a"), writer("b"));
        a.join().unwrap();
        b.join().unwrap();
        let c = Conversation::load(&path).unwrap();
        assert_eq!(c.turns.len(), 80, "every turn of both writers is kept");
        for who in ["a", "b"] {
            let mine: Vec<_> = c.turns.iter().filter(|t| t.command == who).collect();
            assert_eq!(mine.len(), 40);
            assert!(mine.windows(2).all(|w| {
                let n = |t: &Turn| t.prompt.rsplit(' ').next().unwrap().parse::<u32>().unwrap();
                n(w[0]) < n(w[1])
            }));
        }
        assert!(lock_path(&path).ends_with("conversation.json.lock"));
    }
}
