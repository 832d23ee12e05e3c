//! `wia skills`: the trained skills shipped in the repository and trained locally.

use std::path::PathBuf;

use clap::Args;

/// `wia skills` arguments.
#[derive(Args)]
pub struct SkillsArgs {
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Skill roots (see [`skill_catalogue::default_roots`]).
pub fn roots() -> Vec<(PathBuf, &'static str)> {
    skill_catalogue::default_roots()
}

/// Runs `wia skills`.
pub fn run(a: SkillsArgs) -> anyhow::Result<()> {
    let list = skill_catalogue::list(&roots());
    if a.json {
        println!("{}", serde_json::to_string_pretty(&list)?);
    } else {
        for s in &list {
            println!(
                "{:24} {:8} {:>9} steps  {}  {}",
                s.name,
                s.origin,
                s.steps,
                s.prompt.as_deref().unwrap_or("-"),
                s.path
            );
        }
    }
    Ok(())
}
