//! Kick: shift the weight onto the support leg, lift the kicking foot, draw it back,
//! swing it forward and up, bring it back and set it down where it started.

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{ANKLE_HEIGHT, Body, Controls, Foot};
use super::curves::{Track, bump, minjerk};
use super::locomotion::swung_arm;
use super::stand::idle;
use super::{Action, Side, Style, Take, frames_for};
use crate::skeleton::FPS;

pub(crate) fn sample(rng: &mut impl Rng, _max_s: f64) -> Action {
    let quick = rng.random::<bool>();
    Action::Kick {
        side: Side::random(rng),
        height: rng.random_range(0.35..0.75),
        duration_s: if quick {
            rng.random_range(0.55..0.85)
        } else {
            rng.random_range(1.3..2.0)
        },
    }
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let Action::Kick {
        side,
        height,
        duration_s: d,
    } = *action
    else {
        unreachable!("not a kick")
    };
    let lead_in = rng.random_range(0.4..0.8);
    let shift = rng.random_range(0.35..0.6);
    let lead_out = rng.random_range(0.5..0.9);
    let t1 = lead_in + shift; // lift-off
    let t2 = t1 + d; // touch-down
    let end = t2 + shift + lead_out;
    let mut frames = idle(body, style, rng, frames_for(end));
    let timing = Timing {
        lead_in,
        shift,
        t1,
        t2,
        d,
    };
    let planted = frames[0].feet[side.index()];
    shift_weight(&mut frames, side, height, &timing, rng);
    swing_leg(&mut frames, body, side, height, planted, &timing);
    Take {
        lead_in: frames_for(lead_in),
        lead_out: frames_for(lead_out),
        frames,
    }
}

/// When the kick happens, s.
struct Timing {
    lead_in: f64,
    /// Time to shift the weight onto the support leg (and back).
    shift: f64,
    /// Lift-off of the kicking foot.
    t1: f64,
    /// Its touch-down.
    t2: f64,
    /// The kick, lift-off to touch-down.
    d: f64,
}

/// The body over the support foot for the whole kick, leaning back as the leg swings
/// up, the arms countering the leg.
fn shift_weight(
    frames: &mut [Controls],
    side: Side,
    height: f64,
    k: &Timing,
    rng: &mut ChaCha8Rng,
) {
    let support = side.other();
    let over = frames[0].feet[support.index()].ankle.y * rng.random_range(0.75..0.9);
    // Weight over the support foot for the whole kick; still at lift-off and touch-down.
    let weight = Track::new()
        .key(k.lead_in, 0.0)
        .key(k.t1, 1.0)
        .key(k.t2, 1.0)
        .key(k.t2 + k.shift, 0.0);
    let lean = Track::new()
        .key(k.t1 + 0.15 * k.d, 0.0)
        .key(k.t1 + 0.55 * k.d, 1.0)
        .key(k.t2 - 0.15 * k.d, 0.0);
    for (i, c) in frames.iter_mut().enumerate() {
        let t = i as f64 / FPS as f64;
        let w = weight.eval(t);
        let l = lean.eval(t);
        c.pelvis.y = c.pelvis.y * (1.0 - w) + over * w;
        c.pelvis.z -= 0.015 * w;
        c.pitch = -0.12 * l * (height / 0.6);
        c.roll = support.sign() * 0.03 * w;
        // Arms counter the leg: the opposite arm forward, the same-side arm back.
        c.arms[support.index()] = swung_arm(support, 0.45 * l, 0.4);
        c.arms[side.index()] = swung_arm(side, -0.3 * l, 0.3);
    }
}

/// The kicking foot from `planted`: drawn back, swung forward and up to `height`, brought
/// back and set down, in polar coordinates about the moving hip (sagittal plane).
fn swing_leg(
    frames: &mut [Controls],
    body: &Body,
    side: Side,
    height: f64,
    planted: Foot,
    k: &Timing,
) {
    let (t1, t2, d) = (k.t1, k.t2, k.d);
    let polar = |c: &Controls| {
        let rel = planted.ankle - body.hip(c, side);
        (
            rel.x.atan2(-rel.z),
            (rel.x * rel.x + rel.z * rel.z).sqrt(),
            rel.y,
        )
    };
    let i1 = frames_for(t1).min(frames.len() - 1);
    let i2 = frames_for(t2).min(frames.len() - 1);
    let (th0, r0, y0) = polar(&frames[i1]);
    let (th1, r1, y1) = polar(&frames[i2]);
    let peak = frames_for(t1 + 0.55 * d).min(frames.len() - 1);
    let hip_z = body.hip(&frames[peak], side).z;
    let rk = 0.95 * body.reach();
    let thk = ((hip_z - height) / rk).clamp(-0.5, 0.99).acos();
    let theta = Track::new()
        .key(0.0, th0)
        .key(0.12, th0)
        .key(0.3, -0.35)
        .key(0.55, thk)
        .key(0.78, 0.3)
        .key(0.9, th1)
        .key(1.0, th1);
    let radius = Track::new()
        .key(0.0, r0)
        .key(0.12, r0 - 0.06)
        .key(0.3, r0 - 0.22)
        .key(0.55, rk)
        .key(0.78, r1 - 0.24)
        .key(0.9, r1 - 0.06)
        .key(1.0, r1);
    for (i, c) in frames.iter_mut().enumerate() {
        let t = i as f64 / FPS as f64;
        if t <= t1 || t >= t2 {
            c.feet[side.index()] = planted;
            continue;
        }
        let s = (t - t1) / d;
        let (th, r) = (theta.eval(s), radius.eval(s));
        let lat = y0 + (y1 - y0) * minjerk(s);
        let hip = body.hip(c, side);
        let mut ankle = hip + Vector3::new(r * th.sin(), lat, -r * th.cos());
        ankle.z = ankle.z.max(ANKLE_HEIGHT);
        c.feet[side.index()] = Foot {
            ankle,
            yaw: 0.0,
            pitch: 0.35 * bump(s),
        };
    }
}
