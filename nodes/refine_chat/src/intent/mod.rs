//! The structured intent behind a prompt: a sequence of skills, each with modifiers
//! (speed, amplitude, side, repetitions, gradual, greeting), parsed from free text
//! (prompts and commands) with rules over the vocabulary of the text-to-motion corpus
//! (`human_motion::corpus::captions`), rendered back in that vocabulary
//! ("a person walks forward slowly"), and mapped to corpus [`Action`]s with parameters.
//!
//! This module is the model: the intent and the changes a command makes to it. One
//! concern a submodule, each using the model and none using a later one: `lexicon` (the
//! words, as data), `parse` (text → skills and changes), `render` (intent → corpus
//! words), `actions` (intent → corpus actions, with the corpus's parameter ranges),
//! `refine` (a command applied to the current prompt).
//!
//! [`Action`]: human_motion::corpus::Action

mod actions;
mod lexicon;
mod parse;
mod refine;
mod render;

use human_motion::corpus::{Side, Skill};
use serde::{Deserialize, Serialize};

pub use actions::actions_for_prompt;
pub use parse::{Command, Mode, words};
pub use refine::{Update, refine_prompt, update};

/// A three-step level (speed, amplitude).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Level {
    /// Slow / small.
    Low,
    /// Unmarked.
    #[default]
    Normal,
    /// Fast / big.
    High,
}

impl Level {
    fn up(self) -> Level {
        match self {
            Level::Low => Level::Normal,
            _ => Level::High,
        }
    }
    fn down(self) -> Level {
        match self {
            Level::High => Level::Normal,
            _ => Level::Low,
        }
    }
}

/// What a wave says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Greeting {
    /// "waves hello".
    Hello,
    /// "waves goodbye".
    Goodbye,
    /// "waves to a friend".
    Friend,
}

/// One skill of an intent with its modifiers.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Part {
    /// The skill.
    pub skill: Skill,
    /// Hand, leg or direction, for skills that have one (see [`has_side`]).
    pub side: Option<Side>,
    /// Speed.
    pub speed: Level,
    /// Amplitude: height, step length, swing, depth.
    pub amplitude: Level,
    /// Repetitions, when said.
    pub reps: Option<usize>,
    /// "gradually".
    pub gradual: bool,
    /// What a wave says.
    pub greeting: Option<Greeting>,
}

/// Whether a skill has a side (hand, leg, direction of travel or turn).
pub fn has_side(skill: Skill) -> bool {
    matches!(
        skill,
        Skill::RaiseHand | Skill::Wave | Skill::SideStep | Skill::Kick | Skill::TurnAround
    )
}

/// Whether a skill has an amplitude (all but turning and standing still).
pub fn has_amplitude(skill: Skill) -> bool {
    !matches!(skill, Skill::TurnAround | Skill::StandStill)
}

/// Most repetitions a part keeps: the corpus captions count up to "six times"
/// (`human_motion::corpus::captions`), and so does the rendering.
pub const MAX_REPS: usize = 6;

impl Part {
    /// A part with unmarked modifiers; the side defaults to the right where the skill
    /// needs one (a turn has no default side).
    pub fn new(skill: Skill) -> Part {
        Part {
            skill,
            side: (has_side(skill) && skill != Skill::TurnAround).then_some(Side::Right),
            speed: Level::Normal,
            amplitude: Level::Normal,
            reps: None,
            gradual: false,
            greeting: None,
        }
    }

    /// A part of `skill` with `mods` applied.
    fn with_mods(skill: Skill, mods: &Mods) -> Part {
        let mut p = Part::new(skill);
        p.apply(mods);
        p
    }

    /// This part's modifiers carried over to another skill (where they apply).
    fn with_skill(&self, skill: Skill) -> Part {
        let mut p = Part::new(skill);
        p.speed = self.speed;
        if has_amplitude(skill) {
            p.amplitude = self.amplitude;
        }
        p.reps = self.reps;
        p.gradual = self.gradual;
        if has_side(skill) && self.side.is_some() {
            p.side = self.side;
        }
        p
    }

    /// Applies modifiers (from a command or a prompt).
    fn apply(&mut self, m: &Mods) {
        if let Some(s) = m.direction.and_then(|d| self.travelling(d)) {
            *self = self.with_skill(s);
        }
        if let Some(SideChange::To(s)) = m.side
            && matches!(
                self.skill,
                Skill::WalkForward | Skill::WalkBackward | Skill::Run
            )
        {
            // "to the left" while walking: step to the left.
            *self = self.with_skill(Skill::SideStep);
            self.side = Some(s);
        }
        if let Some(c) = m.speed {
            self.speed = c.apply(self.speed);
        }
        if let Some(c) = m.amplitude
            && has_amplitude(self.skill)
        {
            self.amplitude = c.apply(self.amplitude);
        }
        if has_side(self.skill) {
            match m.side {
                Some(SideChange::To(s)) => self.side = Some(s),
                Some(SideChange::Flip) => {
                    self.side = Some(self.side.unwrap_or(Side::Right).other());
                }
                None => {}
            }
        }
        match m.reps {
            Some(RepsChange::To(n)) => self.reps = Some(n.clamp(1, MAX_REPS)),
            Some(RepsChange::More) => {
                self.reps = Some((self.reps.unwrap_or(1) + 1).min(MAX_REPS));
            }
            None => {}
        }
        if m.gradual {
            self.gradual = true;
        }
        if self.skill == Skill::Wave && m.greeting.is_some() {
            self.greeting = m.greeting;
        }
        if self.skill == Skill::StandStill {
            *self = Part::new(Skill::StandStill);
        }
    }

    /// The skill this part becomes when told to travel `d` ("backward" while walking:
    /// walking backward; "forward" while jumping: hopping forward), if any.
    fn travelling(&self, d: Dir) -> Option<Skill> {
        match (self.skill, d) {
            (Skill::WalkForward | Skill::Run | Skill::SideStep, Dir::Backward) => {
                Some(Skill::WalkBackward)
            }
            (Skill::WalkBackward | Skill::SideStep, Dir::Forward) => Some(Skill::WalkForward),
            (Skill::JumpInPlace, Dir::Forward) => Some(Skill::HopForward),
            (Skill::HopForward, Dir::InPlace) => Some(Skill::JumpInPlace),
            _ => None,
        }
    }
}

/// A sequence of one to three parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Intent {
    /// The parts in order.
    pub parts: Vec<Part>,
}

/// Most parts a sequence keeps (the corpus has sequences of up to three skills).
pub const MAX_PARTS: usize = 3;

impl Intent {
    /// The skills in order.
    pub fn skills(&self) -> Vec<Skill> {
        self.parts.iter().map(|p| p.skill).collect()
    }
}

/// A change of a level: to a value ("slowly") or one step ("slower").
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum LevelChange {
    /// Set.
    To(Level),
    /// One step up.
    Up,
    /// One step down.
    Down,
}

impl LevelChange {
    fn apply(self, l: Level) -> Level {
        match self {
            LevelChange::To(x) => x,
            LevelChange::Up => l.up(),
            LevelChange::Down => l.down(),
        }
    }
}

/// A change of side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SideChange {
    /// Set.
    To(Side),
    /// The other one.
    Flip,
}

/// A change of repetitions.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RepsChange {
    /// Set.
    To(usize),
    /// One more ("again").
    More,
}

/// Direction of travel.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Dir {
    /// Forward.
    Forward,
    /// Backward.
    Backward,
    /// On the spot.
    InPlace,
}

/// Modifiers found in a piece of text.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Mods {
    /// Speed.
    pub speed: Option<LevelChange>,
    /// Amplitude.
    pub amplitude: Option<LevelChange>,
    /// Side.
    pub side: Option<SideChange>,
    /// Direction.
    pub direction: Option<Dir>,
    /// Repetitions.
    pub reps: Option<RepsChange>,
    /// "gradually".
    pub gradual: bool,
    /// Greeting words.
    pub greeting: Option<Greeting>,
}

impl Mods {
    /// Whether nothing was found.
    pub fn is_empty(&self) -> bool {
        *self == Mods::default()
    }

    /// Takes over what `m` says; what it does not say stays.
    fn merge(&mut self, m: &Mods) {
        self.speed = m.speed.or(self.speed);
        self.amplitude = m.amplitude.or(self.amplitude);
        self.side = m.side.or(self.side);
        self.direction = m.direction.or(self.direction);
        self.reps = m.reps.or(self.reps);
        self.gradual |= m.gradual;
        self.greeting = m.greeting.or(self.greeting);
    }
}
