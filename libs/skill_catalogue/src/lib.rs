//! The skill library on disk: skills shipped in the repository (`skills/<name>/`) and
//! trained locally (run directories under the local skill root), how a skill or run
//! directory resolves to its checkpoint, and what each says about itself. It reads
//! manifests as JSON, so crates that only list or find skills (the refiner, the policy
//! runner, the command line) need neither the learner nor the physics.

use std::fs;
use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

/// A checkpoint directory's manifest (what it is, how it was trained, its evaluation).
pub const MANIFEST: &str = "manifest.json";

/// Why a directory is not a skill.
#[derive(Debug, thiserror::Error)]
pub enum CatalogueError {
    /// Not a checkpoint, not a run, or its manifest is unreadable.
    #[error("{path}: {why}")]
    NotASkill {
        /// The directory or file.
        path: String,
        /// What is wrong with it.
        why: String,
    },
}

fn not_a_skill(path: &Path, why: String) -> CatalogueError {
    CatalogueError::NotASkill {
        path: path.display().to_string(),
        why,
    }
}

/// Resolves a run directory (through `latest`) or a checkpoint directory to the checkpoint.
pub fn resolve(path: &Path) -> Result<PathBuf, CatalogueError> {
    if path.join(MANIFEST).is_file() {
        return Ok(path.to_path_buf());
    }
    let latest = path.join("latest");
    let named = fs::read_to_string(&latest)
        .ok()
        .map(|name| path.join("checkpoints").join(name.trim()));
    if let Some(dir) = &named
        && dir.join(MANIFEST).is_file()
    {
        return Ok(dir.clone());
    }
    // A run killed between writing a checkpoint and naming it (or a damaged `latest`)
    // resumes from its newest complete checkpoint instead of not at all.
    if let Some(dir) = newest_complete(&path.join("checkpoints")) {
        tracing::warn!(
            run = %path.display(),
            checkpoint = %dir.display(),
            "`latest` is missing or names no checkpoint; using the newest complete one"
        );
        return Ok(dir);
    }
    Err(not_a_skill(
        path,
        match named {
            Some(dir) => format!("latest names {} which has no manifest", dir.display()),
            None => "neither a checkpoint (manifest.json) nor a run directory (latest)".into(),
        },
    ))
}

/// The checkpoint with the highest number under `root` that has its manifest (written last).
fn newest_complete(root: &Path) -> Option<PathBuf> {
    let mut names: Vec<String> = fs::read_dir(root)
        .ok()?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| !n.is_empty() && n.bytes().all(|b| b.is_ascii_digit()))
        .filter(|n| root.join(n).join(MANIFEST).is_file())
        .collect();
    names.sort();
    names.pop().map(|n| root.join(n))
}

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

/// The user's home directory (`$HOME`, or the current directory when it is unset).
pub fn home() -> PathBuf {
    std::env::var_os("HOME")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."))
}

/// Where the project keeps the user's data: `~/.local/share/wia` (local skills, the
/// conversation).
pub fn data_dir() -> PathBuf {
    home().join(".local/share/wia")
}

/// The root of locally trained skills: `$WIA_LOCAL_SKILLS` or `~/.local/share/wia/skills`.
pub fn local_root() -> PathBuf {
    std::env::var_os("WIA_LOCAL_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| data_dir().join("skills"))
}

/// The skill roots: `$WIA_SKILLS` or `./skills` (shipped with the repository), and
/// [`local_root`] (trained locally).
pub fn default_roots() -> Vec<(PathBuf, &'static str)> {
    let shipped = std::env::var_os("WIA_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("skills"));
    vec![(shipped, "shipped"), (local_root(), "local")]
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

/// Describes one skill directory (a checkpoint, or a run directory through `latest`) from
/// its manifest.
pub fn info(dir: &Path, origin: &str) -> Result<SkillInfo, CatalogueError> {
    let checkpoint = resolve(dir)?;
    let path = checkpoint.join(MANIFEST);
    let text = fs::read_to_string(&path).map_err(|e| not_a_skill(&path, e.to_string()))?;
    let m: Manifest = serde_json::from_str(&text).map_err(|e| not_a_skill(&path, e.to_string()))?;
    Ok(SkillInfo {
        name: dir
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default(),
        prompt: m.prompt,
        path: checkpoint.display().to_string(),
        steps: m.steps,
        origin: origin.to_owned(),
        metrics: serde_json::json!({ "training": m.history.last(), "eval": m.eval, "wall_s": m.wall_s }),
    })
}

/// The fields of a checkpoint manifest the catalogue reads (the trainer writes the whole).
#[derive(Deserialize)]
struct Manifest {
    prompt: Option<String>,
    steps: u64,
    #[serde(default)]
    wall_s: f64,
    #[serde(default)]
    history: Vec<serde_json::Value>,
    #[serde(default)]
    eval: Option<serde_json::Value>,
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
) -> Result<PathBuf, ConfinedSkillError> {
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
pub fn confine(path: &Path, roots: &[&Path]) -> Result<PathBuf, ConfinedSkillError> {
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
    fn the_shipped_skills_are_listed_from_their_manifests() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../skills");
        let list = list(&[(root.clone(), "shipped")]);
        let names: Vec<&str> = list.iter().map(|s| s.name.as_str()).collect();
        for skill in [
            "raise_right_hand",
            "wave_to_a_friend",
            "walk_forward",
            "hop_forward",
        ] {
            assert!(names.contains(&skill), "{skill} missing from {names:?}");
        }
        for s in &list {
            assert!(s.steps > 0 && s.origin == "shipped", "{s:?}");
            assert!(Path::new(&s.path).join(MANIFEST).is_file());
        }
        let e = info(&root, "shipped").unwrap_err();
        assert!(e.to_string().contains("neither a checkpoint"), "{e}");
    }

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
