//! A command applied to the current prompt: the new intent (or free text) and its prompt.

use human_motion::corpus::Skill;

use super::{Command, Intent, MAX_PARTS, Mode, Mods, Part};
use crate::RefineError;

/// The outcome of applying a command.
#[derive(Debug, Clone, PartialEq)]
pub enum Update {
    /// A structured intent.
    Intent(Intent),
    /// Free text (the command or current prompt named no known skill).
    Text(String),
}

/// Applies `command` to the intent of `current` (a prompt, possibly none).
pub fn update(current: Option<&str>, command: &str) -> Result<Update, RefineError> {
    let command = crate::check_command(command)?;
    let cmd = Command::parse(command);
    let cur = current.map(str::trim).filter(|s| !s.is_empty());
    let cur_intent = cur.and_then(Intent::parse);
    if !cmd.parts.is_empty() {
        return Ok(Update::Intent(with_skills(cur_intent, &cmd)));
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
        (None, None) => Err(RefineError::NothingToRefine {
            command: command.to_string(),
        }),
    }
}

/// The new prompt for `command` applied to `current`.
pub fn refine_prompt(current: Option<&str>, command: &str) -> Result<String, RefineError> {
    Ok(match update(current, command)? {
        Update::Intent(i) => i.render(),
        Update::Text(t) => t,
    })
}

/// The intent after a command that names skills: appended to, replacing the last part of,
/// refining or replacing the current intent as its mode says; the last [`MAX_PARTS`] parts.
fn with_skills(current: Option<Intent>, cmd: &Command) -> Intent {
    let mut parts: Vec<Part> = match (current, cmd.mode) {
        (Some(ci), Mode::Append) => {
            let mut v = ci.parts;
            v.extend(named(&cmd.parts));
            v
        }
        (Some(ci), Mode::Instead) => {
            let mut v = ci.parts;
            let last = v.pop().expect("an intent has parts");
            let (s, m) = &cmd.parts[0];
            let mut p = last.with_skill(*s);
            p.apply(m);
            v.push(p);
            v.extend(named(&cmd.parts[1..]));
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
        _ => named(&cmd.parts),
    };
    if !cmd.mods.is_empty() {
        for p in &mut parts {
            p.apply(&cmd.mods);
        }
    }
    if parts.len() > MAX_PARTS {
        parts.drain(..parts.len() - MAX_PARTS);
    }
    Intent { parts }
}

/// Fresh parts for the skills a command names.
fn named(parts: &[(Skill, Mods)]) -> Vec<Part> {
    parts.iter().map(|(s, m)| Part::with_mods(*s, m)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn refine(cur: Option<&str>, cmd: &str) -> String {
        refine_prompt(cur, cmd).unwrap()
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
            Err(RefineError::NothingToRefine { .. })
        ));
        assert!(matches!(
            refine_prompt(None, "  "),
            Err(RefineError::EmptyCommand)
        ));
    }
}
