//! Transport and bag benchmarks (numbers for the README):
//! - publish → receive latency (p50, p99) of a 22-joint JointTrajectory between two nodes
//!   (two DDS participants) at 1 kHz, and throughput at 1 kHz and at full speed;
//! - MCAP record throughput and read speed.
//!
//! Run: `cargo bench -p wia-runtime --bench transport`. The DDS part re-executes itself inside
//! a private network namespace (the project's harness), so no traffic leaves loopback.

use msgs::builtin_interfaces::Time;
use msgs::trajectory_msgs::{JointTrajectory, JointTrajectoryPoint};
use std::time::{Duration, Instant};
use wia_runtime::raw::{SerializedMessage, Waiter};
use wia_runtime::{Node, RosArgs, netns, qos};

fn trajectory(seq: u64) -> JointTrajectory {
    JointTrajectory {
        header: msgs::std_msgs::Header {
            stamp: Time::now(),
            frame_id: format!("{seq}"),
        },
        joint_names: (0..22).map(|i| format!("joint_{i:02}")).collect(),
        points: vec![JointTrajectoryPoint {
            positions: vec![0.1; 22],
            velocities: vec![0.0; 22],
            ..Default::default()
        }],
    }
}

/// Sends `count` messages at `rate_hz` (0: as fast as possible) and returns
/// (latencies in µs of those received, received count, wall seconds).
fn run(count: u64, rate_hz: f64, qos: ros2_client::QosProfile) -> (Vec<f64>, u64, f64) {
    let mut a = Node::new("bench_talker", &RosArgs::default()).unwrap();
    let mut b = Node::new("bench_listener", &RosArgs::default()).unwrap();
    let qos = qos.history(ros2_client::qos::History::KeepLast { depth: 1000 });
    let publisher = a
        .publisher::<JointTrajectory>("/bench", qos.clone())
        .unwrap();
    let mut sub = b.subscription::<JointTrajectory>("/bench", qos).unwrap();
    // Warm up until messages flow (discovery and matching).
    let start = Instant::now();
    loop {
        publisher.publish(trajectory(u64::MAX)).unwrap();
        std::thread::sleep(Duration::from_millis(20));
        if sub.take().ok().flatten().is_some() || start.elapsed() > Duration::from_secs(20) {
            break;
        }
    }
    std::thread::sleep(Duration::from_millis(200));
    while sub.take().ok().flatten().is_some() {}

    let receiver = std::thread::spawn(move || {
        let mut waiter = Waiter::new().unwrap();
        waiter.register(&mut sub, 0).unwrap();
        let mut latencies = Vec::new();
        let mut received = 0u64;
        // Stop when everything arrived, or nothing has for 2 s (the rest is lost).
        let mut last = Instant::now();
        while received < count && last.elapsed() < Duration::from_secs(2) {
            waiter.wait(Duration::from_millis(10));
            while let Ok(Some((m, _))) = sub.take() {
                if m.header.frame_id == u64::MAX.to_string() {
                    continue;
                }
                let now = Time::now().as_nanos();
                latencies.push((now.saturating_sub(m.header.stamp.as_nanos())) as f64 / 1e3);
                received += 1;
                last = Instant::now();
            }
        }
        (latencies, received, last)
    });
    let period = if rate_hz > 0.0 {
        Duration::from_secs_f64(1.0 / rate_hz)
    } else {
        Duration::ZERO
    };
    let t0 = Instant::now();
    let mut next = t0;
    for seq in 0..count {
        publisher.publish(trajectory(seq)).unwrap();
        if rate_hz > 0.0 {
            next += period;
            while Instant::now() < next {
                std::hint::spin_loop();
            }
        }
    }
    let (mut latencies, received, last) = receiver.join().unwrap();
    let wall = last.duration_since(t0).as_secs_f64();
    latencies.sort_by(f64::total_cmp);
    (latencies, received, wall)
}

fn dds() {
    let cases = [
        ("reliable, 1 kHz", 5000u64, 1000.0, qos::reliable()),
        ("best effort, 1 kHz", 5000, 1000.0, qos::sensor_data()),
        ("reliable, full speed", 20000, 0.0, qos::reliable()),
        ("best effort, full speed", 20000, 0.0, qos::sensor_data()),
    ];
    for (label, count, rate, q) in cases {
        let (lat, received, wall) = run(count, rate, q);
        if lat.is_empty() {
            println!("transport {label}: nothing received");
            continue;
        }
        println!(
            "transport {label}: sent {count}, received {received} in {wall:.2} s = {:.0} msg/s; latency p50 {:.0} µs, p99 {:.0} µs, max {:.0} µs",
            received as f64 / wall,
            stats::percentile(&lat, 50.0),
            stats::percentile(&lat, 99.0),
            lat[lat.len() - 1]
        );
    }
}

fn mcap() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bench.mcap");
    let n = 100_000u64;
    let bytes = msgs::cdr::to_bytes(&trajectory(0)).unwrap();
    let topic = wia_runtime::topics::JOINT_TARGETS;
    let name = topic.absolute();
    let t0 = Instant::now();
    let mut bag = wia_runtime::bag::BagWriter::create(&path).unwrap();
    bag.add_table_topic(&topic).unwrap();
    for i in 0..n {
        // Serialized once: the benchmark measures the bag, not CDR.
        bag.write(
            &name,
            &SerializedMessage(bytes.clone()),
            1_000_000_000 + i * 1_000_000,
            0,
        )
        .unwrap();
    }
    bag.finish().unwrap();
    let write_s = t0.elapsed().as_secs_f64();
    let payload_mb = (n as f64 * bytes.len() as f64) / 1e6;
    let file_mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
    let t1 = Instant::now();
    let (messages, _) = wia_runtime::bag::read_messages(&path, false).unwrap();
    let read_s = t1.elapsed().as_secs_f64();
    assert_eq!(messages.len() as u64, n);
    println!(
        "mcap: {n} JointTrajectory messages ({payload_mb:.1} MB of CDR, {file_mb:.1} MB on disk, zstd): record {:.0} MB/s ({:.0} msg/s), read {:.0} MB/s ({:.0} msg/s)",
        payload_mb / write_s,
        n as f64 / write_s,
        payload_mb / read_s,
        n as f64 / read_s
    );
}

fn main() {
    if !netns::is_isolated() {
        mcap();
        netns::reexec_isolated();
    }
    dds();
}
