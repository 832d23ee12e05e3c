//! `wia`: the command line of Words into Action.
//!
//! Each subcommand lives in its own module and calls into a node library; this file only
//! parses the command line and dispatches.

mod bag;
mod eval;
mod export;
mod launch;
mod learn;
mod motion;
mod refine;
mod retarget;
mod robot;
mod run;
mod sim;
mod skills;
mod topic;
mod train;

use clap::{Parser, Subcommand};

/// Words into Action: natural-language commands to joint-level policies for Digit.
#[derive(Parser)]
#[command(name = "wia", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Inspect ROS 2 topics (list, echo, pub, hz), like `ros2 topic`.
    #[command(subcommand)]
    Topic(topic::TopicCommand),
    /// Record, play and inspect MCAP bags, like `ros2 bag`.
    #[command(subcommand)]
    Bag(bag::BagCommand),
    /// Describe the robot model.
    #[command(subcommand)]
    Robot(robot::RobotCommand),
    /// Run the Digit simulation: stand tests and benchmarks.
    #[command(subcommand)]
    Sim(sim::SimCommand),
    /// Train a skill from a reference motion (PPO + AMP); an existing --out resumes.
    Train(train::TrainArgs),
    /// Evaluate a checkpoint or skill: fall rate, episode length, style reward, tracking error.
    Eval(eval::EvalArgs),
    /// List the trained skills shipped in the repository and trained locally.
    Skills(skills::SkillsArgs),
    /// Generate a human motion from text (T2M-GPT): float32 (frames, 22, 3) .npy, z up, 20 fps.
    Motion(motion::MotionArgs),
    /// Retarget a human motion (.npy) onto Digit: a reference motion file (*.ref.json).
    Retarget(retarget::RetargetArgs),
    /// Run a trained skill on the simulated Digit in one process (no DDS), or replay a bag.
    Run(run::RunArgs),
    /// Start the project's nodes (each its own DDS participant) with their parameter files.
    Launch(launch::LaunchArgs),
    /// The main job: command → refined prompt → human motion → Digit reference → trained,
    /// evaluated skill in the library (warm-started from the closest skill).
    Learn(learn::LearnArgs),
    /// Export a trained skill for another stack: safetensors actor, normaliser, action map,
    /// a JSON description, a recorded rollout and a NumPy loader that reproduces it.
    Export(export::ExportArgs),
    /// Refine the motion prompt with a command ("walk forward", "slow down") and pick the closest trained skill.
    Refine(refine::RefineArgs),
}

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let cli = Cli::parse();
    match cli.command {
        Command::Topic(cmd) => topic::run(cmd),
        Command::Bag(cmd) => bag::run(cmd),
        Command::Robot(cmd) => robot::run(cmd),
        Command::Sim(cmd) => sim::run(cmd),
        Command::Train(args) => train::run(args),
        Command::Eval(args) => eval::run(args),
        Command::Skills(args) => skills::run(args),
        Command::Motion(args) => motion::run(args),
        Command::Retarget(args) => retarget::run(args),
        Command::Refine(args) => refine::run(args),
        Command::Run(args) => run::run(args),
        Command::Launch(args) => launch::run(args),
        Command::Learn(args) => learn::run(args),
        Command::Export(args) => export::run(args),
    }
}
