//! `text_to_motion`: the text-to-motion node (see `text_to_motion::node`).
//!
//! `text_to_motion [--ros-args --params-file params/text_to_motion.yaml -r __ns:=/ns …]`

/// `--help`: the doc comment above.
const USAGE: &str = r#"`text_to_motion`: the text-to-motion node (see `text_to_motion::node`).

`text_to_motion [--ros-args --params-file params/text_to_motion.yaml -r __ns:=/ns …]`"#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "text_to_motion",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        text_to_motion::node::run,
    )?;
    Ok(())
}
