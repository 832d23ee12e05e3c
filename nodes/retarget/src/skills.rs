//! The paper's skills as corpus motions, for benchmarks and tests.

use human_motion::Motion;
use human_motion::corpus::{Action, Skill, motion_of};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// The skills the paper shows (walk forward, hop forward, raise hand, wave, step to the
/// side, celebrate, kick).
pub const PAPER_SKILLS: [Skill; 7] = [
    Skill::WalkForward,
    Skill::HopForward,
    Skill::RaiseHand,
    Skill::Wave,
    Skill::SideStep,
    Skill::Celebrate,
    Skill::Kick,
];

/// One corpus motion of `skill` with parameters drawn from `seed` (at most about 6 s).
pub fn skill_motion(skill: Skill, seed: u64) -> Motion {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let action = Action::sample(skill, &mut rng, 6.0);
    motion_of(&[action], seed)
}

/// `seeds` motions of each paper skill, named `skill/seed`.
pub fn corpus_skills(seeds: u64) -> Vec<(String, Motion)> {
    PAPER_SKILLS
        .iter()
        .flat_map(|&skill| {
            (0..seeds).map(move |s| (format!("{}/{s}", skill.name()), skill_motion(skill, s)))
        })
        .collect()
}
