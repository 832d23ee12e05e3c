//! `retarget`: the retargeting node (see `retarget::node`).
//!
//! `retarget [--ros-args --params-file params/retarget.yaml -p output_dir:=refs -r __ns:=/robot1]`

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    retarget::node::run(&ros, &shutdown)?;
    Ok(())
}
