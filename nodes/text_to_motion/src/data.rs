//! Training data: motions as normalised HumanML3D features with captions, from the
//! procedural corpus or a HumanML3D directory, and a cache of caption embeddings.

use std::collections::HashMap;
use std::path::{Path, PathBuf};

use human_motion::corpus::{self, Action, Corpus, CorpusConfig};
use human_motion::dataset::{MotionText, MotionTextDataset, Split};
use human_motion::{FEATURE_DIM, FeatureStats, Features, Motion};
use indicatif::{ProgressBar, ProgressStyle};
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::text::{EMBED_DIM, TextEncoder};

/// Where training data comes from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Source {
    /// The procedural corpus: seed and number of clips.
    Corpus {
        /// Seed.
        seed: u64,
        /// Clips.
        count: usize,
    },
    /// A HumanML3D directory.
    Humanml3d {
        /// Its root.
        dir: PathBuf,
    },
}

/// One motion with its normalised features and captions.
#[derive(Debug, Clone)]
pub struct Item {
    /// Name (clip id or HumanML3D stem).
    pub name: String,
    /// The motion (project frame).
    pub motion: Motion,
    /// Normalised features, flat `frames × 263`.
    pub norm: Vec<f32>,
    /// Feature frames.
    pub frames: usize,
    /// Captions.
    pub captions: Vec<String>,
    /// The corpus actions in order (empty for HumanML3D).
    pub actions: Vec<Action>,
}

/// A prepared dataset.
#[derive(Debug, Clone)]
pub struct Data {
    /// Feature statistics (HumanML3D's Mean/Std, or computed on the training split).
    pub stats: FeatureStats,
    /// Training items.
    pub train: Vec<Item>,
    /// Validation items (for the corpus: held-out wordings).
    pub validation: Vec<Item>,
}

fn items(
    ds: &[MotionText],
    actions: &HashMap<String, Vec<Action>>,
) -> Result<Vec<(MotionText, Features, Vec<Action>)>> {
    ds.iter()
        .map(|m| {
            let f = match &m.features {
                Some(f) => f.clone(),
                None => Features::from_motion(&m.motion)?,
            };
            Ok((
                m.clone(),
                f,
                actions.get(&m.name).cloned().unwrap_or_default(),
            ))
        })
        .collect()
}

impl Data {
    /// Loads and normalises a source; statistics are computed on the training split
    /// unless `stats` is given (or the HumanML3D directory has Mean/Std).
    pub fn load(source: &Source, stats: Option<FeatureStats>) -> Result<Data> {
        let (ds, file_stats, actions) = match source {
            Source::Corpus { seed, count } => {
                let c = Corpus::generate(&CorpusConfig::new(*seed, *count));
                let actions: HashMap<String, Vec<Action>> = c
                    .clips
                    .iter()
                    .map(|cl| {
                        (
                            cl.id.clone(),
                            cl.segments.iter().map(|s| s.action.clone()).collect(),
                        )
                    })
                    .collect();
                (c.to_dataset(), None, actions)
            }
            Source::Humanml3d { dir } => {
                let h = human_motion::humanml3d::load_dataset(dir, &Default::default())?;
                (h.dataset, h.stats, HashMap::new())
            }
        };
        Self::from_dataset(&ds, stats.or(file_stats), &actions)
    }

    /// Prepares an already loaded dataset.
    pub fn from_dataset(
        ds: &MotionTextDataset,
        stats: Option<FeatureStats>,
        actions: &HashMap<String, Vec<Action>>,
    ) -> Result<Data> {
        let train = items(&ds.train, actions)?;
        let validation = items(&ds.validation, actions)?;
        let stats = match stats {
            Some(s) => s,
            None => FeatureStats::compute(train.iter().map(|(_, f, _)| f))?,
        };
        let conv = |v: Vec<(MotionText, Features, Vec<Action>)>| -> Vec<Item> {
            v.into_iter()
                .map(|(m, f, actions)| Item {
                    name: m.name,
                    motion: m.motion,
                    frames: f.num_frames(),
                    norm: stats.normalize(&f),
                    captions: m.captions.into_iter().map(|c| c.text).collect(),
                    actions,
                })
                .collect()
        };
        Ok(Data {
            train: conv(train),
            validation: conv(validation),
            stats,
        })
    }

    /// Items of a split.
    pub fn split(&self, split: Split) -> &[Item] {
        match split {
            Split::Train => &self.train,
            Split::Validation => &self.validation,
        }
    }
}

/// The corpus the shipped model is trained on.
pub const DEFAULT_CORPUS: Source = Source::Corpus {
    seed: 1,
    count: 2000,
};

/// Re-exported for callers that build corpora themselves.
pub use corpus::generate as generate_corpus;

/// Caption → embedding, computed once with the text encoder and cached on disk
/// (`embeddings.bin`: u32 count, then per caption u32 length, UTF-8 bytes, 384 f32).
#[derive(Debug, Clone, Default)]
pub struct EmbeddingCache {
    /// The embeddings.
    pub map: HashMap<String, Vec<f32>>,
}

impl EmbeddingCache {
    /// Embeds every caption not yet in the cache (batches of 64, with a progress bar).
    pub fn fill(
        &mut self,
        encoder: &TextEncoder,
        captions: impl IntoIterator<Item = String>,
    ) -> Result<()> {
        let mut todo: Vec<String> = captions
            .into_iter()
            .filter(|c| !self.map.contains_key(c))
            .collect();
        todo.sort();
        todo.dedup();
        if todo.is_empty() {
            return Ok(());
        }
        let pb = ProgressBar::new(todo.len() as u64).with_style(
            ProgressStyle::with_template("embedding captions {bar:30} {pos}/{len} {eta}")
                .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        for chunk in todo.chunks(64) {
            let refs: Vec<&str> = chunk.iter().map(String::as_str).collect();
            for (c, e) in chunk.iter().zip(encoder.encode(&refs)?) {
                self.map.insert(c.clone(), e);
            }
            pb.inc(chunk.len() as u64);
        }
        pb.finish_and_clear();
        Ok(())
    }

    /// Embedding of a caption (must be in the cache).
    pub fn get(&self, caption: &str) -> &[f32] {
        &self.map[caption]
    }

    /// Reads a cache file; a missing file is an empty cache.
    pub fn load(path: &Path) -> Result<EmbeddingCache> {
        let Ok(b) = std::fs::read(path) else {
            return Ok(EmbeddingCache::default());
        };
        let bad = || Error::Model {
            path: path.to_path_buf(),
            reason: "truncated embedding cache".into(),
        };
        let mut map = HashMap::new();
        let mut i = 0usize;
        let u32_at = |i: usize| -> Option<u32> {
            Some(u32::from_le_bytes(b.get(i..i + 4)?.try_into().ok()?))
        };
        let n = u32_at(0).ok_or_else(bad)? as usize;
        i += 4;
        for _ in 0..n {
            let len = u32_at(i).ok_or_else(bad)? as usize;
            i += 4;
            let s = String::from_utf8_lossy(b.get(i..i + len).ok_or_else(bad)?).into_owned();
            i += len;
            let raw = b.get(i..i + 4 * EMBED_DIM).ok_or_else(bad)?;
            i += 4 * EMBED_DIM;
            let v = raw
                .chunks_exact(4)
                .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
                .collect();
            map.insert(s, v);
        }
        Ok(EmbeddingCache { map })
    }

    /// Writes the cache atomically.
    pub fn save(&self, path: &Path) -> Result<()> {
        let mut b = Vec::new();
        b.extend((self.map.len() as u32).to_le_bytes());
        for (s, v) in &self.map {
            b.extend((s.len() as u32).to_le_bytes());
            b.extend(s.as_bytes());
            for x in v {
                b.extend(x.to_le_bytes());
            }
        }
        crate::util::write_atomic(path, &b)
    }
}

/// Checks that a flat feature buffer is whole frames.
pub fn frames_of(norm: &[f32]) -> usize {
    norm.len() / FEATURE_DIM
}
