//! The skill library as the refiner's history: prompts of trained skills and the
//! checkpoint directories that warm-start training from them.

use std::path::PathBuf;

use skill_catalogue::SkillInfo;

pub use skill_catalogue::default_roots;

/// One history entry: a trained skill's prompt and checkpoint directory.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct HistoryEntry {
    /// The prompt the skill was trained for.
    pub prompt: String,
    /// The checkpoint directory (the skill's directory).
    pub checkpoint: PathBuf,
    /// The skill's name.
    pub name: String,
}

/// History entries for the skills that have a prompt, in order; a prompt that appears
/// twice keeps its first skill (shipped before local).
pub fn history_from_skills(skills: &[SkillInfo]) -> Vec<HistoryEntry> {
    let mut out: Vec<HistoryEntry> = Vec::new();
    for s in skills {
        let Some(p) = s.prompt.as_deref().map(str::trim).filter(|p| !p.is_empty()) else {
            continue;
        };
        if out.iter().any(|e| e.prompt == p) {
            continue;
        }
        out.push(HistoryEntry {
            prompt: p.to_string(),
            checkpoint: PathBuf::from(&s.path),
            name: s.name.clone(),
        });
    }
    out
}

/// The prompts of history entries.
pub fn prompts(entries: &[HistoryEntry]) -> Vec<String> {
    entries.iter().map(|e| e.prompt.clone()).collect()
}

/// The checkpoint of the entry whose prompt is `prompt`.
pub fn checkpoint_for<'a>(entries: &'a [HistoryEntry], prompt: &str) -> Option<&'a HistoryEntry> {
    entries.iter().find(|e| e.prompt == prompt)
}

/// Reads the skill library under `roots`.
pub fn load(roots: &[(PathBuf, &str)]) -> Vec<HistoryEntry> {
    history_from_skills(&skill_catalogue::list(roots))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_skill_is_history() {
        let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../skills");
        let h = load(&[(root, "shipped")]);
        let e = checkpoint_for(&h, "stand still and raise your right hand").expect("shipped skill");
        assert_eq!(e.name, "raise_right_hand");
        assert!(e.checkpoint.join("manifest.json").is_file());
    }
}
