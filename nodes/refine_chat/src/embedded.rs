//! The embedded (offline, deterministic) refiner: the rules of [`crate::intent`] update
//! the prompt; the closest prompt in the history is the most similar eligible one by
//! MiniLM sentence-embedding cosine, if that similarity reaches a threshold tuned on the
//! development dialogues. A history prompt is eligible when its (first) skill is
//! compatible with the new prompt's: the same family of motion (gaits, jumps, arm
//! gestures on a standing base, kicks, turns, squats), so "walk fast" may warm-start
//! from "walk slow", "wave to a friend" from "raise your right hand", never "jump" from
//! "walk". Prompts that name no known skill are eligible only at a similarity of at
//! least [`UNKNOWN_SKILL_MIN`].

use std::collections::HashMap;
use std::path::Path;

use burn::tensor::Device;
use human_motion::corpus::Skill;
use text_to_motion::text::{TextEncoder, cosine};

use crate::intent::{Intent, refine_prompt};
use crate::{RefineError, Refinement, Refiner, history_with};

/// The similarity threshold, tuned on the dev split of `data/dialogues.json` (see
/// [`crate::eval::tune_threshold`]: the middle of the best range, 0.00..0.48, measured).
pub const DEFAULT_THRESHOLD: f32 = 0.24;
/// Least similarity for a prompt whose skill is unknown (either side).
pub const UNKNOWN_SKILL_MIN: f32 = 0.8;

/// Families of motion that may warm-start each other.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Family {
    /// Walking, running, stepping sideways.
    Gait,
    /// Hops, jumps, celebrating with hops.
    Jump,
    /// Arm gestures on a standing base (raise hand(s), wave) and standing still.
    Arms,
    /// Kicks.
    Kick,
    /// Turning on the spot.
    Turn,
    /// Squats.
    Squat,
}

/// The family of a skill.
pub fn family(skill: Skill) -> Family {
    use Skill::*;
    match skill {
        WalkForward | WalkBackward | Run | SideStep => Family::Gait,
        HopForward | JumpInPlace | Celebrate => Family::Jump,
        RaiseHand | BothHandsUp | Wave | StandStill => Family::Arms,
        Kick => Family::Kick,
        TurnAround => Family::Turn,
        Squat => Family::Squat,
    }
}

/// Whether a skill trained for `b` may warm-start `a`: the same family, except that
/// running pairs only with walking forward (speed changes continuously from one to the
/// other; running and walking backward or sideways have little in common).
pub fn compatible(a: Skill, b: Skill) -> bool {
    let run_ok =
        |x: Skill, y: Skill| x != Skill::Run || matches!(y, Skill::Run | Skill::WalkForward);
    family(a) == family(b) && run_ok(a, b) && run_ok(b, a)
}

/// A history prompt scored against a new prompt.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// The history prompt.
    pub prompt: String,
    /// Cosine similarity of the sentence embeddings.
    pub cosine: f32,
    /// Skill compatibility; `None` when either prompt names no known skill.
    pub compatible: Option<bool>,
}

impl Candidate {
    /// Whether the candidate may be chosen at `threshold`.
    pub fn eligible(&self, threshold: f32) -> bool {
        match self.compatible {
            Some(true) => self.cosine >= threshold,
            Some(false) => false,
            None => self.cosine >= threshold.max(UNKNOWN_SKILL_MIN),
        }
    }
}

/// The most similar eligible candidate at `threshold` (the first on ties).
pub fn choose(candidates: &[Candidate], threshold: f32) -> Option<&Candidate> {
    candidates
        .iter()
        .filter(|c| c.eligible(threshold))
        .fold(None, |best: Option<&Candidate>, c| match best {
            Some(b) if b.cosine >= c.cosine => Some(b),
            _ => Some(c),
        })
}

/// Sentence similarity with MiniLM, caching embeddings.
pub struct Similarity {
    encoder: TextEncoder,
    cache: HashMap<String, Vec<f32>>,
}

impl std::fmt::Debug for Similarity {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Similarity")
            .field("cached", &self.cache.len())
            .finish_non_exhaustive()
    }
}

impl Similarity {
    /// Loads all-MiniLM-L6-v2 from `dir` (`None`: `$WIA_TEXT_ENCODER_DIR` or
    /// `~/.cache/wia/all-MiniLM-L6-v2`). A missing file is an error that names it and
    /// `scripts/fetch-text-encoder.sh`.
    pub fn load(dir: Option<&Path>) -> Result<Similarity, RefineError> {
        let device = Device::flex();
        let encoder = match dir {
            Some(d) => TextEncoder::load(d, &device)?,
            None => TextEncoder::load_default(&device)?,
        };
        Ok(Similarity {
            encoder,
            cache: HashMap::new(),
        })
    }

    fn embed(&mut self, texts: &[&str]) -> Result<Vec<Vec<f32>>, RefineError> {
        let missing: Vec<&str> = texts
            .iter()
            .copied()
            .filter(|t| !self.cache.contains_key(*t))
            .collect();
        if !missing.is_empty() {
            let e = self.encoder.encode(&missing)?;
            for (t, v) in missing.iter().zip(e) {
                self.cache.insert((*t).to_string(), v);
            }
        }
        Ok(texts.iter().map(|t| self.cache[*t].clone()).collect())
    }

    /// Cosine similarity of two texts.
    pub fn cosine(&mut self, a: &str, b: &str) -> Result<f32, RefineError> {
        let e = self.embed(&[a, b])?;
        Ok(cosine(&e[0], &e[1]))
    }

    /// Every history prompt scored against `prompt`.
    pub fn candidates(
        &mut self,
        prompt: &str,
        history: &[String],
    ) -> Result<Vec<Candidate>, RefineError> {
        if history.is_empty() {
            return Ok(Vec::new());
        }
        // Prompts the rules understand are compared in their canonical wording ("wave
        // to a friend" → "a person waves to a friend with the right hand"), so that
        // phrasing does not outweigh content.
        let parsed: Vec<Option<Intent>> = std::iter::once(prompt)
            .chain(history.iter().map(String::as_str))
            .map(Intent::parse)
            .collect();
        let canonical: Vec<String> = parsed
            .iter()
            .zip(std::iter::once(prompt).chain(history.iter().map(String::as_str)))
            .map(|(i, t)| i.as_ref().map_or_else(|| t.to_string(), Intent::render))
            .collect();
        let mut texts: Vec<&str> = canonical.iter().map(String::as_str).collect();
        texts.push(prompt);
        texts.extend(history.iter().map(String::as_str));
        let e = self.embed(&texts)?;
        let n = history.len() + 1;
        // The better of the canonical and the literal wording.
        let sim = |k: usize| cosine(&e[0], &e[k]).max(cosine(&e[n], &e[n + k]));
        let first = |i: &Option<Intent>| i.as_ref().map(|i| i.parts[0].skill);
        let skill = first(&parsed[0]);
        Ok(history
            .iter()
            .enumerate()
            .map(|(k, h)| Candidate {
                prompt: h.clone(),
                cosine: sim(k + 1),
                compatible: match (skill, first(&parsed[k + 1])) {
                    (Some(a), Some(b)) => Some(compatible(a, b)),
                    _ => None,
                },
            })
            .collect())
    }
}

/// The embedded refiner.
#[derive(Debug)]
pub struct EmbeddedRefiner {
    similarity: Similarity,
    threshold: f32,
}

impl EmbeddedRefiner {
    /// With the text encoder from `dir` (`None`: the default directory) and
    /// [`DEFAULT_THRESHOLD`].
    pub fn load(dir: Option<&Path>) -> Result<EmbeddedRefiner, RefineError> {
        Ok(EmbeddedRefiner {
            similarity: Similarity::load(dir)?,
            threshold: DEFAULT_THRESHOLD,
        })
    }

    /// With the default text encoder directory.
    pub fn load_default() -> Result<EmbeddedRefiner, RefineError> {
        Self::load(None)
    }

    /// Sets the similarity threshold.
    pub fn with_threshold(mut self, threshold: f32) -> EmbeddedRefiner {
        self.threshold = threshold;
        self
    }

    /// The similarity threshold.
    pub fn threshold(&self) -> f32 {
        self.threshold
    }

    /// The sentence similarity (for scoring and tuning).
    pub fn similarity(&mut self) -> &mut Similarity {
        &mut self.similarity
    }

    /// The closest eligible history prompt for `prompt`, with its similarity.
    pub fn closest(
        &mut self,
        prompt: &str,
        history: &[String],
    ) -> Result<Option<(String, f32)>, RefineError> {
        let c = self.similarity.candidates(prompt, history)?;
        Ok(choose(&c, self.threshold).map(|c| (c.prompt.clone(), c.cosine)))
    }
}

impl Refiner for EmbeddedRefiner {
    fn refine(
        &mut self,
        current_prompt: Option<&str>,
        command: &str,
        history: &[String],
    ) -> Result<Refinement, RefineError> {
        let prompt = refine_prompt(current_prompt, command)?;
        let closest = self.closest(&prompt, history)?;
        tracing::debug!(prompt, ?closest, "embedded refinement");
        Ok(Refinement {
            motion_history: history_with(history, &prompt),
            closest_prompt_in_history: closest.map(|c| c.0),
            prompt,
            backend: self.name().to_string(),
        })
    }

    fn name(&self) -> &str {
        "embedded"
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn families() {
        assert!(compatible(Skill::WalkForward, Skill::Run));
        assert!(compatible(Skill::Wave, Skill::RaiseHand));
        assert!(!compatible(Skill::JumpInPlace, Skill::WalkForward));
        assert!(!compatible(Skill::Kick, Skill::WalkForward));
        assert!(compatible(Skill::WalkBackward, Skill::WalkForward));
        assert!(!compatible(Skill::Run, Skill::WalkBackward));
        assert!(!compatible(Skill::SideStep, Skill::Run));
    }

    #[test]
    fn choose_respects_compatibility_and_threshold() {
        let c = |p: &str, cosine: f32, compatible: Option<bool>| Candidate {
            prompt: p.into(),
            cosine,
            compatible,
        };
        let cands = vec![
            c("a", 0.9, Some(false)),
            c("b", 0.6, Some(true)),
            c("c", 0.7, Some(true)),
            c("d", 0.75, None),
        ];
        assert_eq!(choose(&cands, 0.5).unwrap().prompt, "c");
        assert!(choose(&cands, 0.71).is_none());
        let cands = vec![c("d", 0.85, None)];
        assert_eq!(choose(&cands, 0.5).unwrap().prompt, "d");
    }
}
