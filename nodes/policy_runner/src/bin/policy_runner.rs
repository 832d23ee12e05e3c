//! The policy_runner node: `policy_runner --ros-args --params-file params/policy_runner.yaml`.

/// `--help`: the doc comment above.
const USAGE: &str = r#"The policy_runner node: `policy_runner --ros-args --params-file params/policy_runner.yaml`."#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "policy_runner",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        |ros, shutdown| policy_runner::node::run(ros, shutdown).map(|_| ()),
    )?;
    Ok(())
}
