//! `wia sim`: placeholder until its owner fills it in.

use clap::Subcommand;

/// `wia sim` subcommands.
#[derive(Subcommand)]
pub enum SimCommand {}

/// Runs a `wia sim` subcommand.
pub fn run(cmd: SimCommand) -> anyhow::Result<()> {
    match cmd {}
}
