//! The dialogue set (`data/dialogues.json`, compiled in) and the evaluation of a refiner
//! on it: prompt content (the skills [`crate::actions_for_prompt`] finds, required and
//! forbidden words) and the closest-prompt choice; and the tuning of the embedded
//! refiner's similarity threshold on the dev split.

use std::path::Path;

use human_motion::corpus::Skill;
use serde::{Deserialize, Serialize};

use crate::embedded::{EmbeddedRefiner, choose};
use crate::intent::{refine_prompt, words};
use crate::{RefineError, Refiner, actions_for_prompt};

/// The dialogue set shipped with the crate.
pub const DIALOGUES_JSON: &str = include_str!("../data/dialogues.json");

/// Which part of the set a dialogue belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Split {
    /// Used to tune the similarity threshold.
    Dev,
    /// Reported.
    Test,
}

/// What the new prompt must say.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Expect {
    /// Skills, in order, that the prompt maps to (empty: none known).
    pub skills: Vec<Skill>,
    /// Words or phrases the prompt must contain (alternatives separated by `|`).
    #[serde(default)]
    pub contains: Vec<String>,
    /// Words or phrases it must not contain (alternatives separated by `|`).
    #[serde(default)]
    pub absent: Vec<String>,
}

/// One dialogue turn.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Dialogue {
    /// Identifier.
    pub id: String,
    /// Dev or test.
    pub split: Split,
    /// The prompt before the command.
    pub current_prompt: Option<String>,
    /// Prompts of trained skills.
    pub history: Vec<String>,
    /// The command.
    pub command: String,
    /// What the new prompt must say.
    pub expect: Expect,
    /// The expected closest prompt in the history.
    pub closest: Option<String>,
}

#[derive(Deserialize)]
struct File {
    dialogues: Vec<Dialogue>,
}

/// Parses a dialogue file's text.
pub fn parse(text: &str, path: &Path) -> Result<Vec<Dialogue>, RefineError> {
    let f: File = serde_json::from_str(text).map_err(|e| RefineError::Data {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })?;
    for d in &f.dialogues {
        if let Some(c) = &d.closest
            && !d.history.contains(c)
        {
            return Err(RefineError::Data {
                path: path.to_path_buf(),
                reason: format!("{}: expected closest {c:?} is not in its history", d.id),
            });
        }
    }
    Ok(f.dialogues)
}

/// The shipped dialogue set.
pub fn shipped() -> Vec<Dialogue> {
    parse(
        DIALOGUES_JSON,
        Path::new("nodes/refine_chat/data/dialogues.json"),
    )
    .expect("the shipped dialogue set parses")
}

/// Reads a dialogue file.
pub fn load(path: &Path) -> Result<Vec<Dialogue>, RefineError> {
    let text = std::fs::read_to_string(path).map_err(|source| RefineError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    parse(&text, path)
}

fn has_phrase(w: &[String], phrase: &str) -> bool {
    let p = words(phrase);
    !p.is_empty() && w.windows(p.len()).any(|x| x == p.as_slice())
}

/// How a prompt misses its dialogue's expectation.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum PromptMismatch {
    /// It describes other skills than expected.
    #[error("skills {found:?}, expected {expected:?}")]
    Skills {
        /// The skills the prompt describes.
        found: Vec<Skill>,
        /// The skills it should describe.
        expected: Vec<Skill>,
    },
    /// It has none of a required phrase's alternatives (`|`-separated).
    #[error("lacks {0:?}")]
    Lacks(String),
    /// It has a phrase it must not have.
    #[error("contains {0:?}")]
    Contains(String),
}

/// Checks a prompt against the expectation; `Err` says what is wrong.
pub fn check_prompt(e: &Expect, prompt: &str) -> Result<(), PromptMismatch> {
    let skills = actions_for_prompt(prompt)
        .map(|a| {
            let mut s: Vec<Skill> = a.iter().map(|a| a.skill()).collect();
            s.dedup();
            s
        })
        .unwrap_or_default();
    if skills != e.skills {
        return Err(PromptMismatch::Skills {
            found: skills,
            expected: e.skills.clone(),
        });
    }
    let w = words(prompt);
    for c in &e.contains {
        if !c.split('|').any(|alt| has_phrase(&w, alt)) {
            return Err(PromptMismatch::Lacks(c.clone()));
        }
    }
    for a in &e.absent {
        if let Some(alt) = a.split('|').find(|alt| has_phrase(&w, alt)) {
            return Err(PromptMismatch::Contains(alt.into()));
        }
    }
    Ok(())
}

/// The outcome of one dialogue.
#[derive(Debug, Clone, Serialize)]
pub struct CaseResult {
    /// The dialogue's id.
    pub id: String,
    /// The command.
    pub command: String,
    /// The new prompt (or the error).
    pub prompt: String,
    /// The closest prompt chosen.
    pub closest: Option<String>,
    /// The closest prompt expected.
    pub expected_closest: Option<String>,
    /// Whether the prompt met the expectation.
    pub prompt_ok: bool,
    /// Why not.
    pub prompt_problem: Option<String>,
    /// Whether the closest prompt is the expected one.
    pub closest_ok: bool,
    /// Backend that answered.
    pub backend: String,
}

/// Accuracies over a set of dialogues.
#[derive(Debug, Clone, Serialize)]
pub struct Report {
    /// Dialogues evaluated.
    pub count: usize,
    /// Fraction whose prompt met the expectation.
    pub prompt_accuracy: f64,
    /// Fraction whose closest prompt was right (including "none").
    pub closest_accuracy: f64,
    /// Fraction with both right.
    pub both_accuracy: f64,
    /// Every case.
    pub cases: Vec<CaseResult>,
}

/// Runs `refiner` over `dialogues`.
pub fn evaluate(refiner: &mut dyn Refiner, dialogues: &[Dialogue]) -> Report {
    let mut cases = Vec::new();
    for d in dialogues {
        let r = refiner.refine(d.current_prompt.as_deref(), &d.command, &d.history);
        let (prompt, closest, backend, problem) = match r {
            Ok(r) => {
                let p = check_prompt(&d.expect, &r.prompt)
                    .err()
                    .map(|m| m.to_string());
                (r.prompt, r.closest_prompt_in_history, r.backend, p)
            }
            Err(e) => (
                format!("error: {e}"),
                None,
                String::new(),
                Some(e.to_string()),
            ),
        };
        cases.push(CaseResult {
            id: d.id.clone(),
            command: d.command.clone(),
            closest_ok: closest == d.closest,
            prompt_ok: problem.is_none(),
            prompt_problem: problem,
            prompt,
            closest,
            expected_closest: d.closest.clone(),
            backend,
        });
    }
    let n = cases.len().max(1) as f64;
    let frac = |f: &dyn Fn(&CaseResult) -> bool| cases.iter().filter(|c| f(c)).count() as f64 / n;
    Report {
        count: cases.len(),
        prompt_accuracy: frac(&|c| c.prompt_ok),
        closest_accuracy: frac(&|c| c.closest_ok),
        both_accuracy: frac(&|c| c.prompt_ok && c.closest_ok),
        cases,
    }
}

/// The dialogues of one split.
pub fn split(dialogues: &[Dialogue], s: Split) -> Vec<Dialogue> {
    dialogues.iter().filter(|d| d.split == s).cloned().collect()
}

/// The result of tuning the threshold.
#[derive(Debug, Clone, Serialize)]
pub struct Tuning {
    /// The chosen threshold: the middle of the widest range of best accuracy.
    pub threshold: f32,
    /// Closest-prompt accuracy on the tuning set at that threshold.
    pub accuracy: f64,
    /// The range of thresholds (step 0.01) that reach that accuracy.
    pub range: (f32, f32),
}

/// Tunes the similarity threshold on `dev` (closest-prompt accuracy over thresholds
/// 0.00, 0.01, …, 1.00).
pub fn tune_threshold(
    refiner: &mut EmbeddedRefiner,
    dev: &[Dialogue],
) -> Result<Tuning, RefineError> {
    let mut scored = Vec::new();
    for d in dev {
        let prompt = match refine_prompt(d.current_prompt.as_deref(), &d.command) {
            Ok(p) => p,
            Err(_) => continue,
        };
        let c = refiner.similarity().candidates(&prompt, &d.history)?;
        scored.push((c, d.closest.clone()));
    }
    let acc: Vec<(f32, f64)> = (0..=100)
        .map(|i| {
            let t = i as f32 / 100.0;
            let ok = scored
                .iter()
                .filter(|(c, want)| choose(c, t).map(|c| &c.prompt) == want.as_ref())
                .count();
            (t, ok as f64 / scored.len().max(1) as f64)
        })
        .collect();
    let best = acc.iter().map(|a| a.1).fold(0.0, f64::max);
    // The widest run of thresholds at the best accuracy.
    let (mut run, mut widest) = (None::<(usize, usize)>, (0usize, 0usize));
    for (i, a) in acc.iter().enumerate() {
        if a.1 == best {
            run = Some(match run {
                Some((s, _)) => (s, i),
                None => (i, i),
            });
            let r = run.expect("set above");
            if r.1 - r.0 >= widest.1 - widest.0 || widest == (0, 0) && acc[0].1 != best {
                widest = r;
            }
        } else {
            run = None;
        }
    }
    let (lo, hi) = (acc[widest.0].0, acc[widest.1].0);
    Ok(Tuning {
        threshold: ((lo + hi) / 2.0 * 100.0).round() / 100.0,
        accuracy: best,
        range: (lo, hi),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_set_is_well_formed() {
        let d = shipped();
        assert!(d.len() >= 60, "{} dialogues", d.len());
        assert!(split(&d, Split::Dev).len() >= 20);
        assert!(split(&d, Split::Test).len() >= 30);
        let cmds: Vec<&str> = d.iter().map(|d| d.command.as_str()).collect();
        for c in [
            "walk forward",
            "hop forward",
            "raise your hand",
            "wave to a friend",
            "step to the side gradually",
            "celebrate",
            "kick slowly",
        ] {
            assert!(cmds.contains(&c), "{c}");
        }
    }

    #[test]
    fn prompt_checks_can_fail() {
        let e = Expect {
            skills: vec![Skill::WalkForward],
            contains: vec!["slowly|slow".into()],
            absent: vec!["quickly".into()],
        };
        assert!(check_prompt(&e, "a person walks forward slowly").is_ok());
        assert_eq!(
            check_prompt(&e, "a person walks forward"),
            Err(PromptMismatch::Lacks("slowly|slow".into()))
        );
        let hop = check_prompt(&e, "a person hops forward slowly").unwrap_err();
        assert!(matches!(hop, PromptMismatch::Skills { .. }), "{hop}");
        assert!(hop.to_string().contains("expected [WalkForward]"), "{hop}");
        assert_eq!(
            check_prompt(&e, "a person walks forward slowly, quickly"),
            Err(PromptMismatch::Contains("quickly".into()))
        );
    }
}
