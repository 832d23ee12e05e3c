//! `trainer`: the training node (see `trainer::node`): trains skills on `/train_request`,
//! reports on `/train_progress`, announces them on `/skill_ready`, cancels on `/train_cancel`;
//! the same as the action `/train_skill` (wia_msgs/action/TrainSkill).
//!
//! `trainer [--ros-args --params-file params/trainer.yaml -p envs:=16 -r __ns:=/robot1 …]`

/// `--help`: the doc comment above.
const USAGE: &str = r#"`trainer`: the training node (see `trainer::node`): trains skills on `/train_request`,
reports on `/train_progress`, announces them on `/skill_ready`, cancels on `/train_cancel`;
the same as the action `/train_skill` (wia_msgs/action/TrainSkill).

`trainer [--ros-args --params-file params/trainer.yaml -p envs:=16 -r __ns:=/robot1 …]`"#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "trainer",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        trainer::node::run,
    )?;
    Ok(())
}
