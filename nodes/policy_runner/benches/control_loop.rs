//! `cargo bench -p policy_runner --features node`: the policy runner's speed.
//!
//! 1. In process (no DDS): 60 s of the shipped raise-hand skill on the simulated Digit —
//!    observation → filtered targets time per period (p50, p99).
//! 2. Over DDS, inside a private network namespace: digit_sim and policy_runner as two
//!    participants for `WIA_BENCH_SECONDS` (default 60) s at 50 Hz — time from the newest
//!    state (taken from DDS) to the targets' publication, and missed periods.
//! 3. The same under load: a third participant republishes the simulated Digit's newest
//!    `/joint_states` at 10 kHz (a misbehaving second driver) and floods `/command` at
//!    1 kHz, for the same time.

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

/// A third participant that floods until `stop`: the newest `/joint_states` it has seen
/// again at `joint_hz`, and `/command` at `command_hz`. Returns what it sent.
fn flood(stop: Shutdown, joint_hz: f64, command_hz: f64) -> (u64, u64) {
    use wia_runtime::{Node, topics};
    let mut node = Node::new("flooder", &RosArgs::default()).unwrap();
    let states = node.subscribe_to(&topics::JOINT_STATES).unwrap();
    let joints = node.publish_on(&topics::JOINT_STATES).unwrap();
    let commands = node.publish_on(&topics::COMMAND).unwrap();
    let (mut latest, mut sent_joints, mut sent_commands) = (None, 0u64, 0u64);
    let t0 = std::time::Instant::now();
    while !stop.is_requested() {
        for m in wia_runtime::node::drain(&states, topics::JOINT_STATES.name) {
            latest = Some(m);
        }
        // Catch up to the rate: as many messages as the elapsed time asks for.
        let t = t0.elapsed().as_secs_f64();
        if let Some(m) = &latest {
            while (sent_joints as f64) < t * joint_hz {
                let _ = joints.publish(m.clone());
                sent_joints += 1;
            }
        }
        while (sent_commands as f64) < t * command_hz {
            let _ = commands.publish(msgs::std_msgs::String {
                data: format!("wave {sent_commands}"),
            });
            sent_commands += 1;
        }
        std::thread::sleep(Duration::from_micros(100));
    }
    (sent_joints, sent_commands)
}

fn over_dds() {
    run_over_dds(false);
    run_over_dds(true);
}

fn run_over_dds(flooded: bool) {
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
    let flooder = flooded.then(|| {
        let stop = shutdown.clone();
        std::thread::spawn(move || flood(stop, 10_000.0, 1_000.0))
    });
    std::thread::sleep(Duration::from_millis(200));
    let stats = policy_runner::node::run(&runner_args, &shutdown).unwrap();
    shutdown.request();
    sim.join().unwrap().unwrap();
    if let Some(f) = flooder {
        let (joints, commands) = f.join().unwrap();
        println!(
            "flooded: {:.0} /joint_states/s and {:.0} /command/s from a third participant",
            joints as f64 / s,
            commands as f64 / s
        );
    }
    println!(
        "over DDS{}, {s:.0} s at 50 Hz: {} periods, {} missed, {} target sets; state → published p50 {:.0} µs, p99 {:.0} µs; final mode {}",
        if flooded { ", flooded" } else { "" },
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
