//! `refine_chat`: the refinement node (see `refine_chat::node`).
//!
//! `refine_chat [--ros-args --params-file params/refine_chat.yaml -r __ns:=/ns …]`

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    refine_chat::node::run(&ros, &shutdown)?;
    Ok(())
}
