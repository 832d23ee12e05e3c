//! A procedural corpus of captioned human motion on the 22-joint skeleton.
//!
//! Each clip is one skill (walk forward, hop, wave, kick, …) or a sequence of two or
//! three ("… then …"), with parameters (speed, step length, side, height, amplitude,
//! repetitions, duration) drawn continuously from a seed, and several captions worded
//! from templates and synonyms that reflect the parameters. Motion is made by a body
//! model: footstep plans with planted feet, a pelvis that follows the support, ballistic
//! flight for jumps, analytic leg IK and aimed arm bones, and the skeleton's forward
//! kinematics, so bone lengths are exact, feet do not slide while planted and nothing
//! goes below the floor. Everything is deterministic for a seed.
//!
//! Train and validation differ in wording: some sentence templates and synonyms are
//! held out and appear only in validation captions (see [`captions`]).

use std::ops::Range;

use nalgebra::Vector2;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use crate::dataset::{Caption, MotionText, MotionTextDataset, Split};
use crate::motion::Motion;
use crate::skeleton::{FPS, Skeleton};

mod body;
pub mod captions;
mod curves;
mod gait;
mod gestures;
mod jumps;
mod kick;
mod locomotion;
mod sequence;
mod squat;
mod stand;

use body::{Body, Controls};

/// Left or right (a hand, a leg, a direction).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Side {
    /// The person's left (+y when facing +x).
    Left,
    /// The person's right.
    Right,
}

impl Side {
    /// +1 for left, −1 for right.
    pub fn sign(self) -> f64 {
        match self {
            Side::Left => 1.0,
            Side::Right => -1.0,
        }
    }
    /// 0 for left, 1 for right.
    pub fn index(self) -> usize {
        match self {
            Side::Left => 0,
            Side::Right => 1,
        }
    }
    /// The other side.
    pub fn other(self) -> Side {
        match self {
            Side::Left => Side::Right,
            Side::Right => Side::Left,
        }
    }
    /// "left" or "right".
    pub fn word(self) -> &'static str {
        match self {
            Side::Left => "left",
            Side::Right => "right",
        }
    }
    fn random(rng: &mut impl Rng) -> Side {
        if rng.random::<bool>() {
            Side::Left
        } else {
            Side::Right
        }
    }
}

/// The skills the corpus covers.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Skill {
    /// Walk forward.
    WalkForward,
    /// Walk backward.
    WalkBackward,
    /// Run forward.
    Run,
    /// Hop forward (two-footed jumps that travel).
    HopForward,
    /// Jump in place.
    JumpInPlace,
    /// Celebrate: cheer with small hops and arms swinging overhead.
    Celebrate,
    /// Raise one hand above the head.
    RaiseHand,
    /// Raise both hands above the head.
    BothHandsUp,
    /// Wave a hand above the shoulder.
    Wave,
    /// Step to the side gradually.
    SideStep,
    /// Kick with one leg.
    Kick,
    /// Turn around (about half a turn) on the spot.
    TurnAround,
    /// Squat down and stand up.
    Squat,
    /// Stand still.
    StandStill,
}

/// Every skill, in a fixed order.
pub const ALL_SKILLS: [Skill; 14] = [
    Skill::WalkForward,
    Skill::WalkBackward,
    Skill::Run,
    Skill::HopForward,
    Skill::JumpInPlace,
    Skill::Celebrate,
    Skill::RaiseHand,
    Skill::BothHandsUp,
    Skill::Wave,
    Skill::SideStep,
    Skill::Kick,
    Skill::TurnAround,
    Skill::Squat,
    Skill::StandStill,
];

impl Skill {
    /// snake_case name, e.g. "walk_forward".
    pub fn name(self) -> &'static str {
        match self {
            Skill::WalkForward => "walk_forward",
            Skill::WalkBackward => "walk_backward",
            Skill::Run => "run",
            Skill::HopForward => "hop_forward",
            Skill::JumpInPlace => "jump_in_place",
            Skill::Celebrate => "celebrate",
            Skill::RaiseHand => "raise_hand",
            Skill::BothHandsUp => "both_hands_up",
            Skill::Wave => "wave",
            Skill::SideStep => "side_step",
            Skill::Kick => "kick",
            Skill::TurnAround => "turn_around",
            Skill::Squat => "squat",
            Skill::StandStill => "stand_still",
        }
    }
}

/// One skill with its parameters (SI units, radians).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "skill", rename_all = "snake_case")]
pub enum Action {
    /// Walk forward.
    WalkForward {
        /// Walking speed, m/s.
        speed: f64,
        /// Distance between successive left and right footprints, m.
        step_length: f64,
        /// Number of steps.
        steps: usize,
    },
    /// Walk backward.
    WalkBackward {
        /// Speed, m/s.
        speed: f64,
        /// Step length, m.
        step_length: f64,
        /// Number of steps.
        steps: usize,
    },
    /// Run forward.
    Run {
        /// Top speed, m/s.
        speed: f64,
        /// Step length at top speed, m.
        step_length: f64,
        /// Number of steps.
        steps: usize,
    },
    /// Two-footed hops forward.
    HopForward {
        /// Distance of each hop, m.
        distance: f64,
        /// Rise of the pelvis in flight, m.
        height: f64,
        /// Number of hops.
        hops: usize,
    },
    /// Jumps in place.
    JumpInPlace {
        /// Rise of the pelvis in flight, m.
        height: f64,
        /// Number of jumps.
        jumps: usize,
    },
    /// Cheer: small hops with both arms swinging overhead.
    Celebrate {
        /// Rise of the pelvis in each hop, m.
        height: f64,
        /// Number of hops.
        hops: usize,
        /// How far the arms swing, 0..1.
        arm_amplitude: f64,
    },
    /// Raise one hand above the head and lower it.
    RaiseHand {
        /// Which hand.
        side: Side,
        /// Upper-arm elevation from hanging, rad (π = straight up).
        elevation: f64,
        /// Seconds to raise (and to lower).
        raise_s: f64,
        /// Seconds held up.
        hold_s: f64,
    },
    /// Raise both hands above the head.
    BothHandsUp {
        /// Upper-arm elevation, rad.
        elevation: f64,
        /// Outward spread of the arms from the forward plane, rad.
        spread: f64,
        /// Seconds held up.
        hold_s: f64,
    },
    /// Wave one hand above the shoulder.
    Wave {
        /// Which hand.
        side: Side,
        /// Waves per second.
        frequency_hz: f64,
        /// Number of back-and-forth waves.
        waves: usize,
        /// Swing of the forearm to each side, rad.
        amplitude: f64,
    },
    /// Step sideways, one foot leading and the other closing.
    SideStep {
        /// Direction of travel.
        side: Side,
        /// How far the leading foot steps out, m.
        step_width: f64,
        /// Number of step-and-close pairs.
        steps: usize,
        /// Seconds per foot movement.
        step_s: f64,
    },
    /// Kick with one leg.
    Kick {
        /// The kicking leg.
        side: Side,
        /// Peak ankle height, m.
        height: f64,
        /// Seconds from lift-off to touch-down (under 0.9 s reads as quick).
        duration_s: f64,
    },
    /// Turn around on the spot.
    TurnAround {
        /// Direction of the turn (left = counter-clockwise seen from above).
        side: Side,
        /// Angle turned, rad.
        angle: f64,
        /// Seconds per step.
        step_s: f64,
    },
    /// Squat down and up.
    Squat {
        /// Pelvis drop, m.
        depth: f64,
        /// Number of squats.
        reps: usize,
        /// Seconds per squat.
        rep_s: f64,
    },
    /// Stand still.
    StandStill {
        /// Seconds.
        duration_s: f64,
    },
}

impl Action {
    /// The skill.
    pub fn skill(&self) -> Skill {
        match self {
            Action::WalkForward { .. } => Skill::WalkForward,
            Action::WalkBackward { .. } => Skill::WalkBackward,
            Action::Run { .. } => Skill::Run,
            Action::HopForward { .. } => Skill::HopForward,
            Action::JumpInPlace { .. } => Skill::JumpInPlace,
            Action::Celebrate { .. } => Skill::Celebrate,
            Action::RaiseHand { .. } => Skill::RaiseHand,
            Action::BothHandsUp { .. } => Skill::BothHandsUp,
            Action::Wave { .. } => Skill::Wave,
            Action::SideStep { .. } => Skill::SideStep,
            Action::Kick { .. } => Skill::Kick,
            Action::TurnAround { .. } => Skill::TurnAround,
            Action::Squat { .. } => Skill::Squat,
            Action::StandStill { .. } => Skill::StandStill,
        }
    }

    /// The side the action is about, where it has one.
    pub fn side(&self) -> Option<Side> {
        match self {
            Action::RaiseHand { side, .. }
            | Action::Wave { side, .. }
            | Action::SideStep { side, .. }
            | Action::Kick { side, .. }
            | Action::TurnAround { side, .. } => Some(*side),
            _ => None,
        }
    }

    /// Draws parameters for `skill` so that the action lasts at most about `max_s`
    /// seconds (and at least about 2 s where the skill allows).
    pub fn sample(skill: Skill, rng: &mut impl Rng, max_s: f64) -> Action {
        let max_s = max_s.max(2.0);
        match skill {
            Skill::WalkForward
            | Skill::WalkBackward
            | Skill::Run
            | Skill::SideStep
            | Skill::TurnAround => locomotion::sample(skill, rng, max_s),
            Skill::HopForward | Skill::JumpInPlace | Skill::Celebrate => {
                jumps::sample(skill, rng, max_s)
            }
            Skill::RaiseHand | Skill::BothHandsUp | Skill::Wave => {
                gestures::sample(skill, rng, max_s)
            }
            Skill::Kick => kick::sample(rng, max_s),
            Skill::Squat => squat::sample(rng, max_s),
            Skill::StandStill => stand::sample(rng, max_s),
        }
    }
}

/// Per-clip body style: how a particular "person" stands and moves.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Style {
    /// Distance between the ankle centres when standing, m.
    pub width: f64,
    /// Scale of arm swing.
    pub arm_swing: f64,
}

impl Style {
    fn random(rng: &mut impl Rng) -> Style {
        Style {
            width: rng.random_range(0.17..0.27),
            arm_swing: rng.random_range(0.7..1.3),
        }
    }
}

/// The controls of one action, starting neutral at the origin facing +x and ending
/// neutral; `lead_in`/`lead_out` frames at either end have both feet planted.
pub(crate) struct Take {
    pub frames: Vec<Controls>,
    pub lead_in: usize,
    pub lead_out: usize,
}

fn generate_take(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    match action.skill() {
        Skill::WalkForward
        | Skill::WalkBackward
        | Skill::Run
        | Skill::SideStep
        | Skill::TurnAround => locomotion::generate(action, body, style, rng),
        Skill::HopForward | Skill::JumpInPlace | Skill::Celebrate => {
            jumps::generate(action, body, style, rng)
        }
        Skill::RaiseHand | Skill::BothHandsUp | Skill::Wave => {
            gestures::generate(action, body, style, rng)
        }
        Skill::Kick => kick::generate(action, body, style, rng),
        Skill::Squat => squat::generate(action, body, style, rng),
        Skill::StandStill => stand::generate(action, body, style, rng),
    }
}

/// The part of a clip's frames that one action occupies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Segment {
    /// The action.
    pub action: Action,
    /// Its frames in the clip (neighbouring segments share their blended frames).
    pub frames: Range<usize>,
}

/// A generated clip.
#[derive(Debug, Clone)]
pub struct Clip {
    /// Identifier, `corpus-<seed>-<index>`.
    pub id: String,
    /// Which split the clip belongs to (decides its captions' wording).
    pub split: Split,
    /// The actions in order, each with its frames.
    pub segments: Vec<Segment>,
    /// The motion (20 fps, project frame, starting at the origin facing +x).
    pub motion: Motion,
    /// Captions, all worded for `split`.
    pub captions: Vec<String>,
}

impl Clip {
    /// Skills in order (one for a single-skill clip).
    pub fn skills(&self) -> Vec<Skill> {
        self.segments.iter().map(|s| s.action.skill()).collect()
    }

    /// A label such as "wave" or "walk_forward then kick".
    pub fn label(&self) -> String {
        self.skills()
            .iter()
            .map(|s| s.name())
            .collect::<Vec<_>>()
            .join(" then ")
    }

    /// The clip as a dataset item.
    pub fn to_motion_text(&self) -> MotionText {
        MotionText {
            name: self.id.clone(),
            motion: self.motion.clone(),
            features: None,
            captions: self.captions.iter().map(Caption::whole).collect(),
        }
    }
}

/// Settings of the corpus.
#[derive(Debug, Clone)]
pub struct CorpusConfig {
    /// Seed; the same seed gives the same corpus.
    pub seed: u64,
    /// Number of clips.
    pub count: usize,
    /// Fraction of clips in the validation split (held-out wording).
    pub validation_fraction: f64,
    /// Fraction of clips that are sequences of two or three skills.
    pub sequence_fraction: f64,
    /// Captions per clip.
    pub captions_per_clip: usize,
    /// Skills to draw from (all when empty).
    pub skills: Vec<Skill>,
}

impl CorpusConfig {
    /// Defaults: 15 % validation, 20 % sequences, 8 captions per clip, all skills.
    pub fn new(seed: u64, count: usize) -> Self {
        Self {
            seed,
            count,
            validation_fraction: 0.15,
            sequence_fraction: 0.2,
            captions_per_clip: 8,
            skills: Vec::new(),
        }
    }
}

/// A generated corpus.
#[derive(Debug, Clone)]
pub struct Corpus {
    /// The clips, train and validation mixed (see [`Clip::split`]).
    pub clips: Vec<Clip>,
}

/// Generates `count` clips from `seed` with the default settings.
pub fn generate(seed: u64, count: usize) -> Corpus {
    Corpus::generate(&CorpusConfig::new(seed, count))
}

impl Corpus {
    /// Generates a corpus. Clip `i` depends only on the seed and `i`.
    pub fn generate(config: &CorpusConfig) -> Corpus {
        Corpus {
            clips: (0..config.count)
                .map(|i| generate_clip(config, i))
                .collect(),
        }
    }

    /// Clips of one split.
    pub fn split(&self, split: Split) -> impl Iterator<Item = &Clip> {
        self.clips.iter().filter(move |c| c.split == split)
    }

    /// The corpus as a dataset a trainer can sample (motion, caption) pairs from.
    pub fn to_dataset(&self) -> MotionTextDataset {
        MotionTextDataset {
            train: self.split(Split::Train).map(Clip::to_motion_text).collect(),
            validation: self
                .split(Split::Validation)
                .map(Clip::to_motion_text)
                .collect(),
        }
    }
}

fn clip_rng(seed: u64, index: usize) -> ChaCha8Rng {
    // SplitMix64 of (seed, index), so clip streams are independent.
    let mut z = seed ^ (index as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    ChaCha8Rng::seed_from_u64(z ^ (z >> 31))
}

/// Longest clip, seconds.
pub const MAX_DURATION_S: f64 = 10.0;
/// Shortest clip, seconds.
pub const MIN_DURATION_S: f64 = 2.0;

/// Generates clip `index` of a corpus.
pub fn generate_clip(config: &CorpusConfig, index: usize) -> Clip {
    let mut rng = clip_rng(config.seed, index);
    let split = if rng.random::<f64>() < config.validation_fraction {
        Split::Validation
    } else {
        Split::Train
    };
    let pool: &[Skill] = if config.skills.is_empty() {
        &ALL_SKILLS
    } else {
        &config.skills
    };
    let parts = if rng.random::<f64>() < config.sequence_fraction {
        if rng.random::<f64>() < 0.25 { 3 } else { 2 }
    } else {
        1
    };
    let mut skills: Vec<Skill> = Vec::new();
    while skills.len() < parts {
        let s = pool[rng.random_range(0..pool.len())];
        if skills.last() == Some(&s) && pool.len() > 1 {
            continue;
        }
        skills.push(s);
    }
    let total = rng.random_range(MIN_DURATION_S + 1.0..MAX_DURATION_S);
    let budget = (total / parts as f64).max(if parts > 1 { 2.5 } else { 2.0 });
    let mut actions: Vec<Action> = skills
        .iter()
        .map(|&s| Action::sample(s, &mut rng, budget))
        .collect();
    // A sequence that came out longer than a clip may be loses its last part.
    let max_frames = (MAX_DURATION_S * FPS as f64) as usize;
    let (motion, segments) = loop {
        let mut render_rng = rng.clone();
        let (motion, segments) = render(&actions, &mut render_rng);
        if motion.num_frames() <= max_frames || actions.len() == 1 {
            rng = render_rng;
            break (motion, segments);
        }
        actions.pop();
    };
    let captions = captions::caption_clip(&actions, split, config.captions_per_clip, &mut rng);
    Clip {
        id: format!("corpus-{}-{index}", config.seed),
        split,
        segments,
        motion,
        captions,
    }
}

/// Makes the motion of a sequence of actions (a single action is a sequence of one),
/// deterministic for `seed`. Useful to test checks on a motion of known content.
pub fn motion_of(actions: &[Action], seed: u64) -> Motion {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    render(actions, &mut rng).0
}

fn render(actions: &[Action], rng: &mut ChaCha8Rng) -> (Motion, Vec<Segment>) {
    let body = Body::new(Skeleton::default());
    let style = Style::random(rng);
    let takes: Vec<Take> = actions
        .iter()
        .map(|a| generate_take(a, &body, &style, rng))
        .collect();
    let (mut frames, ranges) = sequence::chain(&body, takes, rng);
    // Pad a short clip with standing still; an over-long single action (never drawn by
    // the samplers, possible for hand-made actions) is cut at the clip limit.
    let min_frames = (MIN_DURATION_S * FPS as f64).ceil() as usize;
    while frames.len() < min_frames {
        let last = *frames.last().expect("takes are never empty");
        frames.push(last);
    }
    if actions.len() == 1 {
        frames.truncate((MAX_DURATION_S * FPS as f64) as usize);
    }
    body.settle_pelvis(&mut frames);
    let motion_frames = frames
        .iter()
        .map(|c| body.solve(c).map(|p| [p.x as f32, p.y as f32, p.z as f32]))
        .collect();
    let motion = Motion {
        fps: FPS,
        frames: motion_frames,
    };
    let n = motion.num_frames();
    let segments = actions
        .iter()
        .zip(ranges)
        .map(|(a, r)| Segment {
            action: a.clone(),
            frames: r.start.min(n)..r.end.min(n),
        })
        .collect();
    (motion, segments)
}

/// Seconds to frames (at least one).
pub(crate) fn frames_for(seconds: f64) -> usize {
    ((seconds * FPS as f64).round() as usize).max(1)
}

/// Standing controls for `n` frames at the origin.
pub(crate) fn hold(body: &Body, style: &Style, n: usize) -> Vec<Controls> {
    vec![Controls::standing(body, style.width); n]
}

/// Neutral standing pose where a take's last frame stands: yaw and centre of its feet.
pub(crate) fn end_pose(body: &Body, c: &Controls) -> (f64, Vector2<f64>) {
    let yaw = (c.feet[0].yaw + c.feet[1].yaw) / 2.0;
    let mid = (c.feet[0].ankle.xy() + c.feet[1].ankle.xy()) / 2.0;
    (
        yaw,
        mid + Vector2::new(yaw.cos(), yaw.sin()) * body.ankle_back,
    )
}
