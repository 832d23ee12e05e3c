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

/// Skill roots: `$WIA_SKILLS` or `./skills` (shipped), `$WIA_LOCAL_SKILLS` or
/// `~/.local/share/wia/skills` (trained locally).
pub fn roots() -> Vec<(PathBuf, &'static str)> {
    let shipped = std::env::var_os("WIA_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("skills"));
    let local = std::env::var_os("WIA_LOCAL_SKILLS")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            std::env::var_os("HOME")
                .map(PathBuf::from)
                .unwrap_or_default()
                .join(".local/share/wia/skills")
        });
    vec![(shipped, "shipped"), (local, "local")]
}

/// Runs `wia skills`.
pub fn run(a: SkillsArgs) -> anyhow::Result<()> {
    let list = trainer::skills::list(&roots());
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
