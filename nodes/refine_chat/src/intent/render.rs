//! Intent → prompt in the caption wording of the text-to-motion corpus
//! (`human_motion::corpus::captions`): "a person walks forward slowly". The parser reads
//! every rendering back to the same intent (see the round-trip test).

use human_motion::corpus::{Side, Skill};

use super::{Greeting, Intent, Level, Part};

impl Intent {
    /// The prompt in the corpus wording: "a person walks forward slowly", "a person walks
    /// forward, then kicks with the right leg".
    pub fn render(&self) -> String {
        let phrases: Vec<String> = self.parts.iter().map(Part::phrase).collect();
        format!("a person {}", phrases.join(", then "))
    }
}

impl Part {
    /// The verb phrase with its modifiers, third person ("walks forward slowly").
    pub fn phrase(&self) -> String {
        if self.skill == Skill::StandStill {
            // Standing still has no modifiers to say.
            return "stands still".into();
        }
        let mut v = self.verb_phrase();
        let modifiers = [
            amplitude_words(self.skill, self.amplitude),
            speed_word(self.speed),
            self.reps.map(reps_word),
            self.gradual.then_some("gradually"),
        ];
        for w in modifiers.into_iter().flatten() {
            v.push(' ');
            v.push_str(w);
        }
        v
    }

    /// The verb with its object or direction ("raises the left hand").
    fn verb_phrase(&self) -> String {
        let side = self.side.map(Side::word).unwrap_or("right");
        match self.skill {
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
            Skill::StandStill => "stands still".into(),
        }
    }
}

/// The words of a low or high amplitude of a skill (none for the normal one, or for a
/// skill without amplitude).
fn amplitude_words(skill: Skill, level: Level) -> Option<&'static str> {
    let (low, high) = match skill {
        Skill::WalkForward | Skill::WalkBackward | Skill::Run => {
            ("with short steps", "with long steps")
        }
        Skill::SideStep => ("with small steps", "with wide steps"),
        Skill::HopForward | Skill::Celebrate => ("with small hops", "with big hops"),
        Skill::JumpInPlace | Skill::Kick => ("low", "high"),
        Skill::RaiseHand | Skill::BothHandsUp => ("to shoulder height", "high above the head"),
        Skill::Wave => ("with small swings", "with big swings"),
        Skill::Squat => ("slightly", "deeply"),
        Skill::TurnAround | Skill::StandStill => return None,
    };
    match level {
        Level::Low => Some(low),
        Level::Normal => None,
        Level::High => Some(high),
    }
}

fn speed_word(speed: Level) -> Option<&'static str> {
    match speed {
        Level::Low => Some("slowly"),
        Level::Normal => None,
        Level::High => Some("quickly"),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::intent::{has_amplitude, has_side};
    use human_motion::corpus::ALL_SKILLS;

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
}
