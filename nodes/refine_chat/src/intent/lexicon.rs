//! The words the parser knows, as data: which words, phrases and word beginnings name a
//! skill or a modifier: the caption vocabulary of the text-to-motion corpus
//! (`human_motion::corpus::captions`, so that its prompts parse) and how people give
//! commands ("hurry up", "score a goal"). Where a table is ordered, the first entry that
//! matches wins.

use human_motion::corpus::Skill;

use super::{Dir, Greeting, Level, LevelChange, RepsChange};

/// Words that say something: any of `words` (whole words), `phrases` (consecutive words)
/// or `prefixes` (word beginnings, which cover inflections: "celebrat" → celebrates,
/// celebrating, celebration).
#[derive(Debug, Clone, Copy)]
pub(super) struct Cue {
    /// Whole words.
    pub words: &'static [&'static str],
    /// Phrases of whole words, space-separated.
    pub phrases: &'static [&'static str],
    /// Word beginnings.
    pub prefixes: &'static [&'static str],
}

impl Cue {
    /// Says nothing; the base of the cues below.
    const NONE: Cue = Cue {
        words: &[],
        phrases: &[],
        prefixes: &[],
    };
}

// ---------------------------------------------------------------------------------------
// Whole commands.

/// Words that carry nothing in a command ("please wave, robot").
pub(super) const FILLERS: &[&str] = &["please", "now", "robot", "digit", "ok", "okay"];

/// Leading words that append to the current motion ("then kick", "and wave"), longer ones
/// first ("and then kick" drops both words).
pub(super) const LEAD_APPEND: &[&[&str]] = &[
    &["and", "then"],
    &["after", "that"],
    &["then"],
    &["afterwards"],
    &["next"],
    &["also"],
    &["and"],
];

/// Words that make a command replace the (last) action ("run instead").
pub(super) const INSTEAD: &[&str] = &["instead", "rather", "replace"];

/// Words of order that carry nothing once the leading append words have been looked for
/// ("first walk, then run").
pub(super) const ORDER_FILLERS: &[&str] = &["first"];

/// Words that split a command into a sequence ("walk, then kick"; in "walk and then kick"
/// the "and" goes with the split).
pub(super) const SEQUENCE: &[&[&str]] = &[
    &["and", "then"],
    &["followed", "by"],
    &["after", "that"],
    &["and", "afterwards"],
    &["afterwards"],
    &["then"],
    &["before"],
    &["next"],
];

// ---------------------------------------------------------------------------------------
// Skills.

/// Stopping: "stop", "freeze", "don't move".
const STOP: Cue = Cue {
    words: &["stop", "stops", "halt", "freeze", "enough"],
    phrases: &["dont move", "do not move", "stand still", "stay still"],
    ..Cue::NONE
};

/// Celebrating, and what people say when there is something to celebrate.
const CELEBRATE: Cue = Cue {
    words: &[
        "victory", "party", "dance", "dances", "dancing", "hooray", "hurray", "yay", "happy",
        "joy", "win", "won",
    ],
    phrases: &["good job", "well done", "great job"],
    prefixes: &["celebrat", "cheer"],
};

/// Both hands up.
const BOTH_HANDS_UP: Cue = Cue {
    phrases: &[
        "both hands",
        "both arms",
        "hands up",
        "arms up",
        "hands in the air",
        "arms in the air",
    ],
    prefixes: &["surrender"],
    ..Cue::NONE
};

/// Waving, and the greetings a wave says.
const WAVE: Cue = Cue {
    words: &["hello", "hi", "hey", "goodbye", "bye", "farewell"],
    phrases: &["see you"],
    prefixes: &["wave", "waving", "greet"],
};

/// Raising one hand, and what a raised hand asks for.
const RAISE_HAND: Cue = Cue {
    phrases: &[
        "put up",
        "puts up",
        "hold up",
        "holds up",
        "hand up",
        "arm up",
        "ask a question",
        "pick me",
    ],
    prefixes: &["rais", "lift", "reach", "volunteer"],
    ..Cue::NONE
};

/// Kicking, and what one kicks.
const KICK: Cue = Cue {
    words: &["ball", "goal"],
    prefixes: &["kick", "punt"],
    ..Cue::NONE
};

/// Squatting, and other ways of going down and up.
const SQUAT: Cue = Cue {
    words: &["duck"],
    phrases: &["sit down", "get down", "bend your knees", "bend the knees"],
    prefixes: &["squat", "crouch", "exercis"],
};

/// Turning around, and looking behind.
const TURN_AROUND: Cue = Cue {
    phrases: &[
        "about face",
        "look behind",
        "face the other way",
        "look back",
    ],
    prefixes: &["turn", "spin", "rotat"],
    ..Cue::NONE
};

/// Skills named by their own words, in the order they are tried: stopping first ("stop
/// waving" stops), gestures before travel ("wave while walking" is a wave).
pub(super) const NAMED_SKILLS: &[(Skill, Cue)] = &[
    (Skill::StandStill, STOP),
    (Skill::Celebrate, CELEBRATE),
    (Skill::BothHandsUp, BOTH_HANDS_UP),
    (Skill::Wave, WAVE),
    (Skill::RaiseHand, RAISE_HAND),
    (Skill::Kick, KICK),
    (Skill::Squat, SQUAT),
    (Skill::TurnAround, TURN_AROUND),
];

/// Stepping sideways, tried after the named skills.
pub(super) const SIDE_STEP: Cue = Cue {
    words: &["sideways", "sidewards"],
    phrases: &["side step", "side steps", "to the side", "step aside"],
    prefixes: &["sidestep", "shuffl", "strafe"],
};

/// The sides, which make a step verb a side step ("step left").
pub(super) const SIDES: Cue = Cue {
    words: &["left", "right"],
    ..Cue::NONE
};

/// "right" meaning at once, which names no side of a side step.
pub(super) const RIGHT_AT_ONCE: Cue = Cue {
    phrases: &["right now", "right away"],
    ..Cue::NONE
};

/// Verbs of stepping that, with a side, are a side step ("move to the left").
pub(super) const STEP_VERBS: Cue = Cue {
    words: &[
        "step", "steps", "stepping", "move", "moves", "moving", "walk", "walks", "walking", "go",
        "goes", "going", "head", "heads", "slide", "slides",
    ],
    ..Cue::NONE
};

/// Jumping or hopping.
pub(super) const JUMP: Cue = Cue {
    prefixes: &["hop", "bounc", "jump", "leap", "bunny"],
    ..Cue::NONE
};

/// Words that begin like a jump and are none ("hope").
pub(super) const NOT_JUMP: Cue = Cue {
    prefixes: &["hope"],
    ..Cue::NONE
};

/// A jump on the spot ("jump up and down").
pub(super) const JUMP_IN_PLACE: Cue = Cue {
    phrases: &[
        "in place",
        "on the spot",
        "up and down",
        "straight up",
        "same place",
    ],
    ..Cue::NONE
};

/// Hop words, which travel forward unless said to stay in place ("hop" → hops forward,
/// "jump" → jumps in place).
pub(super) const HOP: Cue = Cue {
    prefixes: &["hop", "bounc", "bunny"],
    ..Cue::NONE
};

/// Forward: of a jump (a hop forward) and of travel.
pub(super) const FORWARD: Cue = Cue {
    words: &["forward", "forwards", "ahead"],
    ..Cue::NONE
};

/// Running.
pub(super) const RUN: Cue = Cue {
    words: &["run", "runs", "running", "ran", "race", "races"],
    prefixes: &["jog", "sprint", "dash"],
    ..Cue::NONE
};

/// Walking, tried after running ("go running" runs).
pub(super) const WALK: Cue = Cue {
    words: &[
        "come", "comes", "go", "goes", "move", "moves", "step", "steps", "backs",
    ],
    prefixes: &[
        "walk", "stroll", "ambl", "march", "pac", "approach", "retreat",
    ],
    ..Cue::NONE
};

/// Walking backward rather than forward ("go away", "back up").
pub(super) const WALK_BACKWARD: Cue = Cue {
    words: &["backward", "backwards", "back", "retreat", "retreats"],
    phrases: &["in reverse", "go away", "get away"],
    ..Cue::NONE
};

/// Standing still, tried last ("kick while standing" kicks).
pub(super) const STILL: Cue = Cue {
    words: &[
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
    ],
    ..Cue::NONE
};

// ---------------------------------------------------------------------------------------
// Modifiers.

/// Speed, relative before absolute ("slow down" contains "slow").
pub(super) const SPEED: &[(LevelChange, Cue)] = &[
    (
        LevelChange::Down,
        Cue {
            words: &["slower"],
            phrases: &[
                "slow down",
                "more slowly",
                "not so fast",
                "less fast",
                "calm down",
                "less quickly",
            ],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::Up,
        Cue {
            words: &["faster", "quicker"],
            phrases: &["speed up", "more quickly", "pick up the pace", "hurry up"],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::To(Level::Normal),
        Cue {
            words: &["normally", "steadily"],
            phrases: &[
                "normal speed",
                "normal pace",
                "regular speed",
                "usual speed",
            ],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::To(Level::Low),
        Cue {
            words: &[
                "slow",
                "slowly",
                "gently",
                "leisurely",
                "unhurriedly",
                "calmly",
                "carefully",
                "relaxed",
                "gentle",
            ],
            phrases: &["with care", "take it easy"],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::To(Level::High),
        Cue {
            words: &[
                "fast", "quickly", "quick", "rapidly", "briskly", "hurry", "swiftly", "speedy",
            ],
            phrases: &["with speed", "brisk pace"],
            ..Cue::NONE
        },
    ),
];

/// Amplitude (height, step length, swing, depth), relative before absolute. "little" as
/// an amount also lowers it, except before "by" or after "a" ("a little higher"); the
/// parser looks for that one.
pub(super) const AMPLITUDE: &[(LevelChange, Cue)] = &[
    (
        LevelChange::Down,
        Cue {
            words: &[
                "lower",
                "smaller",
                "shorter",
                "narrower",
                "shallower",
                "less",
            ],
            phrases: &["not so high", "not as high", "less high", "less far"],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::Up,
        Cue {
            words: &[
                "higher", "bigger", "larger", "wider", "longer", "deeper", "taller", "further",
                "farther",
            ],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::To(Level::High),
        Cue {
            words: &[
                "high", "big", "large", "wide", "deep", "deeply", "far", "huge", "tall",
            ],
            phrases: &["long steps", "long strides", "all the way up"],
            ..Cue::NONE
        },
    ),
    (
        LevelChange::To(Level::Low),
        Cue {
            words: &["low", "small", "slightly", "shallow", "tiny", "halfway"],
            phrases: &["short steps", "shoulder height", "short strides"],
            ..Cue::NONE
        },
    ),
];

/// The other side ("the other hand", "switch").
pub(super) const OTHER_SIDE: Cue = Cue {
    words: &["switch", "swap", "opposite"],
    phrases: &[
        "other hand",
        "other arm",
        "other leg",
        "other foot",
        "other side",
        "other one",
    ],
    ..Cue::NONE
};

/// "right" meaning at once or correct, which names no side.
pub(super) const RIGHT_NOT_A_SIDE: Cue = Cue {
    phrases: &["right now", "right away", "all right", "thats right"],
    ..Cue::NONE
};

/// Direction of travel.
pub(super) const DIRECTION: &[(Dir, Cue)] = &[
    (
        Dir::Backward,
        Cue {
            words: &["backward", "backwards", "back"],
            phrases: &["in reverse"],
            ..Cue::NONE
        },
    ),
    (Dir::Forward, FORWARD),
    (
        Dir::InPlace,
        Cue {
            phrases: &["in place", "on the spot"],
            ..Cue::NONE
        },
    ),
];

/// Repetitions said in words, "one more" before "once" ("once more" is one more).
pub(super) const REPS: &[(RepsChange, Cue)] = &[
    (
        RepsChange::More,
        Cue {
            words: &["again", "repeat"],
            phrases: &["once more", "one more time", "another time"],
            ..Cue::NONE
        },
    ),
    (
        RepsChange::To(2),
        Cue {
            words: &["twice"],
            phrases: &["a couple of times", "a couple times"],
            ..Cue::NONE
        },
    ),
    (
        RepsChange::To(3),
        Cue {
            words: &["thrice"],
            phrases: &["a few times"],
            ..Cue::NONE
        },
    ),
    (
        RepsChange::To(4),
        Cue {
            phrases: &["several times"],
            ..Cue::NONE
        },
    ),
    (
        RepsChange::To(1),
        Cue {
            words: &["once"],
            ..Cue::NONE
        },
    ),
];

/// Numbers of repetitions, as words and digits, up to the corpus's "six times".
pub(super) const NUMBERS: &[(&str, usize)] = &[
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

/// What a number counts when it gives repetitions ("three times", "two kicks").
pub(super) const COUNTED: &[&str] = &[
    "times",
    "hops",
    "jumps",
    "kicks",
    "squats",
    "waves",
    "reps",
    "repetitions",
];

/// "gradually".
pub(super) const GRADUAL: Cue = Cue {
    words: &["gradually", "progressively", "gradual"],
    phrases: &["little by little", "bit by bit", "step by step"],
    ..Cue::NONE
};

/// What a wave says, goodbye before hello.
pub(super) const GREETING: &[(Greeting, Cue)] = &[
    (
        Greeting::Goodbye,
        Cue {
            words: &["goodbye", "bye", "farewell"],
            phrases: &["see you"],
            ..Cue::NONE
        },
    ),
    (
        Greeting::Friend,
        Cue {
            words: &["friend", "friends", "buddy", "pal"],
            ..Cue::NONE
        },
    ),
    (
        Greeting::Hello,
        Cue {
            words: &[
                "hello",
                "hi",
                "hey",
                "greet",
                "greets",
                "greeting",
                "greetings",
            ],
            ..Cue::NONE
        },
    ),
];
