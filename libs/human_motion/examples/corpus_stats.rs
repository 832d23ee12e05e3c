//! Generates a corpus and reports what the README states: generation speed, clip and
//! caption statistics, kinematic soundness, semantic-check pass rates and the feature
//! round-trip error. `cargo run --release -p human_motion --example corpus_stats -- [SEED] [COUNT]`

use std::collections::BTreeMap;
use std::time::Instant;

use human_motion::checks::{
    check_clip, max_bone_length_deviation, max_foot_slide, min_joint_height,
};
use human_motion::corpus::{Corpus, CorpusConfig};
use human_motion::dataset::Split;
use human_motion::features::{Features, max_joint_error};

fn main() {
    let mut args = std::env::args().skip(1);
    let seed: u64 = args.next().map_or(1, |a| a.parse().expect("seed"));
    let count: usize = args.next().map_or(500, |a| a.parse().expect("count"));
    let t0 = Instant::now();
    let corpus = Corpus::generate(&CorpusConfig::new(seed, count));
    let gen_s = t0.elapsed().as_secs_f64();
    let frames: usize = corpus.clips.iter().map(|c| c.motion.num_frames()).sum();
    println!(
        "generated {count} clips, {frames} frames ({:.1} min of motion) in {gen_s:.2} s: {:.1} ms/clip, {:.0} frames/s",
        frames as f64 / 20.0 / 60.0,
        1e3 * gen_s / count as f64,
        frames as f64 / gen_s
    );
    report_soundness(&corpus);
    report_clips(&corpus, count);
    report_checks(&corpus);
    report_examples(&corpus);
}

/// Bone lengths, foot sliding, floor penetration and the feature round trip.
fn report_soundness(corpus: &Corpus) {
    let (mut bone, mut slide, mut low, mut rt) = (0.0f64, 0.0f64, f64::INFINITY, 0.0f64);
    let t1 = Instant::now();
    for c in &corpus.clips {
        bone = bone.max(max_bone_length_deviation(&c.motion));
        let sl = max_foot_slide(&c.motion, 0.015);
        if sl > 0.01 {
            println!("slide {sl:.4} m/frame in {} [{}]", c.id, c.label());
        }
        slide = slide.max(sl);
        low = low.min(min_joint_height(&c.motion));
        let f = Features::from_motion(&c.motion).expect("features");
        rt = rt.max(max_joint_error(&f.to_motion(), &c.motion.canonicalized()));
    }
    println!(
        "features + round trip of every clip: {:.2} s",
        t1.elapsed().as_secs_f64()
    );
    println!(
        "max bone-length change {:.2e} m, max foot slide in contact {:.4} m/frame, lowest joint {:.4} m, max round-trip error {:.2e} m",
        bone, slide, low, rt
    );
}

/// Durations, sequences, the validation split and captions.
fn report_clips(corpus: &Corpus, count: usize) {
    let durations: Vec<f32> = corpus.clips.iter().map(|c| c.motion.duration_s()).collect();
    let mean_d = durations.iter().sum::<f32>() / durations.len() as f32;
    let (min_d, max_d) = durations
        .iter()
        .fold((f32::MAX, f32::MIN), |(a, b), &d| (a.min(d), b.max(d)));
    println!("durations {min_d:.2}..{max_d:.2} s, mean {mean_d:.2} s");
    let seq = corpus.clips.iter().filter(|c| c.segments.len() > 1).count();
    let val = corpus.split(Split::Validation).count();
    let caps: usize = corpus.clips.iter().map(|c| c.captions.len()).sum();
    let distinct: std::collections::HashSet<&String> =
        corpus.clips.iter().flat_map(|c| &c.captions).collect();
    println!(
        "{seq} sequences; {val} validation clips; {caps} captions ({} distinct), {:.1} per clip",
        distinct.len(),
        caps as f64 / count as f64
    );
}

/// Semantic-check pass rates per skill, and the first failures.
fn report_checks(corpus: &Corpus) {
    let mut by_skill: BTreeMap<&str, (usize, usize)> = BTreeMap::new();
    let mut failures = Vec::new();
    for c in &corpus.clips {
        for (s, r) in c.segments.iter().zip(check_clip(c)) {
            let e = by_skill.entry(s.action.skill().name()).or_default();
            e.0 += 1;
            if r.passed {
                e.1 += 1;
            } else {
                failures.push(format!("{} [{}] {}: {}", c.id, c.label(), r.name, r.detail));
            }
        }
    }
    for (k, (n, ok)) in &by_skill {
        println!("  {k:14} {ok:4}/{n:4} segments pass their check");
    }
    for f in failures.iter().take(20) {
        println!("FAIL {f}");
    }
}

/// A sequence's and a validation clip's first captions.
fn report_examples(corpus: &Corpus) {
    if let Some(c) = corpus.clips.iter().find(|c| c.segments.len() > 1) {
        println!(
            "example: {} → {:?}",
            c.label(),
            &c.captions[..3.min(c.captions.len())]
        );
    }
    if let Some(c) = corpus.split(Split::Validation).next() {
        println!(
            "validation example: {} → {:?}",
            c.label(),
            &c.captions[..3.min(c.captions.len())]
        );
    }
}
