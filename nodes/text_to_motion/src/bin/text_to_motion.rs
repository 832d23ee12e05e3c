//! `text_to_motion`: the text-to-motion node (see `text_to_motion::node`).
//!
//! `text_to_motion [--ros-args --params-file params/text_to_motion.yaml -r __ns:=/ns …]`

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    text_to_motion::node::run(&ros, &shutdown)?;
    Ok(())
}
