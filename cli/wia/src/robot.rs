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
    let model = match &urdf {
        None => RobotModel::digit(),
        Some(path) => {
            let m = RobotModel::from_urdf_file(path)
                .with_context(|| format!("loading {}", path.display()))?;
            match &loops {
                Some(l) => m
                    .with_loops_file(l)
                    .with_context(|| format!("loading {}", l.display()))?,
                None => m,
            }
        }
    };
    let standing = model.standing_state();
    let height = standing.root_pose.translation.z;
    let com = model.center_of_mass(&standing);
    let residuals = model.loop_residuals(&standing);
    let max_loop_error = model.max_loop_error(&standing);
    let movable = &model.joints()[..model.dof()];
    let motors = model.joint_names(model.motors());
    let end_effectors = model.link_names(model.end_effectors());

    if as_json {
        let out = json!({
            "robot": model.name(),
            "mass_kg": model.total_mass(),
            "dof": model.dof(),
            "motors": motors,
            "joints": movable.iter().map(|j| j.name.clone()).collect::<Vec<_>>(),
            "passive_joints": model.joint_names(model.passive_joints()),
            "observed_joints": model.joint_names(model.observed_joints()),
            "end_effectors": end_effectors,
            "standing_height_m": height,
            "standing_com_m": [com.x, com.y, com.z],
            "observation_dim": observation_dim(&model),
            "loops": model.loops().iter().zip(&residuals).map(|(l, r)| json!({
                "name": l.name,
                "body_a": model.link(l.body_a).name,
                "body_b": model.link(l.body_b).name,
                "length_m": l.length,
                "mass_kg": l.mass,
                "standing_residual_m": r,
            })).collect::<Vec<_>>(),
            "max_loop_error_m": max_loop_error,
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
        });
        return emit(&(serde_json::to_string_pretty(&out)? + "\n"));
    }

    let mut text = String::new();
    // Writing to a String cannot fail.
    macro_rules! line {
        ($($arg:tt)*) => { writeln!(text, $($arg)*).expect("writing to a String") };
    }

    line!(
        "robot {:?}: {} links, {} movable joints",
        model.name(),
        model.links().len(),
        model.dof()
    );
    line!(
        "mass {:.3} kg (including {} loop rods)",
        model.total_mass(),
        model.loops().len()
    );
    line!(
        "standing: pelvis height {height:.4} m, COM ({:.3}, {:.3}, {:.3}) m",
        com.x,
        com.y,
        com.z
    );
    line!("observation: {} numbers", observation_dim(&model));
    line!("end effectors: {}", end_effectors.join(", "));
    line!(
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
    for j in movable {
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
            "{:<22} {role:<9} {kind:>6} {:>9.3} {:>9.3} {:>8.1} {:>7.2} {:>9.4}",
            j.name,
            j.lower,
            j.upper,
            j.effort,
            j.velocity,
            standing.q[j.index]
        );
    }
    if !model.loops().is_empty() {
        line!("closed loops (largest standing residual {max_loop_error:.2e} m):");
        for (l, r) in model.loops().iter().zip(&residuals) {
            line!(
                "  {:<22} {} ↔ {}, length {:.4} m, mass {:.2} kg, residual {r:.1e} m",
                l.name,
                model.link(l.body_a).name,
                model.link(l.body_b).name,
                l.length,
                l.mass
            );
        }
    }
    emit(&text)
}

/// Writes to stdout; a closed pipe (`wia robot info | head`) is not an error.
fn emit(text: &str) -> anyhow::Result<()> {
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        other => Ok(other?),
    }
}
