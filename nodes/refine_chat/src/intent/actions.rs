//! Intent → concrete corpus [`Action`]s whose parameters follow the modifiers (slowly →
//! lower speed / longer duration, higher → more height, twice → two repetitions, …).
//!
//! The numbers are the corpus's own: each value lies in the range the corpus generator
//! samples for that parameter (`Action::sample` in `human_motion::corpus`, per skill in
//! its `locomotion`, `jumps`, `gestures`, `kick`, `squat` and `stand` modules), and where
//! the corpus captions a parameter with a word (`human_motion::corpus::captions`: "slowly",
//! "quickly", "high"), the low and high levels lie on the side of its threshold that the
//! word says. The exceptions are noted where they are.

use human_motion::corpus::{Action, Side, Skill};

use super::{Intent, Level, Part};

impl Intent {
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

/// A parameter's value at each level of its modifier (for a duration, the low speed
/// level has the longest).
#[derive(Debug, Clone, Copy)]
struct Levels {
    low: f64,
    normal: f64,
    high: f64,
}

impl Levels {
    fn at(self, l: Level) -> f64 {
        match l {
            Level::Low => self.low,
            Level::Normal => self.normal,
            Level::High => self.high,
        }
    }
}

/// How many of something an action does (steps, hops, waves): `unsaid` when no
/// repetitions are said, else the number said, kept within `fewest..=most`.
#[derive(Debug, Clone, Copy)]
struct Count {
    unsaid: usize,
    fewest: usize,
    most: usize,
}

impl Count {
    fn of(self, reps: Option<usize>) -> usize {
        reps.unwrap_or(self.unsaid).clamp(self.fewest, self.most)
    }
}

/// A gait (walking forward or backward, running): its speed, and its step length by the
/// corpus's law `base + per_speed · speed`, times a stride factor for the amplitude,
/// clamped where the corpus clamps it.
#[derive(Debug, Clone, Copy)]
struct Gait {
    /// Speed, m/s, per speed level.
    speed_m_s: Levels,
    /// Step length at zero speed, m.
    step_base_m: f64,
    /// Step length gained per m/s of speed, s.
    step_per_speed_s: f64,
    /// Factor on the step length per amplitude level.
    stride: Levels,
    /// Shortest and longest step, m, where the corpus clamps the step length.
    step_bounds_m: Option<(f64, f64)>,
    /// Steps of one repetition.
    steps: usize,
    /// Repetitions.
    reps: Count,
}

impl Gait {
    /// (speed, step length, steps) for a part.
    fn of(&self, p: &Part) -> (f64, f64, usize) {
        let speed = self.speed_m_s.at(p.speed);
        let step = (self.step_base_m + self.step_per_speed_s * speed) * self.stride.at(p.amplitude);
        let step_length = match self.step_bounds_m {
            Some((shortest, longest)) => step.clamp(shortest, longest),
            None => step,
        };
        (speed, step_length, self.steps * self.reps.of(p.reps))
    }
}

// ---------------------------------------------------------------------------------------
// Travel (the corpus's `locomotion` module).

/// Walking forward: speeds in the corpus's 0.5–1.7 m/s, slow below and fast above the 0.9
/// and 1.45 m/s where its captions say "slowly" and "quickly"; the corpus's step-length
/// law and clamp, with the amplitude stretching it ±15 % where the corpus jitters it ±10 %;
/// six steps a repetition (the corpus samples at least three), at most two repetitions.
const WALK_FORWARD: Gait = Gait {
    speed_m_s: Levels {
        low: 0.7,
        normal: 1.2,
        high: 1.6,
    },
    step_base_m: 0.36,
    step_per_speed_s: 0.22,
    stride: Levels {
        low: 0.85,
        normal: 1.0,
        high: 1.15,
    },
    step_bounds_m: Some((0.35, 0.8)),
    steps: 6,
    reps: Count {
        unsaid: 1,
        fewest: 1,
        most: 2,
    },
};

/// Walking backward: speeds in the corpus's 0.4–1.0 m/s, slow below and fast above its
/// captions' 0.6 and 0.85 m/s; the corpus's step-length law and clamp, stretched as
/// walking forward; five steps a repetition (the corpus samples at least three), at most
/// two repetitions.
const WALK_BACKWARD: Gait = Gait {
    speed_m_s: Levels {
        low: 0.45,
        normal: 0.72,
        high: 0.95,
    },
    step_base_m: 0.24,
    step_per_speed_s: 0.2,
    stride: WALK_FORWARD.stride,
    step_bounds_m: Some((0.25, 0.5)),
    steps: 5,
    reps: WALK_FORWARD.reps,
};

/// Running: speeds in the corpus's 2.4–3.6 m/s, slow below and fast above its captions'
/// 2.7 and 3.2 m/s; the corpus's step-length law (which it does not clamp), the amplitude
/// stretching it within −10 % and +8 % where the corpus jitters it by ±8 %; eight steps a
/// repetition (the corpus samples at least six), at most two repetitions.
const RUN: Gait = Gait {
    speed_m_s: Levels {
        low: 2.5,
        normal: 2.95,
        high: 3.4,
    },
    step_base_m: 0.55,
    step_per_speed_s: 0.2,
    stride: Levels {
        low: 0.9,
        normal: 1.0,
        high: 1.08,
    },
    step_bounds_m: None,
    steps: 8,
    reps: WALK_FORWARD.reps,
};

/// How far the leading foot of a side step steps out, m, per amplitude level: in the
/// corpus's 0.22–0.45 m.
const SIDE_STEP_WIDTH_M: Levels = Levels {
    low: 0.24,
    normal: 0.32,
    high: 0.43,
};

/// Seconds per foot movement of a side step, per speed level: in the corpus's 0.45–0.85 s,
/// slow above and fast below the 0.7 and 0.5 s where its captions say "slowly" and
/// "quickly".
const SIDE_STEP_S: Levels = Levels {
    low: 0.8,
    normal: 0.6,
    high: 0.47,
};

/// What "gradually" adds to each foot movement of a side step, s. The corpus captions
/// side steps "gradually" whatever their parameters; this is the refiner's own reading.
const GRADUAL_EXTRA_STEP_S: f64 = 0.05;

/// Step-and-close pairs of a side step: at most the corpus's five.
const SIDE_STEPS: Count = Count {
    unsaid: 3,
    fewest: 1,
    most: 5,
};

/// The side of a turn when none is said (a part of another skill defaults to the right,
/// see [`Part::new`]).
const UNSAID_TURN_SIDE: Side = Side::Left;

/// A half turn, rad: in the corpus's 2.7–3.5 rad.
const TURN_ANGLE_RAD: f64 = std::f64::consts::PI;

/// Seconds per step of a turn, per speed level: in the corpus's 0.4–0.7 s.
const TURN_STEP_S: Levels = Levels {
    low: 0.68,
    normal: 0.55,
    high: 0.42,
};

// ---------------------------------------------------------------------------------------
// Jumps (the corpus's `jumps` module).

/// Distance of each hop forward, m, per amplitude level: in the corpus's 0.25–0.8 m.
const HOP_DISTANCE_M: Levels = Levels {
    low: 0.3,
    normal: 0.5,
    high: 0.7,
};

/// Factor on the hop distance per speed level (a quicker hop goes further); the product
/// spans 0.24–0.77 m, its low end a hair under the corpus's 0.25 m.
const HOP_DISTANCE_BY_SPEED: Levels = Levels {
    low: 0.8,
    normal: 1.0,
    high: 1.1,
};

/// Rise of the pelvis in a hop forward, m, per amplitude level: in the corpus's
/// 0.08–0.22 m.
const HOP_HEIGHT_M: Levels = Levels {
    low: 0.09,
    normal: 0.15,
    high: 0.21,
};

/// Hops forward: within the corpus's 1–4.
const HOPS: Count = Count {
    unsaid: 2,
    fewest: 1,
    most: 4,
};

/// Rise of the pelvis in a jump in place, m, per amplitude level: in the corpus's
/// 0.1–0.3 m, high above the 0.22 m where its captions say "high".
const JUMP_HEIGHT_M: Levels = Levels {
    low: 0.11,
    normal: 0.18,
    high: 0.27,
};

/// Jumps in place: within the corpus's 1–3.
const JUMPS: Count = Count {
    unsaid: 1,
    fewest: 1,
    most: 3,
};

/// Rise of the pelvis in each celebration hop, m, per amplitude level: in the corpus's
/// 0.06–0.14 m.
const CELEBRATE_HEIGHT_M: Levels = Levels {
    low: 0.07,
    normal: 0.1,
    high: 0.13,
};

/// How far the arms swing when celebrating (0..1), per amplitude level: in the corpus's
/// 0.5–1.0.
const CELEBRATE_ARM_AMPLITUDE: Levels = Levels {
    low: 0.55,
    normal: 0.75,
    high: 0.95,
};

/// Celebration hops: at most the corpus's six (it samples at least two).
const CELEBRATE_HOPS: Count = Count {
    unsaid: 4,
    fewest: 1,
    most: 6,
};

// ---------------------------------------------------------------------------------------
// Gestures (the corpus's `gestures` module), kicks and squats.

/// Upper-arm elevation of a raised hand, rad (π = straight up), per amplitude level:
/// normal and high in the corpus's 2.45–3.05 rad; low is shoulder height, below the
/// corpus's range ("to shoulder height" is not a corpus raise).
const RAISE_ELEVATION_RAD: Levels = Levels {
    low: 1.7,
    normal: 2.75,
    high: 3.05,
};

/// Seconds to raise (and to lower) a hand, per speed level: in the corpus's 0.5–1.2 s,
/// slow above and fast below the 1.0 and 0.65 s where its captions say "slowly" and
/// "quickly".
const RAISE_S: Levels = Levels {
    low: 1.15,
    normal: 0.85,
    high: 0.55,
};

/// Seconds a raised hand is held up, per speed level: in the corpus's 0.5–2.5 s.
const RAISE_HOLD_S: Levels = Levels {
    low: 1.5,
    normal: 1.0,
    high: 0.7,
};

/// Upper-arm elevation of both hands up, rad, per amplitude level: normal and high in the
/// corpus's 2.5–3.05 rad; low is about shoulder height, below it (as for one hand).
const BOTH_HANDS_ELEVATION_RAD: Levels = Levels {
    low: 1.8,
    normal: 2.8,
    high: 3.05,
};

/// Outward spread of both raised arms, rad: the middle of the corpus's 0.2–0.8 rad.
const BOTH_HANDS_SPREAD_RAD: f64 = 0.5;

/// Seconds both hands are held up, per speed level: in the corpus's 0.6–3.0 s.
const BOTH_HANDS_HOLD_S: Levels = Levels {
    low: 2.0,
    normal: 1.5,
    high: 0.9,
};

/// Waves per second, per speed level: in the corpus's 1.5–3.0 Hz.
const WAVE_FREQUENCY_HZ: Levels = Levels {
    low: 1.5,
    normal: 2.2,
    high: 2.9,
};

/// Swing of the forearm to each side of a wave, rad, per amplitude level: in the corpus's
/// 0.25–0.5 rad.
const WAVE_AMPLITUDE_RAD: Levels = Levels {
    low: 0.27,
    normal: 0.37,
    high: 0.48,
};

/// Back-and-forth waves: within the corpus's 2–5.
const WAVES: Count = Count {
    unsaid: 3,
    fewest: 2,
    most: 5,
};

/// Peak ankle height of a kick, m, per amplitude level: in the corpus's 0.35–0.75 m.
const KICK_HEIGHT_M: Levels = Levels {
    low: 0.4,
    normal: 0.55,
    high: 0.72,
};

/// Seconds from lift-off to touch-down of a kick, per speed level: low in the corpus's
/// slow band (1.3–2.0 s), high in its quick one (0.55–0.85 s), normal between the two.
const KICK_DURATION_S: Levels = Levels {
    low: 1.6,
    normal: 0.95,
    high: 0.65,
};

/// Pelvis drop of a squat, m, per amplitude level: in the corpus's 0.2–0.45 m.
const SQUAT_DEPTH_M: Levels = Levels {
    low: 0.22,
    normal: 0.32,
    high: 0.43,
};

/// Seconds per squat, per speed level: in the corpus's 1.2–2.4 s.
const SQUAT_S: Levels = Levels {
    low: 2.3,
    normal: 1.8,
    high: 1.3,
};

/// Squats: within the corpus's 1–3.
const SQUATS: Count = Count {
    unsaid: 1,
    fewest: 1,
    most: 3,
};

/// Repetitions of a skill the corpus does once an action (raising a hand or both, a
/// kick): repeated as actions, at most three.
const REPEATED_ACTIONS: Count = Count {
    unsaid: 1,
    fewest: 1,
    most: 3,
};

/// Seconds of standing still: in the corpus's 2–6 s.
const STAND_STILL_S: f64 = 3.0;

// ---------------------------------------------------------------------------------------

fn part_actions(p: &Part) -> Vec<Action> {
    let action = match p.skill {
        Skill::WalkForward | Skill::WalkBackward | Skill::Run => gait(p),
        Skill::SideStep => side_step(p),
        Skill::TurnAround => turn_around(p),
        Skill::HopForward | Skill::JumpInPlace | Skill::Celebrate => jump(p),
        Skill::RaiseHand | Skill::BothHandsUp | Skill::Wave => gesture(p),
        Skill::Kick => Action::Kick {
            side: side(p),
            height: KICK_HEIGHT_M.at(p.amplitude),
            duration_s: KICK_DURATION_S.at(p.speed),
        },
        Skill::Squat => Action::Squat {
            depth: SQUAT_DEPTH_M.at(p.amplitude),
            reps: SQUATS.of(p.reps),
            rep_s: SQUAT_S.at(p.speed),
        },
        Skill::StandStill => Action::StandStill {
            duration_s: STAND_STILL_S,
        },
    };
    let n = match p.skill {
        Skill::RaiseHand | Skill::BothHandsUp | Skill::Kick => REPEATED_ACTIONS.of(p.reps),
        _ => 1,
    };
    vec![action; n]
}

/// The hand or leg (a part without one uses the right, as [`Part::new`] does).
fn side(p: &Part) -> Side {
    p.side.unwrap_or(Side::Right)
}

fn gait(p: &Part) -> Action {
    match p.skill {
        Skill::WalkForward => {
            let (speed, step_length, steps) = WALK_FORWARD.of(p);
            Action::WalkForward {
                speed,
                step_length,
                steps,
            }
        }
        Skill::WalkBackward => {
            let (speed, step_length, steps) = WALK_BACKWARD.of(p);
            Action::WalkBackward {
                speed,
                step_length,
                steps,
            }
        }
        _ => {
            let (speed, step_length, steps) = RUN.of(p);
            Action::Run {
                speed,
                step_length,
                steps,
            }
        }
    }
}

fn side_step(p: &Part) -> Action {
    let gradual = if p.gradual { GRADUAL_EXTRA_STEP_S } else { 0.0 };
    Action::SideStep {
        side: side(p),
        step_width: SIDE_STEP_WIDTH_M.at(p.amplitude),
        steps: SIDE_STEPS.of(p.reps),
        step_s: SIDE_STEP_S.at(p.speed) + gradual,
    }
}

fn turn_around(p: &Part) -> Action {
    Action::TurnAround {
        side: p.side.unwrap_or(UNSAID_TURN_SIDE),
        angle: TURN_ANGLE_RAD,
        step_s: TURN_STEP_S.at(p.speed),
    }
}

fn jump(p: &Part) -> Action {
    let a = p.amplitude;
    match p.skill {
        Skill::HopForward => Action::HopForward {
            distance: HOP_DISTANCE_M.at(a) * HOP_DISTANCE_BY_SPEED.at(p.speed),
            height: HOP_HEIGHT_M.at(a),
            hops: HOPS.of(p.reps),
        },
        Skill::JumpInPlace => Action::JumpInPlace {
            height: JUMP_HEIGHT_M.at(a),
            jumps: JUMPS.of(p.reps),
        },
        _ => Action::Celebrate {
            height: CELEBRATE_HEIGHT_M.at(a),
            hops: CELEBRATE_HOPS.of(p.reps),
            arm_amplitude: CELEBRATE_ARM_AMPLITUDE.at(a),
        },
    }
}

fn gesture(p: &Part) -> Action {
    let (a, s) = (p.amplitude, p.speed);
    match p.skill {
        Skill::RaiseHand => Action::RaiseHand {
            side: side(p),
            elevation: RAISE_ELEVATION_RAD.at(a),
            raise_s: RAISE_S.at(s),
            hold_s: RAISE_HOLD_S.at(s),
        },
        Skill::BothHandsUp => Action::BothHandsUp {
            elevation: BOTH_HANDS_ELEVATION_RAD.at(a),
            spread: BOTH_HANDS_SPREAD_RAD,
            hold_s: BOTH_HANDS_HOLD_S.at(s),
        },
        _ => Action::Wave {
            side: side(p),
            frequency_hz: WAVE_FREQUENCY_HZ.at(s),
            waves: WAVES.of(p.reps),
            amplitude: WAVE_AMPLITUDE_RAD.at(a),
        },
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use human_motion::corpus::ALL_SKILLS;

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
