//! The skill library on disk: skills shipped in the repository (`skills/<name>/`) and
//! trained locally (run directories under the local skill root).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use crate::checkpoint;
use crate::error::Result;

/// One entry of `wia skills --json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SkillInfo {
    /// Name.
    pub name: String,
    /// Prompt.
    pub prompt: Option<String>,
    /// Checkpoint directory.
    pub path: String,
    /// Environment steps trained.
    pub steps: u64,
    /// `shipped` (in the repository) or `local`.
    pub origin: String,
    /// Last training metrics and the evaluation, if any.
    pub metrics: serde_json::Value,
}

/// The skill roots: `$WIA_SKILLS` or `./skills` (shipped with the repository),
/// `$WIA_LOCAL_SKILLS` or `~/.local/share/wia/skills` (trained locally).
pub fn default_roots() -> Vec<(PathBuf, &'static str)> {
    let shipped = std::env::var_os("WIA_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("skills"));
    let local = std::env::var_os("WIA_LOCAL_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            std::env::var_os("HOME")
                .map(PathBuf::from)
                .unwrap_or_default()
                .join(".local/share/wia/skills")
        });
    vec![(shipped, "shipped"), (local, "local")]
}

/// Lists skills under each root (a skill: a directory with a checkpoint manifest, or a run
/// directory with `latest`). Unreadable entries are skipped with a warning.
pub fn list(roots: &[(PathBuf, &str)]) -> Vec<SkillInfo> {
    let mut out = Vec::new();
    for (root, origin) in roots {
        let Ok(rd) = std::fs::read_dir(root) else {
            continue;
        };
        let mut dirs: Vec<PathBuf> = rd
            .filter_map(|e| Some(e.ok()?.path()))
            .filter(|p| p.is_dir())
            .collect();
        dirs.sort();
        for d in dirs {
            match info(&d, origin) {
                Ok(i) => out.push(i),
                Err(e) => tracing::debug!("skipping {}: {e}", d.display()),
            }
        }
    }
    out
}

/// Describes one skill directory.
pub fn info(dir: &Path, origin: &str) -> Result<SkillInfo> {
    let l = checkpoint::load(dir)?;
    let last = l.manifest.history.last().cloned();
    Ok(SkillInfo {
        name: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        prompt: l.manifest.prompt.clone(),
        path: l.dir.display().to_string(),
        steps: l.manifest.steps,
        origin: origin.to_owned(),
        metrics: serde_json::json!({ "training": last, "eval": l.manifest.eval, "wall_s": l.manifest.wall_s }),
    })
}

/// Finds a skill by name under the roots, or takes the argument as a path.
pub fn find(name_or_path: &str, roots: &[(PathBuf, &str)]) -> Option<PathBuf> {
    let p = Path::new(name_or_path);
    if p.is_dir() {
        return Some(p.to_path_buf());
    }
    roots
        .iter()
        .map(|(r, _)| r.join(name_or_path))
        .find(|d| d.is_dir())
}
