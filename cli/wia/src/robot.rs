//! `wia robot`: describe a robot model (the shipped Digit or any URDF).

use std::fmt::Write as _;
use std::io::Write as _;
use std::path::PathBuf;

use anyhow::Context;
use clap::Subcommand;
use robot_model::{JointKind, RobotModel, observation_dim};
use serde_json::json;

/// `wia robot` subcommands.
#[derive(Subcommand)]
pub enum RobotCommand {
    /// Mass, joints, motors, end effectors, loops and standing height of a model.
    Info {
        /// A URDF to describe instead of the shipped Digit model.
        #[arg(long)]
        urdf: Option<PathBuf>,
        /// A closed-loop companion file for `--urdf` (schema in urdf/README.md).
        #[arg(long, requires = "urdf")]
        loops: Option<PathBuf>,
        /// Print one JSON object instead of a summary.
        #[arg(long)]
        json: bool,
    },
}

/// Runs a `wia robot` subcommand.
pub fn run(cmd: RobotCommand) -> anyhow::Result<()> {
    match cmd {
        RobotCommand::Info { urdf, loops, json } => info(urdf, loops, json),
    }
}

fn info(urdf: Option<PathBuf>, loops: Option<PathBuf>, as_json: bool) -> anyhow::Result<()> {
    let model = load(urdf, loops)?;
    if as_json {
        emit(&(serde_json::to_string_pretty(&info_json(&model))? + "\n"))
    } else {
        emit(&info_text(&model))
    }
}

/// The shipped Digit, or `urdf` with its closed-loop file.
fn load(urdf: Option<PathBuf>, loops: Option<PathBuf>) -> anyhow::Result<RobotModel> {
    let Some(path) = urdf else {
        return Ok(RobotModel::digit());
    };
    let m =
        RobotModel::from_urdf_file(&path).with_context(|| format!("loading {}", path.display()))?;
    Ok(match &loops {
        Some(l) => m
            .with_loops_file(l)
            .with_context(|| format!("loading {}", l.display()))?,
        None => m,
    })
}

/// The movable joints (the first `dof` of the model's joints).
fn movable(model: &RobotModel) -> &[robot_model::Joint] {
    &model.joints()[..model.dof()]
}

/// `wia robot info --json`: one object.
fn info_json(model: &RobotModel) -> serde_json::Value {
    let standing = model.standing_state();
    let com = model.center_of_mass(&standing);
    let residuals = model.loop_residuals(&standing);
    let movable = movable(model);
    json!({
        "robot": model.name(),
        "mass_kg": model.total_mass(),
        "dof": model.dof(),
        "motors": model.joint_names(model.motors()),
        "joints": movable.iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
        "passive_joints": model.joint_names(model.passive_joints()),
        "observed_joints": model.joint_names(model.observed_joints()),
        "end_effectors": model.link_names(model.end_effectors()),
        "standing_height_m": standing.root_pose.translation.z,
        "standing_com_m": [com.x, com.y, com.z],
        "observation_dim": observation_dim(model),
        "loops": model.loops().iter().zip(&residuals).map(|(l, r)| json!({
            "name": l.name,
            "body_a": model.link(l.body_a).name,
            "body_b": model.link(l.body_b).name,
            "length_m": l.length,
            "mass_kg": l.mass,
            "standing_residual_m": r,
        })).collect::<Vec<_>>(),
        "max_loop_error_m": model.max_loop_error(&standing),
        "joint_details": movable.iter().map(|j| json!({
            "name": j.name,
            "kind": j.kind,
            "motor": j.is_motor,
            "lower": j.lower,
            "upper": j.upper,
            "effort": j.effort,
            "velocity": j.velocity,
            "damping": j.damping,
            "armature": j.armature,
            "spring_stiffness": j.spring_stiffness,
            "standing": standing.q[j.index],
        })).collect::<Vec<_>>(),
    })
}

// Writing to a String cannot fail.
macro_rules! line {
    ($text:expr, $($arg:tt)*) => { writeln!($text, $($arg)*).expect("writing to a String") };
}

/// `wia robot info`: the summary, the joint table and the closed loops.
fn info_text(model: &RobotModel) -> String {
    let standing = model.standing_state();
    let height = standing.root_pose.translation.z;
    let com = model.center_of_mass(&standing);
    let mut text = String::new();
    line!(
        text,
        "robot {:?}: {} links, {} movable joints",
        model.name(),
        model.links().len(),
        model.dof()
    );
    line!(
        text,
        "mass {:.3} kg (including {} loop rods)",
        model.total_mass(),
        model.loops().len()
    );
    line!(
        text,
        "standing: pelvis height {height:.4} m, COM ({:.3}, {:.3}, {:.3}) m",
        com.x,
        com.y,
        com.z
    );
    line!(text, "observation: {} numbers", observation_dim(model));
    line!(
        text,
        "end effectors: {}",
        model.link_names(model.end_effectors()).join(", ")
    );
    joint_table(&mut text, model, &standing.q);
    loop_table(&mut text, model, &standing);
    text
}

/// One line per movable joint: role, kind, limits and standing position.
fn joint_table(text: &mut String, model: &RobotModel, standing_q: &[f64]) {
    line!(
        text,
        "{:<22} {:<9} {:>6} {:>9} {:>9} {:>8} {:>7} {:>9}",
        "joint",
        "role",
        "kind",
        "lower",
        "upper",
        "effort",
        "vel",
        "standing"
    );
    for j in movable(model) {
        let role = if j.is_motor {
            "motor"
        } else if j.spring_stiffness > 0.0 {
            "spring"
        } else {
            "passive"
        };
        let kind = match j.kind {
            JointKind::Revolute => "rev",
            JointKind::Prismatic => "prism",
            JointKind::Fixed => "fixed",
        };
        line!(
            text,
            "{:<22} {role:<9} {kind:>6} {:>9.3} {:>9.3} {:>8.1} {:>7.2} {:>9.4}",
            j.name,
            j.lower,
            j.upper,
            j.effort,
            j.velocity,
            standing_q[j.index]
        );
    }
}

/// The closed loops and their residuals in the standing state (nothing when there are none).
fn loop_table(text: &mut String, model: &RobotModel, standing: &robot_model::KinematicState) {
    if model.loops().is_empty() {
        return;
    }
    let residuals = model.loop_residuals(standing);
    line!(
        text,
        "closed loops (largest standing residual {:.2e} m):",
        model.max_loop_error(standing)
    );
    for (l, r) in model.loops().iter().zip(&residuals) {
        line!(
            text,
            "  {:<22} {} ↔ {}, length {:.4} m, mass {:.2} kg, residual {r:.1e} m",
            l.name,
            model.link(l.body_a).name,
            model.link(l.body_b).name,
            l.length,
            l.mass
        );
    }
}

/// Writes to stdout; a closed pipe (`wia robot info | head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
