//! `wia launch [--nodes a,b,...] [--skill NAME] [--seconds S]`: starts the project's nodes
//! in this process, each its own DDS participant on its own thread with its parameter file
//! (`params/<node>.yaml`), so ROS 2 tools see the same graph as with one process per node.
//! Ctrl-C stops them all; a node that fails stops the others and is reported.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use wia_runtime::RosArgs;
use wia_runtime::shutdown::Shutdown;

/// A node's entry point.
type NodeMain = fn(&RosArgs, &Shutdown) -> anyhow::Result<()>;

/// Every node `wia launch` knows, in start order.
const NODES: &[(&str, NodeMain)] = &[
    ("digit_sim", |a, s| Ok(digit_sim::node::run(a, s)?)),
    ("policy_runner", |a, s| {
        policy_runner::node::run(a, s)?;
        Ok(())
    }),
    ("text_to_motion", |a, s| {
        Ok(text_to_motion::node::run(a, s)?)
    }),
    ("retarget", |a, s| Ok(retarget::node::run(a, s)?)),
    ("trainer", |a, s| Ok(trainer::node::run(a, s)?)),
    ("refine_chat", |a, s| Ok(refine_chat::node::run(a, s)?)),
];

/// `wia launch` arguments.
#[derive(Args)]
pub struct LaunchArgs {
    /// Nodes to start, comma-separated (default: all of digit_sim, policy_runner,
    /// text_to_motion, retarget, trainer, refine_chat).
    #[arg(long, value_delimiter = ',')]
    pub nodes: Vec<String>,
    /// Skill for policy_runner to start at once (name or directory).
    #[arg(long)]
    pub skill: Option<String>,
    /// Directory of the parameter files.
    #[arg(long, default_value = "params")]
    pub params_dir: PathBuf,
    /// Stop after this many seconds (default: run until Ctrl-C).
    #[arg(long)]
    pub seconds: Option<f64>,
    /// ROS arguments given to every node (after `--ros-args`), e.g. `-r __ns:=/robot1`.
    #[arg(last = true)]
    pub ros_args: Vec<String>,
}

/// Runs `wia launch`.
pub fn run(a: LaunchArgs) -> anyhow::Result<()> {
    let chosen: Vec<&(&str, NodeMain)> = if a.nodes.is_empty() {
        NODES.iter().collect()
    } else {
        a.nodes
            .iter()
            .map(|n| {
                NODES.iter().find(|(name, _)| name == n).with_context(|| {
                    format!(
                        "unknown node '{n}' (known: {})",
                        NODES.iter().map(|n| n.0).collect::<Vec<_>>().join(", ")
                    )
                })
            })
            .collect::<anyhow::Result<_>>()?
    };
    if let Some(s) = &a.skill {
        // Fail now, not inside the node's loader thread.
        policy_runner::node::resolve_skill(s)?;
    }
    let shutdown = Shutdown::install()?;
    let (done_tx, done_rx) = std::sync::mpsc::channel::<(&'static str, anyhow::Result<()>)>();
    let mut threads = Vec::new();
    for &&(name, main) in &chosen {
        let mut argv = vec![name.to_string(), "--ros-args".into()];
        let params = a.params_dir.join(format!("{name}.yaml"));
        if params.is_file() {
            argv.push("--params-file".into());
            argv.push(params.display().to_string());
        }
        if let (Some(s), "policy_runner") = (&a.skill, name) {
            argv.push("-p".into());
            argv.push(format!("skill:={s}"));
        }
        argv.extend(a.ros_args.iter().cloned());
        let (_, ros) = RosArgs::split(argv).with_context(|| format!("arguments of {name}"))?;
        let (s, tx) = (shutdown.clone(), done_tx.clone());
        threads.push(
            std::thread::Builder::new()
                .name(name.into())
                .spawn(move || {
                    let r = main(&ros, &s);
                    let _ = tx.send((name, r));
                })?,
        );
        tracing::info!("started {name}");
    }
    drop(done_tx);
    let deadline = a
        .seconds
        .map(|s| std::time::Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    let mut failure = None;
    let mut running = threads.len();
    while running > 0 {
        match done_rx.recv_timeout(Duration::from_millis(100)) {
            Ok((name, r)) => {
                running -= 1;
                match r {
                    Ok(()) => tracing::info!("{name} finished"),
                    Err(e) => {
                        tracing::error!("{name} failed: {e:#}");
                        failure.get_or_insert(format!("{name}: {e:#}"));
                        shutdown.request();
                    }
                }
            }
            Err(std::sync::mpsc::RecvTimeoutError::Timeout) => {}
            Err(std::sync::mpsc::RecvTimeoutError::Disconnected) => break,
        }
        if deadline.is_some_and(|d| std::time::Instant::now() >= d) {
            shutdown.request();
        }
    }
    for t in threads {
        let _ = t.join();
    }
    if let Some(f) = failure {
        bail!("launch stopped: {f}");
    }
    Ok(())
}
