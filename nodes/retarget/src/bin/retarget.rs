//! `retarget`: the retargeting node (see `retarget::node`).
//!
//! `retarget [--ros-args --params-file params/retarget.yaml -p output_dir:=refs -r __ns:=/robot1]`

/// `--help`: the doc comment above.
const USAGE: &str = r#"`retarget`: the retargeting node (see `retarget::node`).

`retarget [--ros-args --params-file params/retarget.yaml -p output_dir:=refs -r __ns:=/robot1]`"#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "retarget",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        retarget::node::run,
    )?;
    Ok(())
}
