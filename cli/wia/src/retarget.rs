//! `wia retarget MOTION --out REF [--json] [--balance [--balance-ramp-s S]] [--frames-png FILE]`: a human motion — BVH, a
//! HumanML3D `new_joints` .npy or the project's .npy (z up, as `wia motion --out` writes) —
//! → Digit reference motion file. Given a Digit reference (`*.ref.json`) instead, it
//! re-solves that reference with the balance term (`retarget::balance`).

use std::path::PathBuf;

use anyhow::Context;
use robot_model::RobotModel;
use robot_model::reference::Provenance;

/// Retarget a human motion onto Digit and write the reference motion.
#[derive(clap::Args)]
pub struct RetargetArgs {
    /// Human motion: a .bvh file (CMU, Mixamo, SMPL naming; units detected), a HumanML3D
    /// `new_joints` .npy (y up) or the project's float32 (T, 22, 3) .npy (metres, z up); or
    /// a Digit reference (*.ref.json) to re-solve with the centre of mass over the stance foot.
    motion: PathBuf,
    /// Output reference motion (*.ref.json).
    #[arg(long)]
    out: PathBuf,
    /// Frame rate of a .npy input motion (a BVH file has its own).
    #[arg(long, default_value_t = 20.0)]
    input_fps: f32,
    /// Reference rate, Hz.
    #[arg(long, default_value_t = 50.0)]
    fps: f64,
    /// The prompt the motion came from (stored in the file).
    #[arg(long)]
    prompt: Option<String>,
    /// Print the quality report as JSON.
    #[arg(long)]
    json: bool,
    /// Draw human and robot side by side for a few frames into this PNG.
    #[arg(long)]
    frames_png: Option<PathBuf>,
    /// Number of frames drawn with --frames-png.
    #[arg(long, default_value_t = 5)]
    png_frames: usize,
    /// Move the centre of mass over the stance foot in single support held 1 s or longer
    /// (`retarget::balance`); a *.ref.json input is always re-solved with it.
    #[arg(long)]
    balance: bool,
    /// With the balance term: how long the centre of mass's shift over the stance foot ramps
    /// in before lift-off and out after touchdown (s).
    #[arg(long, default_value_t = retarget::balance::BALANCE_RAMP_S)]
    balance_ramp_s: f64,
}

/// Runs `wia retarget`.
pub fn run(args: RetargetArgs) -> anyhow::Result<()> {
    if args.motion.to_string_lossy().ends_with(".ref.json") {
        return rebalance(&args);
    }
    let bytes = std::fs::read(&args.motion)
        .with_context(|| format!("reading {}", args.motion.display()))?;
    let imported = import(&args.motion, args.input_fps)?;
    let motion = &imported.motion;
    let model = RobotModel::digit();
    let mut config = retarget::RetargetConfig {
        fps: args.fps,
        ..Default::default()
    };
    if args.balance {
        config.solver.w_balance = retarget::balance::BALANCE_WEIGHT;
    }
    config.solver.balance_ramp_s = args.balance_ramp_s;
    let r = retarget::Retargeter::new(&model, config)?;
    let provenance = Provenance {
        created_by: format!("wia retarget {}", env!("CARGO_PKG_VERSION")),
        source: Some(args.motion.display().to_string()),
        source_sha256: Some(retarget::sha256_hex(&bytes)),
        notes: Vec::new(),
    };
    let out = r.retarget(motion, args.prompt.as_deref(), provenance)?;
    out.reference.save(&args.out)?;
    if let Some(png) = &args.frames_png {
        retarget::draw::draw_frames(&model, &out, args.png_frames, png)?;
    }
    let rep = &out.report;
    if args.json {
        let mut v = serde_json::to_value(rep)?;
        v["import"] = serde_json::to_value(&imported.report)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} frames at {} Hz; end-effector error mean {:.2} cm, max {:.2} cm; {} joint-limit violations; loop error {:.1e} m; foot slide {:.2} cm; {:.0} frames/s",
            args.out.display(),
            rep.frames,
            args.fps,
            100.0 * rep.ee_error_mean_m,
            100.0 * rep.ee_error_max_m,
            rep.joint_limit_violations,
            rep.loop_error_max_m,
            100.0 * rep.foot_slide_m,
            rep.frames_per_s
        );
    }
    Ok(())
}

/// `wia retarget REF.ref.json --out OUT.ref.json`: the reference re-solved with the
/// balance term.
fn rebalance(args: &RetargetArgs) -> anyhow::Result<()> {
    let reference = robot_model::reference::ReferenceMotion::load(&args.motion)?;
    let mut config = retarget::RetargetConfig::default();
    config.solver.w_balance = retarget::balance::BALANCE_WEIGHT;
    config.solver.balance_ramp_s = args.balance_ramp_s;
    let r = retarget::Retargeter::new(&RobotModel::digit(), config)?;
    let out = r.rebalance(&reference)?;
    out.reference.save(&args.out)?;
    let rep = &out.report;
    if args.json {
        let mut v = serde_json::to_value(rep)?;
        v["balance_before"] = serde_json::to_value(out.before)?;
        println!("{}", serde_json::to_string_pretty(&v)?);
    } else {
        println!(
            "{}: {} frames; centre of mass over the stance foot ({} single-support frames): mean {:.1} → {:.1} cm, max {:.1} → {:.1} cm; end-effector change mean {:.2} cm, max {:.2} cm; foot slide {:.2} cm",
            args.out.display(),
            rep.frames,
            rep.balance.single_support_frames,
            100.0 * out.before.mean_m,
            100.0 * rep.balance.mean_m,
            100.0 * out.before.max_m,
            100.0 * rep.balance.max_m,
            100.0 * rep.ee_error_mean_m,
            100.0 * rep.ee_error_max_m,
            100.0 * rep.foot_slide_m
        );
    }
    Ok(())
}

/// Reads a user's motion file onto the 22-joint skeleton at the project's rate, logging what
/// was mapped and filled (`--json` carries the same as `import`).
pub fn import(path: &std::path::Path, npy_fps: f32) -> anyhow::Result<human_motion::Imported> {
    let imported = human_motion::import_motion(
        path,
        &human_motion::ImportOptions {
            npy_fps,
            ..Default::default()
        },
    )?;
    tracing::info!("{}", imported.report.summary());
    Ok(imported)
}
