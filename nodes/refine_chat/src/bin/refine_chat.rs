//! `refine_chat`: the refinement node (see `refine_chat::node`).
//!
//! `refine_chat [--ros-args --params-file params/refine_chat.yaml -r __ns:=/ns …]`

/// `--help`: the doc comment above.
const USAGE: &str = r#"`refine_chat`: the refinement node (see `refine_chat::node`).

`refine_chat [--ros-args --params-file params/refine_chat.yaml -r __ns:=/ns …]`"#;

fn main() -> anyhow::Result<()> {
    wia_runtime::node_main(
        "refine_chat",
        env!("CARGO_PKG_VERSION"),
        USAGE,
        refine_chat::node::run,
    )?;
    Ok(())
}
