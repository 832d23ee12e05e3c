//! `digit_sim`: the simulated Digit driver node (see `digit_sim::node`).
//!
//! `digit_sim [--ros-args -p real_time:=false -r __ns:=/robot1 …]`

/// `--help`: the doc comment above.
const USAGE: &str = r#"`digit_sim`: the simulated Digit driver node (see `digit_sim::node`).

`digit_sim [--ros-args -p real_time:=false -r __ns:=/robot1 …]`"#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "digit_sim",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        digit_sim::node::run,
    )?;
    Ok(())
}
