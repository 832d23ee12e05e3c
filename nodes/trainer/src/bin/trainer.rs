//! `trainer`: the training node (see `trainer::node`): trains skills on `/train_request`,
//! reports on `/train_progress`, announces them on `/skill_ready`, cancels on `/train_cancel`.
//!
//! `trainer [--ros-args --params-file params/trainer.yaml -p envs:=16 -r __ns:=/robot1 …]`

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    trainer::node::run(&ros, &shutdown)?;
    Ok(())
}
