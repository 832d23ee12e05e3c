//! Free text (a prompt or a command) → skills and modifiers, by the word lists of
//! [`lexicon`](super::lexicon): the text is split into a sequence at "then" and its kin,
//! each piece into clauses at an "and" between two skills, and each clause gives at most
//! one skill and its modifiers.

use human_motion::corpus::{Side, Skill};

use super::lexicon::{self, Cue};
use super::{Intent, Level, LevelChange, MAX_PARTS, Mods, Part, RepsChange, SideChange};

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
                .map(|(s, m)| Part::with_mods(*s, m))
                .collect(),
        })
    }
}

impl Command {
    /// Parses a command or a prompt.
    pub fn parse(text: &str) -> Command {
        let (w, mode) = words_and_mode(text);
        let mut parts: Vec<(Skill, Mods)> = Vec::new();
        let mut mods = Mods::default();
        for seg in split_sequence(&w) {
            parts.extend(segment_parts(seg, &mut mods));
        }
        parts.truncate(MAX_PARTS);
        // Modifiers said apart from a skill apply to it ("walk forward, slowly").
        if parts.len() == 1 && !mods.is_empty() {
            parts[0].1.merge(&std::mem::take(&mut mods));
        }
        Command { parts, mods, mode }
    }
}

/// The words of a command without fillers and the words that gave its mode.
fn words_and_mode(text: &str) -> (Vec<String>, Mode) {
    let mut w = words(text);
    w.retain(|x| !lexicon::FILLERS.contains(&x.as_str()));
    let mut mode = Mode::New;
    if let Some(p) = lexicon::LEAD_APPEND.iter().find(|p| match_at(&w, 0, p)) {
        mode = Mode::Append;
        w.drain(..p.len());
    }
    let instead = w.iter().any(|x| lexicon::INSTEAD.contains(&x.as_str()));
    w.retain(|x| {
        !lexicon::INSTEAD.contains(&x.as_str()) && !lexicon::ORDER_FILLERS.contains(&x.as_str())
    });
    if instead && mode == Mode::New {
        mode = Mode::Instead;
    }
    (w, mode)
}

fn match_at(w: &[String], i: usize, p: &[&str]) -> bool {
    w.len() >= i + p.len() && p.iter().enumerate().all(|(k, x)| w[i + k] == *x)
}

/// Splits at sequence words ("then", "followed by", …).
fn split_sequence(w: &[String]) -> Vec<&[String]> {
    let mut out = Vec::new();
    let mut start = 0;
    let mut i = 0;
    while i < w.len() {
        if let Some(p) = lexicon::SEQUENCE.iter().find(|p| match_at(w, i, p)) {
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

/// The skills of one piece of a sequence, each with its modifiers; the modifiers of
/// clauses that name no skill go to `mods`.
fn segment_parts(seg: &[String], mods: &mut Mods) -> Vec<(Skill, Mods)> {
    let mut parts: Vec<(Skill, Mods)> = Vec::new();
    for cl in clauses(seg) {
        let c = Clause { w: cl };
        let m = mods_of(&c);
        match skill_of(&c) {
            Some(s) => parts.push((s, m)),
            None => mods.merge(&m),
        }
    }
    if parts.len() > 1 && parts.iter().any(|(s, _)| *s != Skill::StandStill) {
        parts = without_standing_still(parts);
    }
    parts
}

/// Splits at "and" where it joins two clauses that both name a skill ("stand still and
/// raise your right hand"); elsewhere "and" is part of a clause ("up and down").
fn clauses(seg: &[String]) -> Vec<&[String]> {
    let mut out: Vec<&[String]> = Vec::new();
    let mut start = 0;
    for (i, x) in seg.iter().enumerate() {
        if x == "and"
            && skill_of(&Clause { w: &seg[start..i] }).is_some()
            && skill_of(&Clause { w: &seg[i + 1..] }).is_some()
        {
            out.push(&seg[start..i]);
            start = i + 1;
        }
    }
    out.push(&seg[start..]);
    out
}

/// Standing still beside a gesture is dropped; its modifiers go to the clause before it
/// ("squats down and stands up slowly"), or after it when it comes first.
fn without_standing_still(parts: Vec<(Skill, Mods)>) -> Vec<(Skill, Mods)> {
    let mut kept: Vec<(Skill, Mods)> = Vec::new();
    let mut pending = Mods::default();
    for (s, m) in parts {
        if s == Skill::StandStill {
            match kept.last_mut() {
                Some(k) => k.1.merge(&m),
                None => pending.merge(&m),
            }
        } else {
            let mut with = std::mem::take(&mut pending);
            with.merge(&m);
            kept.push((s, with));
        }
    }
    kept
}

/// The words of one clause.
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
    /// Whether the clause has one of the cue's words, phrases or word beginnings.
    fn says(&self, cue: &Cue) -> bool {
        self.any(cue.words) || self.any_phrase(cue.phrases) || self.prefix(cue.prefixes)
    }
    /// The value of the first entry of `table` the clause says.
    fn first<T: Copy>(&self, table: &[(T, Cue)]) -> Option<T> {
        table
            .iter()
            .find(|(_, cue)| self.says(cue))
            .map(|(t, _)| *t)
    }
}

/// The skill a clause names, if any; the tables and rules are tried in order.
fn skill_of(c: &Clause) -> Option<Skill> {
    if let Some(s) = c.first(lexicon::NAMED_SKILLS) {
        return Some(s);
    }
    let side = c.says(&lexicon::SIDES) && !c.says(&lexicon::RIGHT_AT_ONCE);
    if c.says(&lexicon::SIDE_STEP) || (side && c.says(&lexicon::STEP_VERBS)) {
        return Some(Skill::SideStep);
    }
    if c.says(&lexicon::JUMP) && !c.says(&lexicon::NOT_JUMP) {
        return Some(jump_of(c));
    }
    if c.says(&lexicon::RUN) {
        return Some(Skill::Run);
    }
    if c.says(&lexicon::WALK) {
        return Some(if c.says(&lexicon::WALK_BACKWARD) {
            Skill::WalkBackward
        } else {
            Skill::WalkForward
        });
    }
    c.says(&lexicon::STILL).then_some(Skill::StandStill)
}

/// Which jump a clause that names one means: in place unless it travels forward (a hop
/// word or "forward" that is not "in place").
fn jump_of(c: &Clause) -> Skill {
    let in_place = c.says(&lexicon::JUMP_IN_PLACE);
    let forward = c.says(&lexicon::FORWARD);
    let hop_word = c.says(&lexicon::HOP);
    if in_place || !(forward || hop_word) {
        Skill::JumpInPlace
    } else {
        Skill::HopForward
    }
}

/// The modifiers a clause says.
fn mods_of(c: &Clause) -> Mods {
    Mods {
        speed: c.first(lexicon::SPEED),
        amplitude: c
            .first(lexicon::AMPLITUDE)
            .or_else(|| says_little(c).then_some(LevelChange::To(Level::Low))),
        side: side_of(c),
        direction: c.first(lexicon::DIRECTION),
        reps: c.first(lexicon::REPS).or_else(|| counted_reps(c)),
        gradual: c.says(&lexicon::GRADUAL),
        greeting: c.first(lexicon::GREETING),
    }
}

/// "little" as an amount ("little steps"): not "a little …", not "little by …".
fn says_little(c: &Clause) -> bool {
    c.w.iter().enumerate().any(|(i, x)| {
        x == "little"
            && c.w.get(i + 1).map(String::as_str) != Some("by")
            && (i == 0 || c.w[i - 1] != "a")
    })
}

/// The side a clause says: the other one, or the first "left" or "right" that names a
/// side.
fn side_of(c: &Clause) -> Option<SideChange> {
    if c.says(&lexicon::OTHER_SIDE) {
        return Some(SideChange::Flip);
    }
    let skip_right = c.says(&lexicon::RIGHT_NOT_A_SIDE);
    c.w.iter().find_map(|x| match x.as_str() {
        "left" => Some(SideChange::To(Side::Left)),
        "right" if !skip_right => Some(SideChange::To(Side::Right)),
        _ => None,
    })
}

/// Repetitions said as a number and what it counts ("three times", "two kicks").
fn counted_reps(c: &Clause) -> Option<RepsChange> {
    c.w.windows(2).find_map(|p| {
        let n = lexicon::NUMBERS.iter().find(|(w, _)| *w == p[0])?.1;
        lexicon::COUNTED
            .contains(&p[1].as_str())
            .then_some(RepsChange::To(n))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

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
}
