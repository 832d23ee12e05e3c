//! A reference motion from procedural corpus actions, without text-to-motion:
//! `cargo run --release -p retarget --example procedural_reference -- ACTIONS_JSON OUT.ref.json [PROMPT] [SEED]`
//! where ACTIONS_JSON is a list of `human_motion::corpus::Action`, e.g.
//! `'[{"skill":"wave","side":"Right","frequency_hz":1.2,"waves":3,"amplitude":0.6}]'`.
//! Used for the warm-start experiments (nodes/refine_chat/README.md), which need references
//! whose content is known exactly.

use human_motion::corpus::{Action, motion_of};
use robot_model::RobotModel;
use robot_model::reference::Provenance;

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    anyhow::ensure!(
        args.len() >= 2,
        "usage: procedural_reference ACTIONS_JSON OUT.ref.json [PROMPT] [SEED]"
    );
    let actions: Vec<Action> = serde_json::from_str(&args[0])?;
    let prompt = args.get(2).cloned();
    let seed: u64 = args.get(3).map(|s| s.parse()).transpose()?.unwrap_or(0);
    let motion = motion_of(&actions, seed);
    let r = retarget::Retargeter::new(&RobotModel::digit(), retarget::RetargetConfig::default())?;
    let out = r.retarget(
        &motion,
        prompt.as_deref(),
        Provenance {
            created_by: "retarget example procedural_reference".into(),
            source: Some(args[0].clone()),
            source_sha256: None,
            notes: vec![format!(
                "human_motion::corpus::motion_of(actions, seed = {seed})"
            )],
        },
    )?;
    out.reference.save(std::path::Path::new(&args[1]))?;
    println!("{}", serde_json::to_string(&out.report)?);
    Ok(())
}
