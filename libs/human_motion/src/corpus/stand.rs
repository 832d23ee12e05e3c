//! Standing still, and the idle standing that gestures are layered on.

use std::f64::consts::TAU;

use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Body, Controls};
use super::locomotion::swung_arm;
use super::{Action, Side, Style, Take, frames_for, hold};
use crate::skeleton::FPS;

pub(crate) fn sample(rng: &mut impl Rng, max_s: f64) -> Action {
    Action::StandStill {
        duration_s: rng.random_range(2.0..max_s.clamp(2.5, 6.0)),
    }
}

/// `n` frames of quiet standing: a slow sway of the pelvis over the feet, breathing,
/// arms hanging with a little drift.
pub(crate) fn idle(body: &Body, style: &Style, rng: &mut ChaCha8Rng, n: usize) -> Vec<Controls> {
    let sway_f = rng.random_range(0.15..0.3);
    let breath_f = rng.random_range(0.2..0.35);
    let (p1, p2, p3) = (
        rng.random_range(0.0..TAU),
        rng.random_range(0.0..TAU),
        rng.random_range(0.0..TAU),
    );
    let sway = rng.random_range(0.004..0.012);
    let mut frames = hold(body, style, n);
    // Ease the sway in and out so the ends are exactly neutral.
    let ease = |t: f64, total: f64| (t / 0.6).min((total - t) / 0.6).clamp(0.0, 1.0);
    let total = n as f64 / FPS as f64;
    for (i, c) in frames.iter_mut().enumerate() {
        let t = i as f64 / FPS as f64;
        let e = ease(t, total);
        c.pelvis.y += e * sway * (TAU * sway_f * t + p1).sin();
        c.pelvis.x += e * 0.4 * sway * (TAU * sway_f * 0.7 * t + p2).sin();
        let breath = e * (TAU * breath_f * t + p3).sin();
        c.pelvis.z -= 0.002 * (1.0 + breath) * e;
        c.spine_flex = 0.015 * breath;
        c.neck_pitch = 0.02 * breath;
        for s in [Side::Left, Side::Right] {
            c.arms[s.index()] = swung_arm(s, 0.03 * breath * s.sign(), 0.2);
        }
    }
    frames
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let Action::StandStill { duration_s } = *action else {
        unreachable!("not a stand-still action")
    };
    let n = frames_for(duration_s);
    Take {
        frames: idle(body, style, rng, n),
        lead_in: n / 3,
        lead_out: n / 3,
    }
}
