//! Chaining actions into one clip: each next action starts where the previous one
//! stands, its planted lead-in overlapping the previous action's planted lead-out, and
//! the overlap is cross-faded so that one movement flows into the next.

use std::ops::Range;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Arm, Body, Controls, Foot};
use super::curves::{angle_diff, minjerk};
use super::{Take, end_pose};

/// Blend of two poses, `w` = 0 gives `a`.
fn blend(a: &Controls, b: &Controls, w: f64) -> Controls {
    let l = |x: f64, y: f64| x + (y - x) * w;
    let foot = |p: &Foot, q: &Foot| Foot {
        ankle: p.ankle + (q.ankle - p.ankle) * w,
        yaw: p.yaw + angle_diff(p.yaw, q.yaw) * w,
        pitch: l(p.pitch, q.pitch),
    };
    let arm = |p: &Arm, q: &Arm| p.blend(q, w);
    Controls {
        pelvis: a.pelvis + (b.pelvis - a.pelvis) * w,
        yaw: a.yaw + angle_diff(a.yaw, b.yaw) * w,
        pitch: l(a.pitch, b.pitch),
        roll: l(a.roll, b.roll),
        spine_flex: l(a.spine_flex, b.spine_flex),
        spine_twist: l(a.spine_twist, b.spine_twist),
        neck_pitch: l(a.neck_pitch, b.neck_pitch),
        arms: [arm(&a.arms[0], &b.arms[0]), arm(&a.arms[1], &b.arms[1])],
        feet: [foot(&a.feet[0], &b.feet[0]), foot(&a.feet[1], &b.feet[1])],
    }
}

/// Joins takes; returns the frames and each take's frame range.
pub(crate) fn chain(
    body: &Body,
    takes: Vec<Take>,
    rng: &mut ChaCha8Rng,
) -> (Vec<Controls>, Vec<Range<usize>>) {
    let mut takes = takes.into_iter();
    let first = takes.next().expect("at least one action");
    let mut out = first.frames;
    let mut ranges: Vec<Range<usize>> = Vec::new();
    ranges.push(0..out.len());
    let mut lead_out = first.lead_out;
    for next in takes {
        let (yaw, centre) = end_pose(body, out.last().expect("non-empty"));
        let mut b: Vec<Controls> = next
            .frames
            .iter()
            .map(|c| c.transformed(yaw, centre))
            .collect();
        // Shorten the standing between the two, then cross-fade what remains of it.
        let cut_a = (lead_out / 2).min(out.len().saturating_sub(1));
        out.truncate(out.len() - cut_a);
        let lead_out_left = lead_out - cut_a;
        let cut_b = (next.lead_in / 2).min(b.len().saturating_sub(1));
        b.drain(..cut_b);
        let lead_in_left = next.lead_in - cut_b;
        let m = lead_out_left
            .min(lead_in_left)
            .min(rng.random_range(6..=12));
        let start = out.len() - m;
        for i in 0..m {
            let w = minjerk((i + 1) as f64 / (m + 1) as f64);
            out[start + i] = blend(&out[start + i], &b[i], w);
        }
        if let Some(last) = ranges.last_mut() {
            last.end = out.len();
        }
        ranges.push(start..start + b.len());
        out.extend_from_slice(&b[m..]);
        lead_out = next.lead_out;
    }
    (out, ranges)
}
