//! `cargo bench -p policy_runner`: the policy runner's speed.
//!
//! 1. In process (no DDS): 60 s of the shipped raise-hand skill on the simulated Digit —
//!    observation → filtered targets time per period (p50, p99).
//! 2. Over DDS, inside a private network namespace: digit_sim and policy_runner as two
//!    participants for `WIA_BENCH_SECONDS` (default 60) s at 50 Hz — time from the newest
//!    state (taken from DDS) to the targets' publication, and missed periods.

use std::path::PathBuf;
use std::time::Duration;

use policy_runner::ControllerConfig;
use policy_runner::local::{RunFiles, run_local};
use wia_runtime::shutdown::Shutdown;
use wia_runtime::{RosArgs, netns};

fn skill() -> PathBuf {
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../skills/raise_right_hand"
    ))
}

fn seconds() -> f64 {
    std::env::var("WIA_BENCH_SECONDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(60.0)
}

fn in_process() {
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )
    .unwrap();
    let policy = trainer::policy::Policy::load(&skill(), None, &shared).unwrap();
    let r = run_local(
        shared,
        policy,
        ControllerConfig::default(),
        seconds(),
        RunFiles::default(),
    )
    .unwrap();
    println!(
        "in process, {:.0} s simulated in {:.1} s: observation → targets p50 {:.1} µs, p99 {:.1} µs; fell: {}",
        r.seconds, r.wall_s, r.inference_us_p50, r.inference_us_p99, r.fell
    );
}

fn over_dds() {
    let s = seconds();
    let shutdown = Shutdown::manual();
    let args = |v: &[&str]| RosArgs::split(v.iter().map(|s| s.to_string())).unwrap().1;
    let sim_args = args(&[
        "digit_sim",
        "--ros-args",
        "-p",
        &format!("max_sim_seconds:={}", s + 5.0),
    ]);
    let skill = format!("skill:={}", skill().display());
    let runner_args = args(&[
        "policy_runner",
        "--ros-args",
        "-p",
        &skill,
        "-p",
        &format!("max_seconds:={s}"),
    ]);
    let s1 = shutdown.clone();
    let sim = std::thread::spawn(move || digit_sim::node::run(&sim_args, &s1));
    std::thread::sleep(Duration::from_millis(200));
    let stats = policy_runner::node::run(&runner_args, &shutdown).unwrap();
    shutdown.request();
    sim.join().unwrap().unwrap();
    println!(
        "over DDS, {s:.0} s at 50 Hz: {} periods, {} missed, {} target sets; state → published p50 {:.0} µs, p99 {:.0} µs; final mode {}",
        stats.periods,
        stats.missed_periods,
        stats.targets_published,
        stats.latency_us_p50,
        stats.latency_us_p99,
        stats.final_mode
    );
}

fn main() {
    if !netns::is_isolated() {
        in_process();
        netns::reexec_isolated();
    }
    over_dds();
}
