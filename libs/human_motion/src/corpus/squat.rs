//! Squat: hips back and down with the torso leaning forward and the arms reaching
//! forward for balance, then back up; feet planted.

use std::f64::consts::FRAC_PI_2;

use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Arm, Body, arm_dir, bend};
use super::curves::Track;
use super::stand::idle;
use super::{Action, Side, Style, Take, frames_for};
use crate::skeleton::FPS;

pub(crate) fn sample(rng: &mut impl Rng, max_s: f64) -> Action {
    let rep_s = rng.random_range(1.2..2.4);
    let max = (((max_s - 1.4) / rep_s).floor() as usize).clamp(1, 3);
    Action::Squat {
        depth: rng.random_range(0.2..0.45),
        reps: rng.random_range(1..=max),
        rep_s,
    }
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let Action::Squat { depth, reps, rep_s } = *action else {
        unreachable!("not a squat")
    };
    let lead_in = rng.random_range(0.4..0.8);
    let lead_out = rng.random_range(0.5..0.9);
    let mut drop = Track::new().key(lead_in, 0.0);
    let mut t = lead_in;
    for _ in 0..reps {
        let r = rep_s * rng.random_range(0.9..1.1);
        drop.push(t + 0.45 * r, 1.0);
        drop.push(t + 0.55 * r, 1.0);
        drop.push(t + r, 0.0);
        t += r + rng.random_range(0.05..0.3);
    }
    let end = drop.end() + lead_out;
    let mut frames = idle(body, style, rng, frames_for(end));
    let reach_arms = rng.random_range(1.0..1.45);
    for (i, c) in frames.iter_mut().enumerate() {
        let q = drop.eval(i as f64 / FPS as f64);
        let d = depth * q;
        c.pelvis.z -= d;
        c.pelvis.x -= 0.4 * d;
        c.pitch = 0.75 * d;
        c.spine_flex = 0.35 * d;
        c.neck_pitch = -0.9 * d;
        for s in [Side::Left, Side::Right] {
            let upper = arm_dir(s, 0.12 + reach_arms * q, FRAC_PI_2 * (1.0 - q) + 0.1 * q);
            c.arms[s.index()] = Arm {
                upper,
                fore: bend(upper, Vector3::x(), 0.2),
            };
        }
    }
    Take {
        lead_in: frames_for(lead_in),
        lead_out: frames_for(lead_out),
        frames,
    }
}
