//! `wia robot`: placeholder until its owner fills it in.

use clap::Subcommand;

/// `wia robot` subcommands.
#[derive(Subcommand)]
pub enum RobotCommand {}

/// Runs a `wia robot` subcommand.
pub fn run(cmd: RobotCommand) -> anyhow::Result<()> {
    match cmd {}
}
