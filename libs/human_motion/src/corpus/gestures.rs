//! Arm gestures while standing: raise one hand, raise both hands, wave.

use std::f64::consts::{FRAC_PI_2, PI, TAU};

use nalgebra::{Rotation3, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Arm, Body, arm_dir, bend};
use super::curves::Track;
use super::stand::idle;
use super::{Action, Side, Skill, Style, Take, frames_for};
use crate::skeleton::FPS;

pub(crate) fn sample(skill: Skill, rng: &mut impl Rng, max_s: f64) -> Action {
    match skill {
        Skill::RaiseHand => {
            let raise_s = rng.random_range(0.5..1.2);
            let room = (max_s - 2.0 * raise_s - 1.2).max(0.6);
            Action::RaiseHand {
                side: Side::random(rng),
                elevation: rng.random_range(2.45..3.05),
                raise_s,
                hold_s: rng.random_range(0.5..room.clamp(0.6, 2.5)),
            }
        }
        Skill::BothHandsUp => {
            let room = (max_s - 3.0).max(0.7);
            Action::BothHandsUp {
                elevation: rng.random_range(2.5..3.05),
                spread: rng.random_range(0.2..0.8),
                hold_s: rng.random_range(0.6..room.clamp(0.7, 3.0)),
            }
        }
        _ => {
            let frequency_hz = rng.random_range(1.5..3.0);
            let max_waves = (((max_s - 2.8) * frequency_hz).floor() as usize).clamp(2, 5);
            Action::Wave {
                side: Side::random(rng),
                frequency_hz,
                waves: rng.random_range(2..=max_waves),
                amplitude: rng.random_range(0.25..0.5),
            }
        }
    }
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let lead_in = rng.random_range(0.3..0.8);
    let lead_out = rng.random_range(0.4..0.9);
    match *action {
        Action::RaiseHand {
            side,
            elevation,
            raise_s,
            hold_s,
        } => {
            let az = rng.random_range(0.2..0.6);
            let end = lead_in + 2.0 * raise_s + hold_s;
            let mut frames = idle(body, style, rng, frames_for(end + lead_out));
            let lift = raise_track(lead_in, raise_s, hold_s);
            for (i, c) in frames.iter_mut().enumerate() {
                let a = lift.eval(i as f64 / FPS as f64);
                c.arms[side.index()] = raised_arm(side, a, elevation, az);
                // Lean a touch away from the raised arm.
                c.spine_twist = 0.0;
                c.roll = -side.sign() * 0.02 * a;
            }
            take(frames, lead_in, lead_out)
        }
        Action::BothHandsUp {
            elevation,
            spread,
            hold_s,
        } => {
            let raise_s = rng.random_range(0.5..1.0);
            let end = lead_in + 2.0 * raise_s + hold_s;
            let mut frames = idle(body, style, rng, frames_for(end + lead_out));
            let lift = raise_track(lead_in, raise_s, hold_s);
            for (i, c) in frames.iter_mut().enumerate() {
                let a = lift.eval(i as f64 / FPS as f64);
                for s in [Side::Left, Side::Right] {
                    c.arms[s.index()] = raised_arm(s, a, elevation, spread);
                }
                c.neck_pitch -= 0.1 * a;
            }
            take(frames, lead_in, lead_out)
        }
        Action::Wave {
            side,
            frequency_hz,
            waves,
            amplitude,
        } => {
            let raise_s = rng.random_range(0.45..0.8);
            let wave_s = waves as f64 / frequency_hz;
            let end = lead_in + 2.0 * raise_s + wave_s;
            let mut frames = idle(body, style, rng, frames_for(end + lead_out));
            let lift = raise_track(lead_in, raise_s, wave_s);
            let elev = rng.random_range(1.5..2.1);
            let upper = arm_dir(side, elev, rng.random_range(1.1..1.45));
            // Forearm up from the elbow.
            let fore_up = bend(upper, Vector3::z(), (PI - elev - 0.1).max(0.6));
            let waving = Arm {
                upper,
                fore: fore_up,
            };
            let t_wave = lead_in + raise_s;
            for (i, c) in frames.iter_mut().enumerate() {
                let t = i as f64 / FPS as f64;
                let a = lift.eval(t);
                let swing = if t > t_wave && t < t_wave + wave_s {
                    amplitude * (TAU * frequency_hz * (t - t_wave)).sin()
                } else {
                    0.0
                };
                let mut pose = waving;
                pose.fore = Rotation3::from_axis_angle(&Vector3::x_axis(), swing) * fore_up;
                c.arms[side.index()] = Arm::hanging(side).blend(&pose, a);
            }
            take(frames, lead_in, lead_out)
        }
        _ => unreachable!("not a gesture"),
    }
}

/// 0 → 1 (raised) → 1 → 0 for a raise lasting `raise_s`, held `hold_s`.
fn raise_track(t0: f64, raise_s: f64, hold_s: f64) -> Track {
    Track::new()
        .key(t0, 0.0)
        .key(t0 + raise_s, 1.0)
        .key(t0 + raise_s + hold_s, 1.0)
        .key(t0 + 2.0 * raise_s + hold_s, 0.0)
}

/// The arm `a` (0..1) of the way from hanging to raised at `elevation`, turned `az`
/// out from the forward plane; the elbow bends a little on the way.
fn raised_arm(side: Side, a: f64, elevation: f64, az: f64) -> Arm {
    let e = 0.12 + a * (elevation - 0.12);
    let azimuth = FRAC_PI_2 + a * (az - FRAC_PI_2);
    let upper = arm_dir(side, e, azimuth);
    let elbow = 0.2 + 0.5 * (PI * a).sin() - 0.1 * a;
    Arm {
        upper,
        fore: bend(upper, Vector3::x() + Vector3::z() * a, elbow),
    }
}

fn take(frames: Vec<super::body::Controls>, lead_in: f64, lead_out: f64) -> Take {
    Take {
        lead_in: frames_for(lead_in),
        lead_out: frames_for(lead_out),
        frames,
    }
}
