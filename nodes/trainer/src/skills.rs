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

/// Why a skill named in a message was not found inside the allowed roots.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum ConfinedSkillError {
    /// Neither a skill name under the roots nor an existing directory.
    #[error("no skill '{0}' in the skill roots")]
    Unknown(String),
    /// An existing file or directory outside every allowed root.
    #[error("'{path}' is outside the allowed skill roots ({roots}); refused")]
    Outside { path: String, roots: String },
}

/// As [`find`], for names that arrive from the network: the skill must lie inside one of
/// `roots` once symbolic links and `..` are resolved.
pub fn find_within(
    name_or_path: &str,
    roots: &[(PathBuf, &str)],
) -> std::result::Result<PathBuf, ConfinedSkillError> {
    let dir = find(name_or_path, roots)
        .ok_or_else(|| ConfinedSkillError::Unknown(name_or_path.into()))?;
    let dirs: Vec<&Path> = roots.iter().map(|(r, _)| r.as_path()).collect();
    confine(&dir, &dirs).map_err(|e| match e {
        ConfinedSkillError::Outside { roots, .. } => ConfinedSkillError::Outside {
            path: name_or_path.into(),
            roots,
        },
        other => other,
    })
}

/// `path` resolved (links, `..`) if it exists strictly inside one of `roots`; an error that
/// names it and the roots otherwise.
pub fn confine(path: &Path, roots: &[&Path]) -> std::result::Result<PathBuf, ConfinedSkillError> {
    let real = path
        .canonicalize()
        .map_err(|_| ConfinedSkillError::Unknown(path.display().to_string()))?;
    let inside = roots
        .iter()
        .filter_map(|r| r.canonicalize().ok())
        .any(|r| real.starts_with(&r) && real != r);
    if inside {
        Ok(real)
    } else {
        Err(ConfinedSkillError::Outside {
            path: path.display().to_string(),
            roots: roots
                .iter()
                .map(|r| r.display().to_string())
                .collect::<Vec<_>>()
                .join(", "),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_skill_named_from_the_network_must_lie_inside_a_root() {
        let tmp = tempfile::tempdir().unwrap();
        let root = tmp.path().join("skills");
        let other = tmp.path().join("elsewhere");
        std::fs::create_dir_all(root.join("walk")).unwrap();
        std::fs::create_dir_all(&other).unwrap();
        let roots = vec![(root.clone(), "shipped")];
        let by_name = find_within("walk", &roots).unwrap();
        assert_eq!(by_name, root.join("walk").canonicalize().unwrap());
        let by_path = find_within(root.join("walk").to_str().unwrap(), &roots).unwrap();
        assert_eq!(by_path, by_name);
        for bad in [
            other.to_str().unwrap().to_string(),
            root.join("walk/../../elsewhere").display().to_string(),
            "../elsewhere".to_string(),
            "/".to_string(),
            root.display().to_string(),
        ] {
            let e = find_within(&bad, &roots).unwrap_err();
            assert!(
                matches!(e, ConfinedSkillError::Outside { .. }),
                "{bad}: {e}"
            );
        }
        assert_eq!(
            find_within("nope", &roots).unwrap_err(),
            ConfinedSkillError::Unknown("nope".into())
        );
    }
}
