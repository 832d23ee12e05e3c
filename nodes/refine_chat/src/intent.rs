//! The structured intent behind a prompt: a sequence of skills, each with modifiers
//! (speed, amplitude, side, repetitions, gradual, greeting), parsed from free text
//! (prompts and commands) with rules over the vocabulary of the text-to-motion corpus
//! (`human_motion::corpus::captions`), rendered back in that vocabulary
//! ("a person walks forward slowly"), and mapped to corpus [`Action`]s with parameters.

use human_motion::corpus::{Action, Side, Skill};
use serde::{Deserialize, Serialize};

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
    fn pick(self, low: f64, normal: f64, high: f64) -> f64 {
        match self {
            Level::Low => low,
            Level::Normal => normal,
            Level::High => high,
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
        if let Some(d) = m.direction {
            let to = match (self.skill, d) {
                (Skill::WalkForward | Skill::Run | Skill::SideStep, Dir::Backward) => {
                    Some(Skill::WalkBackward)
                }
                (Skill::WalkBackward | Skill::SideStep, Dir::Forward) => Some(Skill::WalkForward),
                (Skill::JumpInPlace, Dir::Forward) => Some(Skill::HopForward),
                (Skill::HopForward, Dir::InPlace) => Some(Skill::JumpInPlace),
                _ => None,
            };
            if let Some(s) = to {
                *self = self.with_skill(s);
            }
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
            Some(RepsChange::To(n)) => self.reps = Some(n.clamp(1, 6)),
            Some(RepsChange::More) => self.reps = Some((self.reps.unwrap_or(1) + 1).min(6)),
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

    /// The verb phrase with its modifiers, third person ("walks forward slowly").
    pub fn phrase(&self) -> String {
        let side = self.side.map(Side::word).unwrap_or("right");
        let a = self.amplitude;
        let mut v = match self.skill {
            Skill::WalkForward => "walks forward".to_string(),
            Skill::WalkBackward => "walks backward".into(),
            Skill::Run => "runs forward".into(),
            Skill::HopForward => "hops forward".into(),
            Skill::JumpInPlace => "jumps in place".into(),
            Skill::Celebrate => "celebrates by hopping with the arms up".into(),
            Skill::RaiseHand => format!("raises the {side} hand"),
            Skill::BothHandsUp => "raises both hands".into(),
            Skill::Wave => match self.greeting {
                Some(Greeting::Hello) => format!("waves hello with the {side} hand"),
                Some(Greeting::Goodbye) => format!("waves goodbye with the {side} hand"),
                Some(Greeting::Friend) => format!("waves to a friend with the {side} hand"),
                None => format!("waves with the {side} hand"),
            },
            Skill::SideStep => format!("steps to the {side}"),
            Skill::Kick => format!("kicks with the {side} leg"),
            Skill::TurnAround => match self.side {
                Some(s) => format!("turns around to the {}", s.word()),
                None => "turns around".into(),
            },
            Skill::Squat => "squats down and stands up".into(),
            Skill::StandStill => return "stands still".into(),
        };
        let amp = match (self.skill, a) {
            (_, Level::Normal) => None,
            (Skill::WalkForward | Skill::WalkBackward | Skill::Run, Level::High) => {
                Some("with long steps")
            }
            (Skill::WalkForward | Skill::WalkBackward | Skill::Run, Level::Low) => {
                Some("with short steps")
            }
            (Skill::SideStep, Level::High) => Some("with wide steps"),
            (Skill::SideStep, Level::Low) => Some("with small steps"),
            (Skill::HopForward | Skill::Celebrate, Level::High) => Some("with big hops"),
            (Skill::HopForward | Skill::Celebrate, Level::Low) => Some("with small hops"),
            (Skill::JumpInPlace | Skill::Kick, Level::High) => Some("high"),
            (Skill::JumpInPlace | Skill::Kick, Level::Low) => Some("low"),
            (Skill::RaiseHand | Skill::BothHandsUp, Level::High) => Some("high above the head"),
            (Skill::RaiseHand | Skill::BothHandsUp, Level::Low) => Some("to shoulder height"),
            (Skill::Wave, Level::High) => Some("with big swings"),
            (Skill::Wave, Level::Low) => Some("with small swings"),
            (Skill::Squat, Level::High) => Some("deeply"),
            (Skill::Squat, Level::Low) => Some("slightly"),
            _ => None,
        };
        let mut push = |w: &str| {
            v.push(' ');
            v.push_str(w);
        };
        if let Some(w) = amp {
            push(w);
        }
        match self.speed {
            Level::Low => push("slowly"),
            Level::High => push("quickly"),
            Level::Normal => {}
        }
        if let Some(n) = self.reps {
            push(reps_word(n));
        }
        if self.gradual {
            push("gradually");
        }
        v
    }
}

fn reps_word(n: usize) -> &'static str {
    match n {
        0 | 1 => "once",
        2 => "twice",
        3 => "three times",
        4 => "four times",
        5 => "five times",
        _ => "six times",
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
    /// Parses a prompt ("a person walks forward slowly", "wave to a friend",
    /// "walk forward then kick"); `None` when no known skill is named.
    pub fn parse(text: &str) -> Option<Intent> {
        let c = Command::parse(text);
        if c.parts.is_empty() {
            return None;
        }
        Some(Intent {
            parts: c
                .parts
                .iter()
                .map(|(s, m)| {
                    let mut p = Part::new(*s);
                    p.apply(m);
                    p
                })
                .collect(),
        })
    }

    /// The prompt in the corpus wording: "a person walks forward slowly", "a person walks
    /// forward, then kicks with the right leg".
    pub fn render(&self) -> String {
        let phrases: Vec<String> = self.parts.iter().map(Part::phrase).collect();
        format!("a person {}", phrases.join(", then "))
    }

    /// The skills in order.
    pub fn skills(&self) -> Vec<Skill> {
        self.parts.iter().map(|p| p.skill).collect()
    }

    /// Concrete corpus actions with parameters reflecting the modifiers.
    pub fn actions(&self) -> Vec<Action> {
        self.parts.iter().flat_map(part_actions).collect()
    }
}

/// Maps a prompt (one the refiner produced, or a plain one such as "wave to a friend")
/// to concrete corpus actions whose parameters reflect its modifiers (slowly → lower
/// speed / longer duration, higher → more height, twice → two repetitions, …); `None`
/// when the prompt names no known skill.
pub fn actions_for_prompt(prompt: &str) -> Option<Vec<Action>> {
    Intent::parse(prompt).map(|i| i.actions())
}

fn part_actions(p: &Part) -> Vec<Action> {
    let side = p.side.unwrap_or(Side::Right);
    let s = p.speed;
    let a = p.amplitude;
    let reps = p.reps;
    let times = |default: usize, max: usize| reps.unwrap_or(default).clamp(1, max);
    let repeat = |one: Action, n: usize| vec![one; n];
    match p.skill {
        Skill::WalkForward => {
            let speed = s.pick(0.7, 1.2, 1.6);
            let step_length = ((0.36 + 0.22 * speed) * a.pick(0.85, 1.0, 1.15)).clamp(0.35, 0.8);
            vec![Action::WalkForward {
                speed,
                step_length,
                steps: 6 * times(1, 2),
            }]
        }
        Skill::WalkBackward => {
            let speed = s.pick(0.45, 0.72, 0.95);
            let step_length = ((0.24 + 0.2 * speed) * a.pick(0.85, 1.0, 1.15)).clamp(0.25, 0.5);
            vec![Action::WalkBackward {
                speed,
                step_length,
                steps: 5 * times(1, 2),
            }]
        }
        Skill::Run => {
            let speed = s.pick(2.5, 2.95, 3.4);
            vec![Action::Run {
                speed,
                step_length: (0.55 + 0.2 * speed) * a.pick(0.9, 1.0, 1.08),
                steps: 8 * times(1, 2),
            }]
        }
        Skill::HopForward => vec![Action::HopForward {
            distance: a.pick(0.3, 0.5, 0.7) * s.pick(0.8, 1.0, 1.1),
            height: a.pick(0.09, 0.15, 0.21),
            hops: times(2, 4),
        }],
        Skill::JumpInPlace => vec![Action::JumpInPlace {
            height: a.pick(0.11, 0.18, 0.27),
            jumps: times(1, 3),
        }],
        Skill::Celebrate => vec![Action::Celebrate {
            height: a.pick(0.07, 0.1, 0.13),
            hops: times(4, 6),
            arm_amplitude: a.pick(0.55, 0.75, 0.95),
        }],
        Skill::RaiseHand => repeat(
            Action::RaiseHand {
                side,
                elevation: a.pick(1.7, 2.75, 3.05),
                raise_s: s.pick(1.15, 0.85, 0.55),
                hold_s: s.pick(1.5, 1.0, 0.7),
            },
            times(1, 3),
        ),
        Skill::BothHandsUp => repeat(
            Action::BothHandsUp {
                elevation: a.pick(1.8, 2.8, 3.05),
                spread: 0.5,
                hold_s: s.pick(2.0, 1.5, 0.9),
            },
            times(1, 3),
        ),
        Skill::Wave => vec![Action::Wave {
            side,
            frequency_hz: s.pick(1.5, 2.2, 2.9),
            waves: times(3, 5).max(2),
            amplitude: a.pick(0.27, 0.37, 0.48),
        }],
        Skill::SideStep => vec![Action::SideStep {
            side,
            step_width: a.pick(0.24, 0.32, 0.43),
            steps: times(3, 5),
            step_s: s.pick(0.8, 0.6, 0.47) + if p.gradual { 0.05 } else { 0.0 },
        }],
        Skill::Kick => repeat(
            Action::Kick {
                side,
                height: a.pick(0.4, 0.55, 0.72),
                duration_s: s.pick(1.6, 0.95, 0.65),
            },
            times(1, 3),
        ),
        Skill::TurnAround => vec![Action::TurnAround {
            side: p.side.unwrap_or(Side::Left),
            angle: std::f64::consts::PI,
            step_s: s.pick(0.68, 0.55, 0.42),
        }],
        Skill::Squat => vec![Action::Squat {
            depth: a.pick(0.22, 0.32, 0.43),
            reps: times(1, 3),
            rep_s: s.pick(2.3, 1.8, 1.3),
        }],
        Skill::StandStill => vec![Action::StandStill { duration_s: 3.0 }],
    }
}

// ---------------------------------------------------------------------------------------
// Parsing.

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
}

/// How a command relates to the current intent.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// A new motion (or, for the same single skill, a refinement of it).
    New,
    /// "then …", "after that …": append to the sequence.
    Append,
    /// "… instead": replace the (last) action, keeping its modifiers.
    Instead,
}

/// A parsed command: parts that name a skill, and modifiers without a skill.
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    /// Skills named, each with the modifiers of its clause.
    pub parts: Vec<(Skill, Mods)>,
    /// Modifiers of clauses that name no skill.
    pub mods: Mods,
    /// How it relates to the current intent.
    pub mode: Mode,
}

/// Lower-case words, punctuation removed ("Don't" → "dont", "about-face" → "about face").
pub fn words(text: &str) -> Vec<String> {
    let mut s = String::with_capacity(text.len());
    for ch in text.chars() {
        if ch == '\'' || ch == '’' {
            continue;
        }
        if ch.is_alphanumeric() {
            s.extend(ch.to_lowercase());
        } else {
            s.push(' ');
        }
    }
    s.split_whitespace().map(str::to_string).collect()
}

struct Clause<'a> {
    w: &'a [String],
}

impl Clause<'_> {
    fn has(&self, word: &str) -> bool {
        self.w.iter().any(|x| x == word)
    }
    fn any(&self, list: &[&str]) -> bool {
        list.iter().any(|x| self.has(x))
    }
    fn phrase(&self, p: &str) -> bool {
        let p: Vec<&str> = p.split(' ').collect();
        self.w
            .windows(p.len())
            .any(|win| win.iter().zip(&p).all(|(a, b)| a == b))
    }
    fn any_phrase(&self, list: &[&str]) -> bool {
        list.iter().any(|p| self.phrase(p))
    }
    fn prefix(&self, list: &[&str]) -> bool {
        self.w.iter().any(|x| list.iter().any(|p| x.starts_with(p)))
    }
}

const STOP: &[&str] = &["stop", "stops", "halt", "freeze", "enough"];
const STEP_VERBS: &[&str] = &[
    "step", "steps", "stepping", "move", "moves", "moving", "walk", "walks", "walking", "go",
    "goes", "going", "head", "heads", "slide", "slides",
];

fn skill_of(c: &Clause) -> Option<Skill> {
    use Skill::*;
    if c.any(STOP) || c.any_phrase(&["dont move", "do not move", "stand still", "stay still"]) {
        return Some(StandStill);
    }
    if c.prefix(&["celebrat", "cheer"])
        || c.any(&[
            "victory", "party", "dance", "dances", "dancing", "hooray", "hurray", "yay", "happy",
            "joy", "win", "won",
        ])
        || c.any_phrase(&["good job", "well done", "great job"])
    {
        return Some(Celebrate);
    }
    if c.any_phrase(&[
        "both hands",
        "both arms",
        "hands up",
        "arms up",
        "hands in the air",
        "arms in the air",
    ]) || c.prefix(&["surrender"])
    {
        return Some(BothHandsUp);
    }
    if c.prefix(&["wave", "waving", "greet"])
        || c.any(&["hello", "hi", "hey", "goodbye", "bye", "farewell"])
        || c.any_phrase(&["see you"])
    {
        return Some(Wave);
    }
    if c.prefix(&["rais", "lift", "reach"])
        || c.any_phrase(&[
            "put up",
            "puts up",
            "hold up",
            "holds up",
            "hand up",
            "arm up",
            "ask a question",
            "pick me",
        ])
        || c.prefix(&["volunteer"])
    {
        return Some(RaiseHand);
    }
    if c.prefix(&["kick", "punt"]) || c.any(&["ball", "goal"]) {
        return Some(Kick);
    }
    if c.prefix(&["squat", "crouch", "exercis"])
        || c.any_phrase(&["sit down", "get down", "bend your knees", "bend the knees"])
        || c.any(&["duck"])
    {
        return Some(Squat);
    }
    if c.prefix(&["turn", "spin", "rotat"])
        || c.any_phrase(&[
            "about face",
            "look behind",
            "face the other way",
            "look back",
        ])
    {
        return Some(TurnAround);
    }
    let lr = c.any(&["left", "right"]) && !c.any_phrase(&["right now", "right away"]);
    if c.prefix(&["sidestep", "shuffl", "strafe"])
        || c.any_phrase(&["side step", "side steps", "to the side", "step aside"])
        || c.any(&["sideways", "sidewards"])
        || (lr && c.any(STEP_VERBS))
    {
        return Some(SideStep);
    }
    if c.prefix(&["hop", "bounc", "jump", "leap", "bunny"]) && !c.prefix(&["hope"]) {
        let in_place = c.any_phrase(&[
            "in place",
            "on the spot",
            "up and down",
            "straight up",
            "same place",
        ]);
        let forward = c.any(&["forward", "forwards", "ahead"]);
        let hop_word = c.prefix(&["hop", "bounc", "bunny"]);
        return Some(if in_place || !(forward || hop_word) {
            JumpInPlace
        } else {
            HopForward
        });
    }
    if c.any(&["run", "runs", "running", "ran", "race", "races"])
        || c.prefix(&["jog", "sprint", "dash"])
    {
        return Some(Run);
    }
    let backward = c.any(&["backward", "backwards", "back", "retreat", "retreats"])
        || c.any_phrase(&["in reverse", "go away", "get away"]);
    if c.prefix(&[
        "walk", "stroll", "ambl", "march", "pac", "approach", "retreat",
    ]) || c.any(&[
        "come", "comes", "go", "goes", "move", "moves", "step", "steps", "backs",
    ]) {
        return Some(if backward { WalkBackward } else { WalkForward });
    }
    if c.any(&[
        "still",
        "motionless",
        "stand",
        "stands",
        "standing",
        "rest",
        "wait",
        "remain",
        "remains",
        "stay",
        "stays",
    ]) {
        return Some(StandStill);
    }
    None
}

const NUMBERS: &[(&str, usize)] = &[
    ("one", 1),
    ("two", 2),
    ("three", 3),
    ("four", 4),
    ("five", 5),
    ("six", 6),
    ("1", 1),
    ("2", 2),
    ("3", 3),
    ("4", 4),
    ("5", 5),
    ("6", 6),
];

fn mods_of(c: &Clause) -> Mods {
    // Speed: relative before absolute ("slow down" contains "slow").
    let speed = if c.any(&["slower"])
        || c.any_phrase(&[
            "slow down",
            "more slowly",
            "not so fast",
            "less fast",
            "calm down",
            "less quickly",
        ]) {
        Some(LevelChange::Down)
    } else if c.any(&["faster", "quicker"])
        || c.any_phrase(&["speed up", "more quickly", "pick up the pace", "hurry up"])
    {
        Some(LevelChange::Up)
    } else if c.any_phrase(&[
        "normal speed",
        "normal pace",
        "regular speed",
        "usual speed",
    ]) || c.any(&["normally", "steadily"])
    {
        Some(LevelChange::To(Level::Normal))
    } else if c.any(&[
        "slow",
        "slowly",
        "gently",
        "leisurely",
        "unhurriedly",
        "calmly",
        "carefully",
        "relaxed",
        "gentle",
    ]) || c.any_phrase(&["with care", "take it easy"])
    {
        Some(LevelChange::To(Level::Low))
    } else if c.any(&[
        "fast", "quickly", "quick", "rapidly", "briskly", "hurry", "swiftly", "speedy",
    ]) || c.any_phrase(&["with speed", "brisk pace"])
    {
        Some(LevelChange::To(Level::High))
    } else {
        None
    };
    // Amplitude.
    let little = c.w.iter().enumerate().any(|(i, x)| {
        x == "little"
            && c.w.get(i + 1).map(String::as_str) != Some("by")
            && (i == 0 || c.w[i - 1] != "a")
    });
    let amplitude = if c.any_phrase(&["not so high", "not as high", "less high", "less far"])
        || c.any(&[
            "lower",
            "smaller",
            "shorter",
            "narrower",
            "shallower",
            "less",
        ]) {
        Some(LevelChange::Down)
    } else if c.any(&[
        "higher", "bigger", "larger", "wider", "longer", "deeper", "taller", "further", "farther",
    ]) {
        Some(LevelChange::Up)
    } else if c.any(&[
        "high", "big", "large", "wide", "deep", "deeply", "far", "huge", "tall",
    ]) || c.any_phrase(&["long steps", "long strides", "all the way up"])
    {
        Some(LevelChange::To(Level::High))
    } else if c.any(&["low", "small", "slightly", "shallow", "tiny", "halfway"])
        || little
        || c.any_phrase(&["short steps", "shoulder height", "short strides"])
    {
        Some(LevelChange::To(Level::Low))
    } else {
        None
    };
    // Side.
    let side = if c.any(&["switch", "swap", "opposite"])
        || c.any_phrase(&[
            "other hand",
            "other arm",
            "other leg",
            "other foot",
            "other side",
            "other one",
        ]) {
        Some(SideChange::Flip)
    } else {
        let skip_right = c.any_phrase(&["right now", "right away", "all right", "thats right"]);
        c.w.iter().find_map(|x| match x.as_str() {
            "left" => Some(SideChange::To(Side::Left)),
            "right" if !skip_right => Some(SideChange::To(Side::Right)),
            _ => None,
        })
    };
    // Direction.
    let direction = if c.any(&["backward", "backwards", "back"]) || c.phrase("in reverse") {
        Some(Dir::Backward)
    } else if c.any(&["forward", "forwards", "ahead"]) {
        Some(Dir::Forward)
    } else if c.any_phrase(&["in place", "on the spot"]) {
        Some(Dir::InPlace)
    } else {
        None
    };
    // Repetitions.
    let reps = if c.any(&["again", "repeat"])
        || c.any_phrase(&["once more", "one more time", "another time"])
    {
        Some(RepsChange::More)
    } else if c.any(&["twice"]) || c.any_phrase(&["a couple of times", "a couple times"]) {
        Some(RepsChange::To(2))
    } else if c.any(&["thrice"]) || c.any_phrase(&["a few times"]) {
        Some(RepsChange::To(3))
    } else if c.phrase("several times") {
        Some(RepsChange::To(4))
    } else if c.has("once") {
        Some(RepsChange::To(1))
    } else {
        const COUNTED: &[&str] = &[
            "times",
            "hops",
            "jumps",
            "kicks",
            "squats",
            "waves",
            "reps",
            "repetitions",
        ];
        c.w.windows(2).find_map(|p| {
            let n = NUMBERS.iter().find(|(w, _)| *w == p[0])?.1;
            COUNTED
                .contains(&p[1].as_str())
                .then_some(RepsChange::To(n))
        })
    };
    let gradual = c.any(&["gradually", "progressively", "gradual"])
        || c.any_phrase(&["little by little", "bit by bit", "step by step"]);
    let greeting = if c.any(&["goodbye", "bye", "farewell"]) || c.phrase("see you") {
        Some(Greeting::Goodbye)
    } else if c.any(&["friend", "friends", "buddy", "pal"]) {
        Some(Greeting::Friend)
    } else if c.any(&[
        "hello",
        "hi",
        "hey",
        "greet",
        "greets",
        "greeting",
        "greetings",
    ]) {
        Some(Greeting::Hello)
    } else {
        None
    };
    Mods {
        speed,
        amplitude,
        side,
        direction,
        reps,
        gradual,
        greeting,
    }
}

const SEQ_WORDS: &[&[&str]] = &[
    &["and", "then"],
    &["followed", "by"],
    &["after", "that"],
    &["and", "afterwards"],
    &["afterwards"],
    &["then"],
    &["before"],
    &["next"],
];
const LEAD_APPEND: &[&[&str]] = &[
    &["and", "then"],
    &["after", "that"],
    &["then"],
    &["afterwards"],
    &["next"],
    &["also"],
    &["and"],
];

fn match_at(w: &[String], i: usize, p: &[&str]) -> bool {
    w.len() >= i + p.len() && p.iter().enumerate().all(|(k, x)| w[i + k] == *x)
}

/// Splits at sequence words ("then", "followed by", …).
fn split_sequence(w: &[String]) -> Vec<&[String]> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < w.len() {
        if let Some(p) = SEQ_WORDS.iter().find(|p| match_at(w, i, p)) {
            out.push(&w[start..i]);
            i += p.len();
            start = i;
        } else {
            i += 1;
        }
    }
    out.push(&w[start..]);
    out.into_iter().filter(|s| !s.is_empty()).collect()
}

impl Command {
    /// Parses a command or a prompt.
    pub fn parse(text: &str) -> Command {
        let mut w = words(text);
        // "please", "now", "robot" and fillers carry nothing.
        w.retain(|x| {
            !matches!(
                x.as_str(),
                "please" | "now" | "robot" | "digit" | "ok" | "okay"
            )
        });
        let mut mode = Mode::New;
        if let Some(p) = LEAD_APPEND.iter().find(|p| match_at(&w, 0, p)) {
            mode = Mode::Append;
            w.drain(..p.len());
        }
        let instead = w
            .iter()
            .any(|x| matches!(x.as_str(), "instead" | "rather" | "replace"));
        w.retain(|x| !matches!(x.as_str(), "instead" | "rather" | "replace" | "first"));
        if instead && mode == Mode::New {
            mode = Mode::Instead;
        }
        let mut parts: Vec<(Skill, Mods)> = Vec::new();
        let mut mods = Mods::default();
        for seg in split_sequence(&w) {
            // "and" joins two clauses when both name a skill ("stand still and raise
            // your right hand"); standing still beside a gesture is dropped.
            let mut clauses: Vec<&[String]> = Vec::new();
            let mut start = 0;
            for (i, x) in seg.iter().enumerate() {
                if x == "and"
                    && skill_of(&Clause { w: &seg[start..i] }).is_some()
                    && skill_of(&Clause { w: &seg[i + 1..] }).is_some()
                {
                    clauses.push(&seg[start..i]);
                    start = i + 1;
                }
            }
            clauses.push(&seg[start..]);
            let mut seg_parts: Vec<(Skill, Mods)> = Vec::new();
            for cl in clauses {
                let c = Clause { w: cl };
                let m = mods_of(&c);
                match skill_of(&c) {
                    Some(s) => seg_parts.push((s, m)),
                    None => merge(&mut mods, &m),
                }
            }
            if seg_parts.len() > 1 && seg_parts.iter().any(|(s, _)| *s != Skill::StandStill) {
                // Its modifiers go to the clause before it ("squats down and stands up
                // slowly"), or after it when it comes first.
                let mut kept: Vec<(Skill, Mods)> = Vec::new();
                let mut pending = Mods::default();
                for (s, m) in seg_parts {
                    if s == Skill::StandStill {
                        match kept.last_mut() {
                            Some(k) => merge(&mut k.1, &m),
                            None => merge(&mut pending, &m),
                        }
                    } else {
                        let mut with = std::mem::take(&mut pending);
                        merge(&mut with, &m);
                        kept.push((s, with));
                    }
                }
                seg_parts = kept;
            }
            parts.extend(seg_parts);
        }
        parts.truncate(MAX_PARTS);
        // Modifiers said apart from a skill apply to it ("walk forward, slowly").
        if parts.len() == 1 && !mods.is_empty() {
            let m = mods.clone();
            merge(&mut parts[0].1, &m);
            mods = Mods::default();
        }
        Command { parts, mods, mode }
    }
}

fn merge(into: &mut Mods, m: &Mods) {
    into.speed = m.speed.or(into.speed);
    into.amplitude = m.amplitude.or(into.amplitude);
    into.side = m.side.or(into.side);
    into.direction = m.direction.or(into.direction);
    into.reps = m.reps.or(into.reps);
    into.gradual |= m.gradual;
    into.greeting = m.greeting.or(into.greeting);
}

/// The outcome of applying a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Update {
    /// A structured intent.
    Intent(Intent),
    /// Free text (the command or current prompt named no known skill).
    Text(String),
}

/// Applies `command` to the intent of `current` (a prompt, possibly none).
pub fn update(current: Option<&str>, command: &str) -> Result<Update, crate::RefineError> {
    let command = crate::check_command(command)?;
    let cmd = Command::parse(command);
    let cur = current.map(str::trim).filter(|s| !s.is_empty());
    let cur_intent = cur.and_then(Intent::parse);
    let new_part = |s: Skill, m: &Mods| {
        let mut p = Part::new(s);
        p.apply(m);
        p
    };
    if !cmd.parts.is_empty() {
        let mut parts: Vec<Part> = match (&cur_intent, cmd.mode) {
            (Some(ci), Mode::Append) => {
                let mut v = ci.parts.clone();
                v.extend(cmd.parts.iter().map(|(s, m)| new_part(*s, m)));
                v
            }
            (Some(ci), Mode::Instead) => {
                let mut v = ci.parts.clone();
                let last = v.pop().expect("an intent has parts");
                let (s, m) = &cmd.parts[0];
                let mut p = last.with_skill(*s);
                p.apply(m);
                v.push(p);
                v.extend(cmd.parts[1..].iter().map(|(s, m)| new_part(*s, m)));
                v
            }
            (Some(ci), Mode::New)
                if ci.parts.len() == 1
                    && cmd.parts.len() == 1
                    && ci.parts[0].skill == cmd.parts[0].0 =>
            {
                // The same skill again: a refinement of the current one.
                let mut p = ci.parts[0].clone();
                p.apply(&cmd.parts[0].1);
                vec![p]
            }
            _ => cmd.parts.iter().map(|(s, m)| new_part(*s, m)).collect(),
        };
        if !cmd.mods.is_empty() {
            for p in &mut parts {
                p.apply(&cmd.mods);
            }
        }
        if parts.len() > MAX_PARTS {
            parts.drain(..parts.len() - MAX_PARTS);
        }
        return Ok(Update::Intent(Intent { parts }));
    }
    if cmd.mods.is_empty() {
        // Nothing we know: the command itself is the prompt.
        return Ok(Update::Text(command.to_string()));
    }
    match (cur_intent, cur) {
        (Some(mut ci), _) => {
            for p in &mut ci.parts {
                p.apply(&cmd.mods);
            }
            Ok(Update::Intent(ci))
        }
        (None, Some(text)) => Ok(Update::Text(format!("{text}, {command}"))),
        (None, None) => Err(crate::RefineError::NothingToRefine {
            command: command.to_string(),
        }),
    }
}

/// The new prompt for `command` applied to `current`.
pub fn refine_prompt(current: Option<&str>, command: &str) -> Result<String, crate::RefineError> {
    Ok(match update(current, command)? {
        Update::Intent(i) => i.render(),
        Update::Text(t) => t,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use human_motion::corpus::ALL_SKILLS;

    fn refine(cur: Option<&str>, cmd: &str) -> String {
        refine_prompt(cur, cmd).unwrap()
    }

    #[test]
    fn render_parse_round_trip() {
        let levels = [Level::Low, Level::Normal, Level::High];
        for skill in ALL_SKILLS {
            for speed in levels {
                for amplitude in levels {
                    for reps in [None, Some(1), Some(2), Some(3), Some(5)] {
                        for side in [None, Some(Side::Left), Some(Side::Right)] {
                            let mut p = Part::new(skill);
                            if skill != Skill::StandStill {
                                p.speed = speed;
                                if has_amplitude(skill) {
                                    p.amplitude = amplitude;
                                }
                                p.reps = reps;
                                if has_side(skill) && (side.is_some() || skill == Skill::TurnAround)
                                {
                                    p.side = side;
                                }
                            }
                            let i = Intent { parts: vec![p] };
                            let text = i.render();
                            assert_eq!(Intent::parse(&text), Some(i.clone()), "{text}");
                        }
                    }
                }
            }
        }
        let seq = Intent {
            parts: vec![
                Part::new(Skill::WalkForward),
                Part::new(Skill::Kick),
                Part::new(Skill::Wave),
            ],
        };
        assert_eq!(Intent::parse(&seq.render()), Some(seq));
    }

    #[test]
    fn paper_skills_parse() {
        let cases = [
            ("walk forward", Skill::WalkForward),
            ("hop forward", Skill::HopForward),
            ("raise your hand", Skill::RaiseHand),
            ("stand still and raise your right hand", Skill::RaiseHand),
            ("wave to a friend", Skill::Wave),
            ("step to the side gradually", Skill::SideStep),
            ("celebrate", Skill::Celebrate),
            ("kick slowly", Skill::Kick),
        ];
        for (t, s) in cases {
            assert_eq!(Intent::parse(t).map(|i| i.skills()), Some(vec![s]), "{t}");
        }
    }

    #[test]
    fn refinements() {
        let w = refine(None, "walk forward");
        assert_eq!(w, "a person walks forward");
        assert_eq!(
            refine(Some(&w), "slow down"),
            "a person walks forward slowly"
        );
        assert_eq!(
            refine(Some("a person walks forward quickly"), "slow down"),
            "a person walks forward"
        );
        assert_eq!(
            refine(Some("wave to a friend"), "use your left hand"),
            "a person waves to a friend with the left hand"
        );
        assert_eq!(
            refine(
                Some("a person walks forward"),
                "then kick with the left leg"
            ),
            "a person walks forward, then kicks with the left leg"
        );
        assert_eq!(
            refine(Some("a person walks forward slowly"), "hop instead"),
            "a person hops forward slowly"
        );
        assert_eq!(
            refine(Some("wave to a friend"), "stop"),
            "a person stands still"
        );
        assert_eq!(
            refine(Some("a person jumps in place"), "higher"),
            "a person jumps in place high"
        );
        assert_eq!(
            refine(Some("a person waves with the right hand"), "again"),
            "a person waves with the right hand twice"
        );
        assert_eq!(
            refine(None, "celebrate"),
            "a person celebrates by hopping with the arms up"
        );
        assert_eq!(
            refine(None, "say hello"),
            "a person waves hello with the right hand"
        );
        assert_eq!(refine(None, "do a backflip"), "do a backflip");
        assert!(matches!(
            refine_prompt(None, "slower"),
            Err(crate::RefineError::NothingToRefine { .. })
        ));
        assert!(matches!(
            refine_prompt(None, "  "),
            Err(crate::RefineError::EmptyCommand)
        ));
    }

    #[test]
    fn actions_reflect_modifiers() {
        let speed = |p: &str| match actions_for_prompt(p).unwrap()[0] {
            Action::WalkForward { speed, .. } => speed,
            ref a => panic!("{a:?}"),
        };
        assert!(speed("a person walks forward slowly") < speed("walk forward"));
        assert!(speed("walk forward quickly") > speed("walk forward"));
        let kick = |p: &str| match actions_for_prompt(p).unwrap()[0] {
            Action::Kick {
                side, duration_s, ..
            } => (side, duration_s),
            ref a => panic!("{a:?}"),
        };
        assert!(kick("kick slowly").1 > kick("kick").1);
        assert_eq!(kick("kick with the left leg").0, Side::Left);
        assert_eq!(actions_for_prompt("kick twice").unwrap().len(), 2);
        assert!(actions_for_prompt("do a backflip").is_none());
        match actions_for_prompt("wave to a friend three times").unwrap()[0] {
            Action::Wave { waves, side, .. } => {
                assert_eq!(waves, 3);
                assert_eq!(side, Side::Right);
            }
            ref a => panic!("{a:?}"),
        }
    }

    /// Every skill's actions make a motion that passes the corpus's semantic check.
    #[test]
    fn actions_make_motion_that_passes_checks() {
        for skill in ALL_SKILLS {
            for (speed, amplitude) in [
                (Level::Normal, Level::Normal),
                (Level::Low, Level::Low),
                (Level::High, Level::High),
            ] {
                let mut p = Part::new(skill);
                p.speed = speed;
                p.amplitude = amplitude;
                let i = Intent { parts: vec![p] };
                let prompt = i.render();
                let actions = actions_for_prompt(&prompt).unwrap();
                let a = &actions[0];
                let m = human_motion::corpus::motion_of(std::slice::from_ref(a), 7);
                // "to shoulder height" is not the corpus's raise (wrist over the head),
                // which is what the check asks for.
                if matches!(skill, Skill::RaiseHand | Skill::BothHandsUp) && amplitude == Level::Low
                {
                    assert!(m.num_frames() > 0);
                    continue;
                }
                let r = human_motion::checks::check_action(a, &m);
                assert!(r.passed, "{prompt}: {a:?}: {r:?}");
            }
        }
    }
}
