//! Captions: sentence templates × verb phrases × modifiers, chosen to reflect the
//! action's parameters (slowly/quickly, left/right, twice …).
//!
//! Some templates, subjects, verb phrases and modifiers are **held out**: they appear
//! only in validation captions, and every validation caption uses at least one of
//! them, so validation measures generalisation to unseen paraphrases. Every held-out
//! item contains one of [`HELD_OUT_MARKERS`], which no training caption contains.

use rand::Rng;
use rand::seq::IndexedRandom;

use super::{Action, Side};
use crate::dataset::Split;

/// Substrings that mark held-out wording (one in each held-out item).
pub const HELD_OUT_MARKERS: &[&str] = &[
    // subjects
    "an individual",
    "a figure",
    "somebody",
    "a guy",
    // templates
    "we see",
    "can be seen",
    "here,",
    "please",
    "followed by",
    "after that",
    "afterwards",
    // verbs and phrases
    "ambl",
    "paces",
    "pace forward",
    "pacing",
    "straight ahead",
    "in reverse",
    "backs up",
    "backing up",
    "back up",
    "retreat",
    "sprint",
    "dash",
    "bounc",
    "leap",
    "on the spot",
    "for joy",
    "victory",
    "overhead",
    "in the air",
    "puts up",
    "put up",
    "putting up",
    "holds up",
    "hold up",
    "holding up",
    "reaches up",
    "reach up",
    "reaching up",
    "greet",
    "waves goodbye",
    "wave goodbye",
    "waving goodbye",
    "shuffl",
    "little by little",
    "counterclockwise",
    "clockwise",
    "spins",
    "spin around",
    "spinning",
    "about-face",
    "crouch",
    "motionless",
    "remain",
    "stays still",
    "stay still",
    "staying still",
    "performs",
    "perform",
    "performing",
    // modifiers
    "unhurriedly",
    "leisurely",
    "rapidly",
    "at a brisk pace",
    "a couple of times",
    "thrice",
    "a few times",
    "at a normal pace",
    "with speed",
    "with care",
];

/// A verb phrase in its three forms, and whether it is held out.
#[derive(Debug, Clone)]
struct Vp {
    v3: String,
    vb: String,
    vg: String,
    held: bool,
}

fn vp(verb: (&str, &str, &str), rest: &str, held: bool) -> Vp {
    let join = |v: &str| {
        if rest.is_empty() {
            v.to_string()
        } else {
            format!("{v} {rest}")
        }
    };
    Vp {
        v3: join(verb.0),
        vb: join(verb.1),
        vg: join(verb.2),
        held,
    }
}

/// An optional modifier appended to a verb phrase.
#[derive(Debug, Clone, Copy)]
struct Md {
    text: &'static str,
    held: bool,
}

const fn md(text: &'static str, held: bool) -> Md {
    Md { text, held }
}

const WALK: (&str, &str, &str) = ("walks", "walk", "walking");
const MOVE: (&str, &str, &str) = ("moves", "move", "moving");
const STEP: (&str, &str, &str) = ("steps", "step", "stepping");
const RUN: (&str, &str, &str) = ("runs", "run", "running");
const JUMP: (&str, &str, &str) = ("jumps", "jump", "jumping");
const HOP: (&str, &str, &str) = ("hops", "hop", "hopping");
const RAISE: (&str, &str, &str) = ("raises", "raise", "raising");
const LIFT: (&str, &str, &str) = ("lifts", "lift", "lifting");
const WAVE: (&str, &str, &str) = ("waves", "wave", "waving");
const KICK: (&str, &str, &str) = ("kicks", "kick", "kicking");
const TURN: (&str, &str, &str) = ("turns", "turn", "turning");
const SQUAT: (&str, &str, &str) = ("squats", "squat", "squatting");
const STAND: (&str, &str, &str) = ("stands", "stand", "standing");
const DO: (&str, &str, &str) = ("does", "do", "doing");
const PERFORM: (&str, &str, &str) = ("performs", "perform", "performing");

fn count_words(n: usize) -> Vec<Md> {
    match n {
        1 => vec![md("once", false), md("", false)],
        2 => vec![
            md("twice", false),
            md("two times", false),
            md("a couple of times", true),
        ],
        3 => vec![
            md("three times", false),
            md("thrice", true),
            md("a few times", true),
        ],
        4 => vec![md("four times", false), md("several times", false)],
        5 => vec![md("five times", false), md("several times", false)],
        _ => vec![md("six times", false), md("several times", false)],
    }
}

fn speed_words(speed: f64, slow: f64, fast: f64) -> Vec<Md> {
    if speed < slow {
        vec![
            md("slowly", false),
            md("at a slow pace", false),
            md("unhurriedly", true),
            md("leisurely", true),
        ]
    } else if speed > fast {
        vec![
            md("quickly", false),
            md("fast", false),
            md("briskly", false),
            md("rapidly", true),
            md("at a brisk pace", true),
        ]
    } else {
        vec![
            md("", false),
            md("steadily", false),
            md("at a normal pace", true),
        ]
    }
}

fn number(n: usize) -> &'static str {
    [
        "zero", "one", "two", "three", "four", "five", "six", "seven", "eight",
    ]
    .get(n)
    .copied()
    .unwrap_or("several")
}

/// Verb phrases and modifiers for an action.
fn phrases(a: &Action) -> (Vec<Vp>, Vec<Md>) {
    match *a {
        Action::WalkForward { speed, steps, .. } => walk_forward(speed, steps),
        Action::WalkBackward { speed, .. } => walk_backward(speed),
        Action::Run { speed, .. } => run(speed),
        Action::HopForward { hops, .. } => hop_forward(hops),
        Action::JumpInPlace { jumps, height } => jump_in_place(jumps, height),
        Action::Celebrate { .. } => celebrate(),
        Action::RaiseHand { side, raise_s, .. } => raise_hand(side, raise_s),
        Action::BothHandsUp { .. } => both_hands_up(),
        Action::Wave { side, .. } => wave(side),
        Action::SideStep { side, step_s, .. } => side_step(side, step_s),
        Action::Kick {
            side, duration_s, ..
        } => kick(side, duration_s),
        Action::TurnAround { side, .. } => turn_around(side),
        Action::Squat { reps, .. } => squat(reps),
        Action::StandStill { .. } => stand_still(),
    }
}

fn walk_forward(speed: f64, steps: usize) -> (Vec<Vp>, Vec<Md>) {
    let mut v = vec![
        vp(WALK, "forward", false),
        vp(WALK, "forwards", false),
        vp(WALK, "ahead", false),
        vp(MOVE, "forward", false),
        vp(WALK, "straight ahead", true),
        vp(("paces", "pace", "pacing"), "forward", true),
    ];
    if speed < 1.1 {
        v.push(vp(("strolls", "stroll", "strolling"), "forward", false));
        v.push(vp(("ambles", "amble", "ambling"), "ahead", true));
    }
    if steps <= 5 {
        v.push(vp(
            ("takes", "take", "taking"),
            &format!("{} steps forward", number(steps + 1)),
            false,
        ));
    }
    (v, speed_words(speed, 0.9, 1.45))
}

fn walk_backward(speed: f64) -> (Vec<Vp>, Vec<Md>) {
    (
        vec![
            vp(WALK, "backward", false),
            vp(WALK, "backwards", false),
            vp(MOVE, "backward", false),
            vp(STEP, "backward", false),
            vp(WALK, "in reverse", true),
            vp(("backs up", "back up", "backing up"), "", true),
            vp(("retreats", "retreat", "retreating"), "backward", true),
        ],
        speed_words(speed, 0.6, 0.85),
    )
}

fn run(speed: f64) -> (Vec<Vp>, Vec<Md>) {
    let mut v = vec![
        vp(RUN, "forward", false),
        vp(RUN, "ahead", false),
        vp(("jogs", "jog", "jogging"), "forward", false),
    ];
    v.push(vp(("dashes", "dash", "dashing"), "forward", true));
    if speed > 3.0 {
        v.push(vp(("sprints", "sprint", "sprinting"), "ahead", true));
    }
    (v, speed_words(speed, 2.7, 3.2))
}

fn hop_forward(hops: usize) -> (Vec<Vp>, Vec<Md>) {
    (
        vec![
            vp(HOP, "forward", false),
            vp(JUMP, "forward", false),
            vp(HOP, "forward with both feet", false),
            vp(("bounces", "bounce", "bouncing"), "forward", true),
            vp(("leaps", "leap", "leaping"), "forward", true),
        ],
        count_words(hops),
    )
}

fn jump_in_place(jumps: usize, height: f64) -> (Vec<Vp>, Vec<Md>) {
    let mut m = count_words(jumps);
    if height > 0.22 {
        m.push(md("high", false));
    }
    (
        vec![
            vp(JUMP, "in place", false),
            vp(JUMP, "up and down", false),
            vp(JUMP, "straight up", false),
            vp(HOP, "in place", false),
            vp(JUMP, "on the spot", true),
            vp(("leaps", "leap", "leaping"), "straight up", true),
        ],
        m,
    )
}

fn celebrate() -> (Vec<Vp>, Vec<Md>) {
    const CELEBRATE: (&str, &str, &str) = ("celebrates", "celebrate", "celebrating");
    const CHEER: (&str, &str, &str) = ("cheers", "cheer", "cheering");
    (
        vec![
            vp(CELEBRATE, "", false),
            vp(CHEER, "", false),
            vp(CHEER, "with both arms up", false),
            vp(CELEBRATE, "by hopping with the arms up", false),
            vp(JUMP, "for joy", true),
            vp(DO, "a little victory dance", true),
            vp(CHEER, "with the arms in the air", true),
        ],
        vec![md("", false), md("happily", false), md("excitedly", false)],
    )
}

fn raise_hand(side: Side, raise_s: f64) -> (Vec<Vp>, Vec<Md>) {
    let s = side.word();
    (
        vec![
            vp(RAISE, &format!("the {s} hand"), false),
            vp(RAISE, &format!("the {s} arm"), false),
            vp(LIFT, &format!("the {s} hand up"), false),
            vp(RAISE, &format!("the {s} hand above the head"), false),
            vp(
                ("puts up", "put up", "putting up"),
                &format!("the {s} hand"),
                true,
            ),
            vp(
                ("holds up", "hold up", "holding up"),
                &format!("the {s} arm"),
                true,
            ),
            vp(
                ("reaches up", "reach up", "reaching up"),
                &format!("with the {s} hand"),
                true,
            ),
        ],
        speed_words(1.0 / raise_s, 1.0, 1.0 / 0.65),
    )
}

fn both_hands_up() -> (Vec<Vp>, Vec<Md>) {
    (
        vec![
            vp(RAISE, "both hands", false),
            vp(RAISE, "both arms above the head", false),
            vp(LIFT, "both hands up", false),
            vp(("puts", "put", "putting"), "both hands up", false),
            vp(RAISE, "both arms overhead", true),
            vp(
                ("holds", "hold", "holding"),
                "both hands up in the air",
                true,
            ),
        ],
        vec![md("", false)],
    )
}

fn wave(side: Side) -> (Vec<Vp>, Vec<Md>) {
    let s = side.word();
    (
        vec![
            vp(WAVE, &format!("the {s} hand"), false),
            vp(WAVE, &format!("with the {s} hand"), false),
            vp(WAVE, &format!("hello with the {s} hand"), false),
            vp(WAVE, &format!("to a friend with the {s} hand"), false),
            vp(WAVE, &format!("goodbye with the {s} hand"), true),
            vp(
                ("greets", "greet", "greeting"),
                &format!("someone by waving the {s} hand"),
                true,
            ),
        ],
        vec![md("", false), md("happily", false)],
    )
}

fn side_step(side: Side, step_s: f64) -> (Vec<Vp>, Vec<Md>) {
    let s = side.word();
    let mut m = vec![
        md("gradually", false),
        md("", false),
        md("little by little", true),
    ];
    m.extend(speed_words(1.0 / step_s, 1.0 / 0.7, 1.0 / 0.5));
    (
        vec![
            vp(STEP, &format!("to the {s}"), false),
            vp(
                ("sidesteps", "sidestep", "sidestepping"),
                &format!("to the {s}"),
                false,
            ),
            vp(MOVE, &format!("sideways to the {s}"), false),
            vp(
                ("shuffles", "shuffle", "shuffling"),
                &format!("to the {s}"),
                true,
            ),
            vp(STEP, &format!("sideways toward the {s}"), false),
        ],
        m,
    )
}

fn kick(side: Side, duration_s: f64) -> (Vec<Vp>, Vec<Md>) {
    let s = side.word();
    let quick = [
        md("quickly", false),
        md("fast", false),
        md("rapidly", true),
        md("with speed", true),
    ];
    let slow = [
        md("slowly", false),
        md("gently", false),
        md("with care", true),
        md("unhurriedly", true),
    ];
    let mods = if duration_s < 1.0 { quick } else { slow };
    (
        vec![
            vp(KICK, &format!("with the {s} leg"), false),
            vp(KICK, &format!("with the {s} foot"), false),
            vp(KICK, &format!("the {s} leg forward"), false),
            vp(PERFORM, &format!("a kick with the {s} leg"), true),
            vp(KICK, &format!("out with the {s} foot"), false),
        ],
        mods.to_vec(),
    )
}

fn turn_around(side: Side) -> (Vec<Vp>, Vec<Md>) {
    let s = side.word();
    let spin = if side == Side::Left {
        "counterclockwise"
    } else {
        "clockwise"
    };
    (
        vec![
            vp(TURN, "around", false),
            vp(TURN, &format!("around to the {s}"), false),
            vp(TURN, &format!("around over the {s} shoulder"), false),
            vp(TURN, "around to face the other way", false),
            vp(TURN, &format!("around {spin}"), true),
            vp(("spins", "spin", "spinning"), "around", true),
            vp(DO, "an about-face", true),
        ],
        vec![md("", false), md("slowly", false)],
    )
}

fn squat(reps: usize) -> (Vec<Vp>, Vec<Md>) {
    // Whole phrases whose verb forms differ in more than the first word.
    let fixed = |v3: &str, vb: &str, vg: &str, held: bool| Vp {
        v3: v3.into(),
        vb: vb.into(),
        vg: vg.into(),
        held,
    };
    let mut v = vec![
        vp(SQUAT, "", false),
        fixed(
            "squats down and stands up",
            "squat down and stand up",
            "squatting down and standing up",
            false,
        ),
        fixed(
            "crouches down and rises",
            "crouch down and rise",
            "crouching down and rising",
            true,
        ),
    ];
    let what = if reps == 1 {
        "a squat".to_string()
    } else {
        format!("{} squats", number(reps))
    };
    v.push(vp(DO, &what, false));
    v.push(vp(PERFORM, &what, true));
    let mods = if reps > 1 {
        count_words(reps)
    } else {
        vec![md("", false)]
    };
    (v, mods)
}

fn stand_still() -> (Vec<Vp>, Vec<Md>) {
    (
        vec![
            vp(STAND, "still", false),
            vp(STAND, "in place", false),
            vp(STAND, "without moving", false),
            vp(("remains", "remain", "remaining"), "standing", true),
            vp(("stays", "stay", "staying"), "still", true),
            vp(STAND, "motionless", true),
        ],
        vec![md("", false), md("quietly", false)],
    )
}

const SUBJECTS: &[Md] = &[
    md("a person", false),
    md("someone", false),
    md("a man", false),
    md("a woman", false),
    md("the person", false),
    md("a human", false),
    md("an individual", true),
    md("a figure", true),
    md("somebody", true),
    md("a guy", true),
];

/// Single-action templates: {S} subject, {V3}/{VB}/{VG} verb phrase forms.
const TEMPLATES: &[Md] = &[
    md("{S} {V3}", false),
    md("{VB}", false),
    md("{S} is {VG}", false),
    md("in this clip {S} {V3}", false),
    md("{VG}", false),
    md("we see {S} {VG}", true),
    md("{S} can be seen {VG}", true),
    md("here, {S} {V3}", true),
    md("please {VB}", true),
];

/// Sequence templates over parts a, b (and c).
const SEQ2: &[Md] = &[
    md("{S} {V3a} and then {V3b}", false),
    md("{S} {V3a}, then {V3b}", false),
    md("{VBa} then {VBb}", false),
    md("first {VBa}, then {VBb}", false),
    md("{S} {V3a} before {VGb}", false),
    md("{VBa}, followed by {VGb}", true),
    md("{S} {V3a}; after that, {S} {V3b}", true),
    md("{S} {V3a} and afterwards {V3b}", true),
];
const SEQ3: &[Md] = &[
    md("{S} {V3a}, {V3b} and then {V3c}", false),
    md("{VBa}, {VBb}, then {VBc}", false),
    md("{S} {V3a}, then {V3b}, then {V3c}", false),
    md("{VBa}, then {VBb}, followed by {VGc}", true),
    md("{S} {V3a} and {V3b}; after that, {S} {V3c}", true),
];

fn pick<'a, T>(
    items: &'a [T],
    held: impl Fn(&T) -> bool,
    allow_held: bool,
    rng: &mut impl Rng,
) -> &'a T {
    let allowed: Vec<&T> = items.iter().filter(|t| allow_held || !held(t)).collect();
    allowed.choose(rng).copied().unwrap_or(&items[0])
}

fn with_mod(v: &str, m: &Md) -> String {
    if m.text.is_empty() {
        v.to_string()
    } else {
        format!("{v} {}", m.text)
    }
}

/// One caption attempt; returns the text and whether it used held-out wording.
fn attempt(actions: &[Action], allow_held: bool, rng: &mut impl Rng) -> (String, bool) {
    let mut held = false;
    let subj = pick(SUBJECTS, |m| m.held, allow_held, rng);
    let mut forms = Vec::new();
    for a in actions {
        let (vps, mods) = phrases(a);
        let v = pick(&vps, |v| v.held, allow_held, rng).clone();
        let m = *pick(&mods, |m| m.held, allow_held, rng);
        held |= v.held || m.held;
        forms.push((
            with_mod(&v.v3, &m),
            with_mod(&v.vb, &m),
            with_mod(&v.vg, &m),
        ));
    }
    let templates = match actions.len() {
        1 => TEMPLATES,
        2 => SEQ2,
        _ => SEQ3,
    };
    let tpl = pick(templates, |m| m.held, allow_held, rng);
    // A held-out subject counts only where the template says the subject.
    held |= tpl.held || (subj.held && tpl.text.contains("{S}"));
    let mut text = tpl.text.replace("{S}", subj.text);
    if actions.len() == 1 {
        text = text
            .replace("{V3}", &forms[0].0)
            .replace("{VB}", &forms[0].1)
            .replace("{VG}", &forms[0].2);
    } else {
        for (i, tag) in ["a", "b", "c"].iter().enumerate().take(forms.len()) {
            text = text
                .replace(&format!("{{V3{tag}}}"), &forms[i].0)
                .replace(&format!("{{VB{tag}}}"), &forms[i].1)
                .replace(&format!("{{VG{tag}}}"), &forms[i].2);
        }
    }
    (text.split_whitespace().collect::<Vec<_>>().join(" "), held)
}

/// `count` distinct captions for a clip of `actions`, worded for `split`: training
/// captions use no held-out item, validation captions use at least one.
pub fn caption_clip(
    actions: &[Action],
    split: Split,
    count: usize,
    rng: &mut impl Rng,
) -> Vec<String> {
    let mut out: Vec<String> = Vec::new();
    let allow_held = split == Split::Validation;
    for _ in 0..count * 40 {
        if out.len() >= count {
            break;
        }
        let (text, held) = attempt(actions, allow_held, rng);
        if allow_held != held || out.contains(&text) {
            continue;
        }
        out.push(text);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn captions_reflect_parameters() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let a = Action::Kick {
            side: Side::Left,
            height: 0.5,
            duration_s: 0.6,
        };
        let caps = caption_clip(&[a], Split::Train, 10, &mut rng);
        assert!(caps.len() >= 8, "{caps:?}");
        assert!(
            caps.iter()
                .all(|c| c.contains("left") && !c.contains("right")),
            "{caps:?}"
        );
        assert!(
            caps.iter()
                .any(|c| c.contains("quickly") || c.contains("fast"))
        );
        assert!(caps.iter().all(|c| !c.contains("slowly")));
    }
}
