//! The policy_runner node: `policy_runner --ros-args --params-file params/policy_runner.yaml`.

fn main() -> anyhow::Result<()> {
    wia_runtime::logging::init();
    let (_own, ros) = wia_runtime::RosArgs::split(std::env::args())?;
    let shutdown = wia_runtime::shutdown::Shutdown::install()?;
    policy_runner::node::run(&ros, &shutdown)?;
    Ok(())
}
