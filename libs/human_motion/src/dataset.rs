//! Paired motion and text, the shape both HumanML3D and the procedural corpus take,
//! so that a trainer can draw (motion, caption) samples from either.

use rand::Rng;
use serde::{Deserialize, Serialize};

use crate::features::Features;
use crate::motion::Motion;

/// Which part of a dataset.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Split {
    /// Training data.
    Train,
    /// Validation data (for the corpus: held-out wordings).
    Validation,
}

/// One caption of a motion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Caption {
    /// The text, e.g. "a person walks forward slowly".
    pub text: String,
    /// HumanML3D's part-of-speech tokens (`word/TAG ...`), empty when unknown.
    pub tokens: String,
    /// Start of the described part in seconds (0 with `end_s` 0 = the whole motion).
    pub start_s: f32,
    /// End of the described part in seconds.
    pub end_s: f32,
}

impl Caption {
    /// A caption of the whole motion.
    pub fn whole(text: impl Into<String>) -> Self {
        Caption {
            text: text.into(),
            tokens: String::new(),
            start_s: 0.0,
            end_s: 0.0,
        }
    }
}

/// A motion with its captions.
#[derive(Debug, Clone)]
pub struct MotionText {
    /// A name (HumanML3D's file stem, or the corpus clip's id).
    pub name: String,
    /// The motion, project frame.
    pub motion: Motion,
    /// HumanML3D features, when the source provides them (`new_joint_vecs`); otherwise
    /// compute them with [`Features::from_motion`].
    pub features: Option<Features>,
    /// Captions (at least one).
    pub captions: Vec<Caption>,
}

impl MotionText {
    /// The motion frames a caption describes (the whole motion unless the caption has
    /// a time range, as some HumanML3D captions do).
    pub fn frames_for(&self, caption: &Caption) -> std::ops::Range<usize> {
        let n = self.motion.num_frames();
        if caption.end_s <= caption.start_s {
            return 0..n;
        }
        let a = ((caption.start_s * self.motion.fps) as usize).min(n);
        let b = ((caption.end_s * self.motion.fps).ceil() as usize).clamp(a, n);
        a..b
    }
}

/// A dataset of captioned motions in a training and a validation part.
#[derive(Debug, Clone, Default)]
pub struct MotionTextDataset {
    /// Training items.
    pub train: Vec<MotionText>,
    /// Validation items.
    pub validation: Vec<MotionText>,
}

impl MotionTextDataset {
    /// The items of one split.
    pub fn split(&self, split: Split) -> &[MotionText] {
        match split {
            Split::Train => &self.train,
            Split::Validation => &self.validation,
        }
    }

    /// Draws one (item, caption) pair uniformly over items, then over the item's
    /// captions; `None` if the split is empty.
    pub fn sample<'a, R: Rng + ?Sized>(
        &'a self,
        split: Split,
        rng: &mut R,
    ) -> Option<(&'a MotionText, &'a Caption)> {
        let items = self.split(split);
        if items.is_empty() {
            return None;
        }
        let item = &items[rng.random_range(0..items.len())];
        if item.captions.is_empty() {
            return None;
        }
        let cap = &item.captions[rng.random_range(0..item.captions.len())];
        Some((item, cap))
    }

    /// Every (item, caption) pair of a split, in order, for evaluation.
    pub fn pairs(&self, split: Split) -> impl Iterator<Item = (&MotionText, &Caption)> {
        self.split(split)
            .iter()
            .flat_map(|m| m.captions.iter().map(move |c| (m, c)))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn samples_come_from_the_asked_split() {
        let m = Motion::new(20.0, vec![[[0.0; 3]; 22]; 40]).unwrap();
        let item = |name: &str, text: &str| MotionText {
            name: name.into(),
            motion: m.clone(),
            features: None,
            captions: vec![Caption::whole(text)],
        };
        let ds = MotionTextDataset {
            train: vec![item("a", "walk"), item("b", "run")],
            validation: vec![item("c", "stroll")],
        };
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20 {
            let (it, c) = ds.sample(Split::Validation, &mut rng).unwrap();
            assert_eq!((it.name.as_str(), c.text.as_str()), ("c", "stroll"));
            let (it, _) = ds.sample(Split::Train, &mut rng).unwrap();
            assert_ne!(it.name, "c");
        }
        assert_eq!(ds.pairs(Split::Train).count(), 2);
        let mut part = Caption::whole("x");
        part.start_s = 0.5;
        part.end_s = 1.0;
        assert_eq!(ds.train[0].frames_for(&part), 10..20);
    }
}
