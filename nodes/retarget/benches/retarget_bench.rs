//! Retargeting quality and speed over the paper's skills, from the procedural corpus.
//!
//! `cargo bench -p retarget` (or `cargo run --release -p retarget --bin retarget_bench`
//! is not needed: this is a `harness = false` bench). Prints one line per skill and a
//! total; `--json` prints JSON lines instead.

use retarget::{Retargeter, corpus_skills};

fn main() {
    let json = std::env::args().any(|a| a == "--json");
    let seeds: u64 = std::env::var("RETARGET_BENCH_SEEDS")
        .ok()
        .and_then(|s| s.parse().ok())
        .unwrap_or(3);
    let r = Retargeter::digit();
    let mut total_frames = 0usize;
    let mut total_s = 0.0;
    println!(
        "{:<14} {:>6} {:>9} {:>9} {:>5} {:>9} {:>9} {:>9} {:>8}",
        "skill", "frames", "ee_mean", "ee_max", "viol", "loop_max", "slide", "slide/f", "fps"
    );
    for (name, motion) in corpus_skills(seeds) {
        let out = r
            .retarget(&motion, Some(&name), Default::default())
            .expect("corpus motions retarget");
        let rep = &out.report;
        total_frames += rep.frames;
        total_s += rep.solve_s;
        if json {
            println!("{}", serde_json::json!({"skill": name, "report": rep}));
        } else {
            println!(
                "{:<14} {:>6} {:>8.2}cm {:>8.2}cm {:>5} {:>8.1e}m {:>8.2}cm {:>8.2}cm {:>8.0}  per-ee {:.1?}cm it {:.2} relaxed {} failed {}",
                name,
                rep.frames,
                100.0 * rep.ee_error_mean_m,
                100.0 * rep.ee_error_max_m,
                rep.joint_limit_violations,
                rep.loop_error_max_m,
                100.0 * rep.foot_slide_m,
                100.0 * rep.foot_slide_per_frame_m,
                rep.frames_per_s,
                rep.ee_error_mean_per_ee_m.map(|e| 100.0 * e),
                rep.iterations_mean,
                rep.relaxed_qps,
                rep.failed_qps,
            );
        }
    }
    println!(
        "total: {total_frames} frames in {total_s:.3} s = {:.0} frames/s (one thread)",
        total_frames as f64 / total_s
    );
}
