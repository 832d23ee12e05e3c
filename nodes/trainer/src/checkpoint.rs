//! Checkpoints: networks and optimiser states as burn records (burnpack), the training
//! state (normalisers, RNG, learning rate, counters) and a JSON manifest.
//!
//! A run directory holds `checkpoints/<iteration>/` and a `latest` file naming the newest.
//! Each checkpoint is written into a temporary directory, fsynced and renamed into place,
//! then `latest` is replaced the same way: a run killed at any moment leaves the previous
//! checkpoint intact. A shipped skill is a checkpoint directory without optimiser files.

use std::fs;
use std::io::Write;
use std::path::{Path, PathBuf};

use burn::module::Module;
use burn::optim::ModuleOptimizer;
use serde::{Deserialize, Serialize};

use crate::amp::Amp;
use crate::config::TrainConfig;
use crate::error::{Result, TrainError, io_err};
use crate::metrics::IterationMetrics;
use crate::normalizer::Normalizer;
use crate::ppo::Ppo;

/// Files of a checkpoint.
pub const POLICY: &str = "policy.bpk";
/// Discriminator weights.
pub const DISC: &str = "discriminator.bpk";
/// Learner optimiser state.
pub const POLICY_OPTIM: &str = "policy_optim.bpk";
/// Discriminator optimiser state.
pub const DISC_OPTIM: &str = "discriminator_optim.bpk";
/// Training state.
pub const STATE: &str = "state.json";
/// Manifest (the catalogue reads it too).
pub const MANIFEST: &str = skill_catalogue::MANIFEST;

/// What a checkpoint is: the JSON manifest.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Manifest {
    /// Skill name (directory name when shipped).
    pub name: String,
    /// The text prompt.
    pub prompt: Option<String>,
    /// The robot (URDF name).
    pub robot: String,
    /// Reference motion file, as given.
    pub reference: String,
    /// SHA-256 of the reference motion file.
    pub reference_sha256: String,
    /// Environment steps trained (this run and its resumes, not the parent's).
    pub steps: u64,
    /// Iterations.
    pub iterations: u64,
    /// Wall time of training (s).
    pub wall_s: f64,
    /// Checkpoint this run was warm-started from.
    pub parent: Option<String>,
    /// Per-iteration metrics.
    pub history: Vec<IterationMetrics>,
    /// Last evaluation (`wia eval`), if any.
    pub eval: Option<serde_json::Value>,
    /// Settings.
    pub config: TrainConfig,
}

/// Generator state (rand_chacha's seed, stream and word position).
#[derive(Clone, Debug, Serialize, Deserialize, PartialEq)]
pub struct RngState {
    /// Seed (hex).
    pub seed: String,
    /// Stream.
    pub stream: u64,
    /// Word position (decimal, u128).
    pub word_pos: String,
}

impl RngState {
    /// Captures a generator.
    pub fn capture(r: &rand_chacha::ChaCha8Rng) -> Self {
        Self {
            seed: crate::reference::hex(&r.get_seed()),
            stream: r.get_stream(),
            word_pos: r.get_word_pos().to_string(),
        }
    }

    /// Rebuilds the generator.
    pub fn restore(&self) -> Option<rand_chacha::ChaCha8Rng> {
        use rand::SeedableRng;
        let mut seed = [0u8; 32];
        if self.seed.len() != 64 {
            return None;
        }
        for (k, b) in seed.iter_mut().enumerate() {
            *b = u8::from_str_radix(&self.seed[2 * k..2 * k + 2], 16).ok()?;
        }
        let mut r = rand_chacha::ChaCha8Rng::from_seed(seed);
        r.set_stream(self.stream);
        r.set_word_pos(self.word_pos.parse().ok()?);
        Some(r)
    }
}

/// Everything besides the networks needed to continue a run.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrainState {
    /// Policy observation normaliser.
    pub obs_norm: Normalizer,
    /// Discriminator state normaliser.
    pub disc_norm: Normalizer,
    /// Learner generator.
    pub rng: RngState,
    /// Learning rate.
    pub lr: f64,
    /// Seed of the environment batch at the next (re)start.
    pub env_seed: u64,
    /// Scale of the assistive wrench at the next (re)start (absent in runs without one).
    #[serde(default)]
    pub assist_scale: Option<f64>,
}

/// A loaded checkpoint.
pub struct Loaded {
    /// Where it was read from.
    pub dir: PathBuf,
    /// Manifest.
    pub manifest: Manifest,
    /// Training state.
    pub state: TrainState,
}

impl Loaded {
    /// The reference motion it trained on: `given`, else the manifest's path when it is a
    /// file (runs store it absolute; older runs and skills relative to where they started),
    /// else the copy stored with it (`reference.ref.json`, as skills have).
    pub fn reference_path(&self, given: Option<&Path>) -> PathBuf {
        if let Some(p) = given {
            return p.to_path_buf();
        }
        let p = PathBuf::from(&self.manifest.reference);
        if p.is_file() {
            p
        } else {
            self.dir.join("reference.ref.json")
        }
    }
}

/// Resolves a run directory (through `latest`) or a checkpoint directory
/// ([`skill_catalogue::resolve`]).
pub fn resolve(path: &Path) -> Result<PathBuf> {
    skill_catalogue::resolve(path).map_err(|e| match e {
        skill_catalogue::CatalogueError::NotASkill { path, why } => {
            TrainError::Checkpoint { path, why }
        }
    })
}

/// Moves directory `from` to `to`, replacing what is there by rename-aside (the old one is
/// removed only once the new one is in place, so a kill in between loses neither).
pub fn replace_dir(from: &Path, to: &Path) -> Result<()> {
    let aside = to.with_file_name(format!(
        ".{}.old",
        to.file_name()
            .map(|n| n.to_string_lossy())
            .unwrap_or_default()
    ));
    if aside.exists() {
        fs::remove_dir_all(&aside).map_err(io_err(&aside))?;
    }
    if to.exists() {
        fs::rename(to, &aside).map_err(io_err(to))?;
    }
    if let Err(e) = fs::rename(from, to) {
        // Put the old one back: the caller keeps what it had.
        if aside.exists() {
            let _ = fs::rename(&aside, to);
        }
        return Err(io_err(to)(e));
    }
    if aside.exists() {
        fs::remove_dir_all(&aside).map_err(io_err(&aside))?;
    }
    Ok(())
}

fn bad(path: &Path, why: String) -> TrainError {
    TrainError::Checkpoint {
        path: path.display().to_string(),
        why,
    }
}

/// Reads manifest and state of a checkpoint (networks: [`load_networks`]).
pub fn load(path: &Path) -> Result<Loaded> {
    let dir = resolve(path)?;
    let read = |f: &str| -> Result<String> {
        let p = dir.join(f);
        fs::read_to_string(&p).map_err(|e| bad(&dir, format!("{f}: {e}")))
    };
    let manifest: Manifest = serde_json::from_str(&read(MANIFEST)?)
        .map_err(|e| bad(&dir, format!("{MANIFEST}: {e}")))?;
    let state: TrainState =
        serde_json::from_str(&read(STATE)?).map_err(|e| bad(&dir, format!("{STATE}: {e}")))?;
    Ok(Loaded {
        dir,
        manifest,
        state,
    })
}

/// Loads weights into `ppo` and `amp`; with `optimizers`, also their optimiser states
/// (resume), otherwise the optimisers are left fresh (warm start).
pub fn load_networks(dir: &Path, ppo: &mut Ppo, amp: &mut Amp, optimizers: bool) -> Result<()> {
    let load_module = |file: &str| -> Result<burn::store::ModuleRecord> {
        let p = dir.join(file);
        if !p.is_file() {
            return Err(bad(dir, format!("{file} is missing")));
        }
        burn::store::ModuleRecord::load(&p).map_err(|e| bad(dir, format!("{file}: {e}")))
    };
    let rec = load_module(POLICY)?;
    ppo.model = ppo
        .model
        .clone()
        .try_load_record(rec)
        .map_err(|e| bad(dir, format!("{POLICY}: {e}")))?;
    let rec = load_module(DISC)?;
    amp.disc = amp
        .disc
        .clone()
        .try_load_record(rec)
        .map_err(|e| bad(dir, format!("{DISC}: {e}")))?;
    if optimizers {
        ppo.optim = load_optim(dir, POLICY_OPTIM, ppo.optim.clone())?;
        amp.optim = load_optim(dir, DISC_OPTIM, amp.optim.clone())?;
    }
    Ok(())
}

fn load_optim(dir: &Path, file: &str, fresh: ModuleOptimizer) -> Result<ModuleOptimizer> {
    let p = dir.join(file);
    if !p.is_file() {
        return Err(bad(dir, format!("{file} is missing (needed to resume)")));
    }
    fresh.load(&p).map_err(|e| bad(dir, format!("{file}: {e}")))
}

/// Writes a checkpoint atomically into `run/checkpoints/<iteration>` and points `latest` at
/// it; keeps the newest `keep` checkpoints. Returns its directory.
pub fn save(
    run: &Path,
    manifest: &Manifest,
    state: &TrainState,
    ppo: &Ppo,
    amp: &Amp,
    keep: usize,
) -> Result<PathBuf> {
    let root = run.join("checkpoints");
    fs::create_dir_all(&root).map_err(io_err(&root))?;
    let name = format!("{:08}", manifest.iterations);
    let tmp = root.join(format!(".{name}.tmp"));
    if tmp.exists() {
        fs::remove_dir_all(&tmp).map_err(io_err(&tmp))?;
    }
    write_dir(&tmp, manifest, state, ppo, amp, true)?;
    let dst = root.join(&name);
    replace_dir(&tmp, &dst)?;
    write_atomic(&run.join("latest"), name.as_bytes())?;
    // Prune older checkpoints.
    let mut all: Vec<String> = fs::read_dir(&root)
        .map_err(io_err(&root))?
        .filter_map(|e| e.ok()?.file_name().into_string().ok())
        .filter(|n| !n.starts_with('.'))
        .collect();
    all.sort();
    if all.len() > keep {
        for old in &all[..all.len() - keep] {
            let _ = fs::remove_dir_all(root.join(old));
        }
    }
    Ok(dst)
}

/// Writes all checkpoint files into `dir` (created), each fsynced.
pub fn write_dir(
    dir: &Path,
    manifest: &Manifest,
    state: &TrainState,
    ppo: &Ppo,
    amp: &Amp,
    optimizers: bool,
) -> Result<()> {
    fs::create_dir_all(dir).map_err(io_err(dir))?;
    let rec = |e: burn::store::RecordError| bad(dir, e.to_string());
    ppo.model.clone().save_file(dir.join(POLICY)).map_err(rec)?;
    amp.disc.clone().save_file(dir.join(DISC)).map_err(rec)?;
    if optimizers {
        ppo.optim.save(dir.join(POLICY_OPTIM)).map_err(rec)?;
        amp.optim.save(dir.join(DISC_OPTIM)).map_err(rec)?;
    }
    let j = |v: &dyn erased::Json| v.to_json();
    write_file(&dir.join(STATE), j(state).as_bytes())?;
    write_file(&dir.join(MANIFEST), j(manifest).as_bytes())?;
    for f in [POLICY, DISC] {
        sync(&dir.join(f))?;
    }
    if let Ok(d) = fs::File::open(dir) {
        let _ = d.sync_all();
    }
    Ok(())
}

mod erased {
    /// Pretty JSON of a serialisable value.
    pub trait Json {
        fn to_json(&self) -> String;
    }
    impl<T: serde::Serialize> Json for T {
        fn to_json(&self) -> String {
            serde_json::to_string_pretty(self).expect("serialisable")
        }
    }
}

fn sync(p: &Path) -> Result<()> {
    fs::File::open(p)
        .and_then(|f| f.sync_all())
        .map_err(io_err(p))
}

fn write_file(p: &Path, bytes: &[u8]) -> Result<()> {
    let mut f = fs::File::create(p).map_err(io_err(p))?;
    f.write_all(bytes).map_err(io_err(p))?;
    f.sync_all().map_err(io_err(p))
}

/// Replaces a file atomically and durably (`atomic_file::write`).
pub fn write_atomic(p: &Path, bytes: &[u8]) -> Result<()> {
    atomic_file::write(p, bytes).map_err(io_err(p))
}
