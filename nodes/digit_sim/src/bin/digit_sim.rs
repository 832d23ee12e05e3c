//! `digit_sim`: the simulated Digit driver node (see `digit_sim::node`).
//!
//! `digit_sim [--ros-args -p real_time:=false -r __ns:=/robot1 …]`

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    digit_sim::node::run(&ros, &shutdown)?;
    Ok(())
}
