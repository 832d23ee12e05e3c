//! `wia launch [--nodes a,b,...] [--skill NAME] [--seconds S]`: starts the project's nodes
//! in this process, each its own DDS participant on its own thread with its parameter file
//! (`params/<node>.yaml`), so ROS 2 tools see the same graph as with one process per node.
//! Ctrl-C stops them all; a node that fails stops the others and is reported.
//!
//! ROS arguments after `--` go to every node, except `-p name:=value`, which goes to the
//! nodes that have a parameter `name` (an error when none of the launched nodes has it).
//! policy_runner follows `/skill_ready` (`follow_skill_ready:=true`) unless told otherwise.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::{Context, bail};
use clap::Args;
use wia_runtime::RosArgs;
use wia_runtime::shutdown::Shutdown;

/// A node's entry point.
type NodeMain = fn(&RosArgs, &Shutdown) -> anyhow::Result<()>;

/// A node's parameter names (top level).
type NodeParams = fn() -> Vec<String>;

/// A node `wia launch` knows: name, entry point, parameters.
type NodeEntry = (&'static str, NodeMain, NodeParams);

/// The top-level parameter names of `P`.
fn names<P: wia_runtime::params::Parameters>() -> Vec<String> {
    wia_runtime::params::flatten(&P::default())
        .into_iter()
        .map(|(n, _)| n.split('.').next().unwrap_or_default().to_string())
        .collect()
}

/// Every node `wia launch` knows, in start order: name, entry point, parameters.
const NODES: &[NodeEntry] = &[
    (
        "digit_sim",
        |a, s| Ok(digit_sim::node::run(a, s)?),
        names::<digit_sim::node::DigitSimParams>,
    ),
    (
        "policy_runner",
        |a, s| {
            policy_runner::node::run(a, s)?;
            Ok(())
        },
        names::<policy_runner::node::PolicyRunnerParams>,
    ),
    (
        "text_to_motion",
        |a, s| Ok(text_to_motion::node::run(a, s)?),
        names::<text_to_motion::node::TextToMotionParams>,
    ),
    (
        "retarget",
        |a, s| Ok(retarget::node::run(a, s)?),
        names::<retarget::node::RetargetParams>,
    ),
    (
        "trainer",
        |a, s| Ok(trainer::node::run(a, s)?),
        names::<trainer::node::TrainerParams>,
    ),
    (
        "refine_chat",
        |a, s| Ok(refine_chat::node::run(a, s)?),
        names::<refine_chat::node::RefineChatParams>,
    ),
];

/// Parameters every ROS 2 node accepts.
const STANDARD_PARAMS: &[&str] = wia_runtime::params::STANDARD;

/// Splits the ROS arguments given after `--` per node: `-p name:=value` (or `--param`) only
/// for the nodes whose parameters include `name` (ROS's standard ones for all), the rest for
/// every node. `nodes` are (name, parameter names); the result is in the same order.
pub fn route_ros_args(
    args: &[String],
    nodes: &[(&str, Vec<String>)],
) -> anyhow::Result<Vec<Vec<String>>> {
    let mut out = vec![Vec::new(); nodes.len()];
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if a != "-p" && a != "--param" {
            out.iter_mut().for_each(|o| o.push(a.clone()));
            continue;
        }
        let value = it
            .next()
            .with_context(|| format!("{a} needs name:=value"))?;
        let name = value
            .split_once(":=")
            .map(|(n, _)| n)
            .with_context(|| format!("{a} {value}: expected name:=value"))?;
        let top = name.split('.').next().unwrap_or_default();
        let mut used = false;
        for (k, (_, params)) in nodes.iter().enumerate() {
            if STANDARD_PARAMS.contains(&top) || params.iter().any(|p| p == top) {
                out[k].push(a.clone());
                out[k].push(value.clone());
                used = true;
            }
        }
        if !used {
            bail!(
                "no launched node has a parameter '{name}' (launched: {})",
                nodes.iter().map(|n| n.0).collect::<Vec<_>>().join(", ")
            );
        }
    }
    Ok(out)
}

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

/// What a node thread reports when it ends: its name and its result.
type Done = (&'static str, anyhow::Result<()>);

/// Runs `wia launch`.
pub fn run(a: LaunchArgs) -> anyhow::Result<()> {
    let chosen = choose(&a.nodes)?;
    if let Some(s) = &a.skill {
        // Fail now, not inside the node's loader thread.
        policy_runner::local::resolve_skill(s)?;
    }
    // The nodes share this process and its logger: `--log-level` sets it once for all.
    let mut all_args = vec!["wia".to_string(), "--ros-args".to_string()];
    all_args.extend(a.ros_args.iter().cloned());
    let (_, common) = RosArgs::split(all_args).context("the ROS arguments after --")?;
    wia_runtime::logging::set_levels(&common.log_levels)?;
    let shutdown = Shutdown::install()?;
    let (done_tx, done_rx) = std::sync::mpsc::channel::<Done>();
    let mut threads = Vec::new();
    let params_of: Vec<(&str, Vec<String>)> = chosen.iter().map(|n| (n.0, (n.2)())).collect();
    let routed = route_ros_args(&a.ros_args, &params_of)?;
    for (&&(name, main, _), own_args) in chosen.iter().zip(routed) {
        let ros = node_args(&a, name, own_args)?;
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
    let failure = supervise(&done_rx, threads.len(), a.seconds, &shutdown);
    for t in threads {
        let _ = t.join();
    }
    if let Some(f) = failure {
        bail!("launch stopped: {f}");
    }
    Ok(())
}

/// The nodes `--nodes` names, in the order given (all of [`NODES`] when it names none).
fn choose(names: &[String]) -> anyhow::Result<Vec<&'static NodeEntry>> {
    if names.is_empty() {
        return Ok(NODES.iter().collect());
    }
    names
        .iter()
        .map(|n| {
            NODES
                .iter()
                .find(|(name, _, _)| name == n)
                .with_context(|| {
                    format!(
                        "unknown node '{n}' (known: {})",
                        NODES.iter().map(|n| n.0).collect::<Vec<_>>().join(", ")
                    )
                })
        })
        .collect()
}

/// The ROS arguments of node `name`: its parameter file, what `wia launch` sets for
/// policy_runner, then `own_args` (its share of the arguments after `--`).
fn node_args(a: &LaunchArgs, name: &str, own_args: Vec<String>) -> anyhow::Result<RosArgs> {
    let mut argv = vec![name.to_string(), "--ros-args".into()];
    let params = a.params_dir.join(format!("{name}.yaml"));
    if params.is_file() {
        argv.push("--params-file".into());
        argv.push(params.display().to_string());
    }
    if name == "policy_runner" {
        argv.push("-p".into());
        argv.push("follow_skill_ready:=true".into());
        if let Some(s) = &a.skill {
            argv.push("-p".into());
            argv.push(format!("skill:={s}"));
        }
    }
    argv.extend(own_args);
    let (_, ros) = RosArgs::split(argv).with_context(|| format!("arguments of {name}"))?;
    Ok(ros)
}

/// Waits for the `running` node threads to end, requesting shutdown when one fails or
/// after `seconds`; returns the first failure.
fn supervise(
    done_rx: &std::sync::mpsc::Receiver<Done>,
    mut running: usize,
    seconds: Option<f64>,
    shutdown: &Shutdown,
) -> Option<String> {
    let deadline = seconds.map(|s| std::time::Instant::now() + Duration::from_secs_f64(s.max(0.0)));
    let mut failure = None;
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
    failure
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nodes() -> Vec<(&'static str, Vec<String>)> {
        NODES.iter().map(|n| (n.0, (n.2)())).collect()
    }

    fn strings(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn a_parameter_goes_to_the_nodes_that_have_it_and_other_args_to_all() {
        let nodes = nodes();
        let args = strings(&[
            "-p",
            "budget_steps:=2048",
            "-r",
            "__ns:=/robot1",
            "-p",
            "seed:=3",
        ]);
        let routed = route_ros_args(&args, &nodes).unwrap();
        for ((name, params), own) in nodes.iter().zip(&routed) {
            assert!(
                own.windows(2).any(|w| w == ["-r", "__ns:=/robot1"]),
                "{name}"
            );
            let has = |p: &str| own.iter().any(|a| a.starts_with(p));
            assert_eq!(
                has("budget_steps:="),
                params.iter().any(|p| p == "budget_steps"),
                "{name}"
            );
            assert_eq!(has("seed:="), params.iter().any(|p| p == "seed"), "{name}");
        }
        let idx = |n: &str| nodes.iter().position(|x| x.0 == n).unwrap();
        assert!(routed[idx("refine_chat")].contains(&"budget_steps:=2048".to_string()));
        assert!(!routed[idx("trainer")].contains(&"budget_steps:=2048".to_string()));
        assert!(routed[idx("trainer")].contains(&"seed:=3".to_string()));
    }

    #[test]
    fn an_unknown_parameter_is_an_error_naming_it_and_standard_ones_go_to_all() {
        let nodes = nodes();
        let e = route_ros_args(&strings(&["-p", "budjet_steps:=1"]), &nodes).unwrap_err();
        assert!(e.to_string().contains("budjet_steps"), "{e}");
        let routed = route_ros_args(&strings(&["-p", "use_sim_time:=true"]), &nodes).unwrap();
        assert!(
            routed
                .iter()
                .all(|o| o.contains(&"use_sim_time:=true".to_string()))
        );
    }
}
