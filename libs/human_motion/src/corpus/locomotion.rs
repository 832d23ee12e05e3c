//! Stepping skills: walk forward and backward, run, step to the side, turn around.

use nalgebra::{Rotation3, Vector2, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Arm, Body, Controls, bend};
use super::curves::{Track, smooth};
use super::gait::{Follow, FootPlan, LIFT_FRACTION, Print, Step, follow_plan, leg_spread, stance};
use super::{Action, Side, Skill, Style, Take, frames_for};
use crate::skeleton::FPS;

pub(crate) fn sample(skill: Skill, rng: &mut impl Rng, max_s: f64) -> Action {
    let steps_in = |rng: &mut dyn rand::RngCore, period: f64, overhead: f64, lo: usize| -> usize {
        let hi = (((max_s - overhead) / period).floor() as isize - 1).max(lo as isize) as usize;
        rng.random_range(lo.min(hi)..=hi)
    };
    match skill {
        Skill::WalkForward => {
            let speed: f64 = rng.random_range(0.5..1.7);
            let step_length =
                ((0.36 + 0.22 * speed) * rng.random_range(0.9f64..1.1)).clamp(0.35, 0.8);
            let steps = steps_in(rng, step_length / speed, 1.8, 3);
            Action::WalkForward {
                speed,
                step_length,
                steps,
            }
        }
        Skill::WalkBackward => {
            let speed: f64 = rng.random_range(0.4..1.0);
            let step_length =
                ((0.24 + 0.2 * speed) * rng.random_range(0.9f64..1.1)).clamp(0.25, 0.5);
            let steps = steps_in(rng, step_length / speed, 1.8, 3);
            Action::WalkBackward {
                speed,
                step_length,
                steps,
            }
        }
        Skill::Run => {
            let speed: f64 = rng.random_range(2.4..3.6);
            let step_length = (0.55 + 0.2 * speed) * rng.random_range(0.92..1.08);
            let steps = steps_in(rng, step_length / speed, 2.0, 6);
            Action::Run {
                speed,
                step_length,
                steps,
            }
        }
        Skill::SideStep => {
            let step_s = rng.random_range(0.45..0.85);
            let steps = steps_in(rng, 2.0 * (step_s + 0.18), 1.0, 2).min(5);
            Action::SideStep {
                side: Side::random(rng),
                step_width: rng.random_range(0.22..0.45),
                steps,
                step_s,
            }
        }
        _ => Action::TurnAround {
            side: Side::random(rng),
            angle: rng.random_range(2.7..3.5),
            step_s: rng.random_range(0.4..0.7),
        },
    }
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let straight_ahead = |gait, dir, speed, step_length, steps| Straight {
        gait,
        dir,
        speed,
        step_length,
        steps,
    };
    match *action {
        Action::WalkForward {
            speed,
            step_length,
            steps,
        } => straight(
            body,
            style,
            rng,
            straight_ahead(Gait::Walk, 1.0, speed, step_length, steps),
        ),
        Action::WalkBackward {
            speed,
            step_length,
            steps,
        } => straight(
            body,
            style,
            rng,
            straight_ahead(Gait::Walk, -1.0, speed, step_length, steps),
        ),
        Action::Run {
            speed,
            step_length,
            steps,
        } => straight(
            body,
            style,
            rng,
            straight_ahead(Gait::Run, 1.0, speed, step_length, steps),
        ),
        Action::SideStep {
            side,
            step_width,
            steps,
            step_s,
        } => side_step(body, style, rng, side, step_width, steps, step_s),
        Action::TurnAround {
            side,
            angle,
            step_s,
        } => turn(body, style, rng, side, angle, step_s),
        _ => unreachable!("not a stepping action"),
    }
}

#[derive(Clone, Copy, PartialEq)]
enum Gait {
    Walk,
    Run,
}

/// An arm swung `phi` forward (negative: back) from hanging, elbow bent `elbow`.
pub(crate) fn swung_arm(side: Side, phi: f64, elbow: f64) -> Arm {
    let hang = Arm::hanging(side).upper;
    let upper = Rotation3::from_axis_angle(&Vector3::y_axis(), -phi) * hang;
    Arm {
        upper,
        fore: bend(upper, Vector3::x(), elbow),
    }
}

/// 0 → 1 → 0 over the active part of a take (for leaning, crouching, arm carriage).
fn activity(start: f64, end: f64) -> Track {
    Track::new()
        .key(start - 0.35, 0.0)
        .key(start + 0.25, 1.0)
        .key(end - 0.15, 1.0)
        .key(end + 0.4, 0.0)
}

/// A walk or run along a straight line.
#[derive(Clone, Copy)]
struct Straight {
    gait: Gait,
    /// 1 forward, −1 backward.
    dir: f64,
    /// m/s.
    speed: f64,
    /// m.
    step_length: f64,
    steps: usize,
}

impl Straight {
    /// Fraction of the full step length at step `k`: walks start with a short step; runs
    /// build up and slow down over their first and last steps.
    fn ramp(&self, k: usize) -> f64 {
        let steps = self.steps;
        match self.gait {
            Gait::Walk => {
                if k == 0 {
                    0.6
                } else {
                    1.0
                }
            }
            Gait::Run => {
                [0.45f64, 0.7, 0.9]
                    .get(k)
                    .copied()
                    .unwrap_or(1.0)
                    .min(match steps - k.min(steps) {
                        0 | 1 => 0.55,
                        2 => 0.8,
                        _ => 1.0,
                    })
            }
        }
    }

    /// Double support before step `k` (negative: flight) and its swing time, s.
    fn step_timing(&self, k: usize, period: f64, flight: f64) -> (f64, f64) {
        let steps = self.steps;
        match self.gait {
            Gait::Walk => (0.2 * period, 0.8 * period),
            Gait::Run if k < 2 || steps - k < 2 => (0.1 * period, 0.9 * period),
            Gait::Run => (-flight * period, (1.0 + flight) * period),
        }
    }

    /// Foot clearance of a swing, m (lower for the closing step).
    fn swing_height(&self, closing: bool) -> f64 {
        let speed = self.speed;
        let full = match self.gait {
            Gait::Walk if self.dir > 0.0 => 0.07 + 0.03 * speed,
            Gait::Walk => 0.07,
            Gait::Run => 0.16 + 0.04 * speed,
        };
        full * if closing { 0.7 } else { 1.0 }
    }

    /// Toe pitch of the swinging foot, rad.
    fn swing_pitch(&self) -> f64 {
        match self.gait {
            Gait::Run => 0.4,
            Gait::Walk if self.dir > 0.0 => 0.25,
            Gait::Walk => 0.05,
        }
    }

    /// The footsteps after `lead_in`: alternating feet, the last one closing beside the other.
    fn footsteps(&self, body: &Body, w: f64, lead_in: f64, rng: &mut ChaCha8Rng) -> FootPlan {
        let (gait, dir, steps) = (self.gait, self.dir, self.steps);
        let mut plan = FootPlan::new(stance(body, Vector2::zeros(), 0.0, w));
        let period = self.step_length / self.speed;
        let flight = if gait == Gait::Run {
            rng.random_range(0.32..0.42)
        } else {
            0.0
        };
        let mut side = Side::random(rng);
        let mut x = [0.0f64; 2]; // forward position of each foot's print
        let mut last_land = 0.0;
        for k in 0..=steps {
            let closing = k == steps;
            let other = x[side.other().index()];
            let target = if closing {
                other
            } else {
                other + dir * self.step_length * self.ramp(k)
            };
            let (ds, swing) = self.step_timing(k, period, flight);
            let lift = if k == 0 { lead_in } else { last_land + ds };
            let land = lift + swing;
            let lateral = side.sign() * w / 2.0 + rng.random_range(-0.012..0.012);
            plan.steps.push(Step {
                side,
                lift,
                land,
                to: Print {
                    xy: Vector2::new(target - body.ankle_back, lateral),
                    yaw: 0.0,
                },
                height: self.swing_height(closing),
                lift_fraction: if gait == Gait::Run {
                    0.06
                } else {
                    LIFT_FRACTION
                },
                push_off: gait == Gait::Run,
                pitch: self.swing_pitch(),
            });
            x[side.index()] = target;
            last_land = land;
            side = side.other();
        }
        plan
    }
}

fn straight(body: &Body, style: &Style, rng: &mut ChaCha8Rng, s: Straight) -> Take {
    let w = style.width;
    let lead_in = rng.random_range(0.5..0.9);
    let plan = s.footsteps(body, w, lead_in, rng);
    let period = s.step_length / s.speed;
    let lead_out = rng.random_range(0.7..1.1);
    let end = plan.end_time();
    let n = frames_for(end + lead_out);
    let sigma = if s.gait == Gait::Run { 0.35 } else { 0.3 } * period;
    // A runner's weight is on the stance foot alone.
    let swing_weight = if s.gait == Gait::Run { 0.05 } else { 0.5 };
    let mut frames = follow_plan(
        body,
        &plan,
        n,
        w,
        Follow {
            sigma_s: sigma,
            swing_weight,
            lead_s: 0.0,
        },
    );
    carry_upper_body(&mut frames, &plan, s, style, activity(lead_in, end));
    Take {
        lead_in: frames_for((lead_in - 0.45).max(0.0)),
        lead_out: frames_for((lead_out - 0.5).max(0.0)),
        frames,
    }
}

/// Pelvis height, lean, twist and arm swing over frames that follow a straight walk's or
/// run's footsteps, scaled by `act` (0 standing, 1 under way).
fn carry_upper_body(
    frames: &mut [Controls],
    plan: &FootPlan,
    s: Straight,
    style: &Style,
    act: Track,
) {
    let (gait, dir, speed) = (s.gait, s.dir, s.speed);
    let n = frames.len();
    let base_z = frames[0].pelvis.z;
    let lean = match gait {
        Gait::Walk if dir > 0.0 => 0.03 + 0.03 * speed,
        Gait::Walk => -0.03,
        Gait::Run => 0.12 + 0.02 * speed,
    };
    let swing_amp = style.arm_swing
        * if gait == Gait::Run {
            0.55
        } else {
            0.22 + 0.1 * speed
        };
    // Flight between running stances: both feet swinging, smoothed into a pelvis lift.
    let air: Vec<f64> = (0..n)
        .map(|i| {
            let t = i as f64 / FPS as f64;
            let both =
                plan.foot(Side::Left, t).1.is_some() && plan.foot(Side::Right, t).1.is_some();
            if gait == Gait::Run && both { 1.0 } else { 0.0 }
        })
        .collect();
    let air = smooth(&air, 0.06 * FPS as f64);
    for (i, f) in frames.iter_mut().enumerate() {
        let t = i as f64 / FPS as f64;
        let a = act.eval(t);
        let spread = (leg_spread(f) / s.step_length).clamp(-1.5, 1.5);
        let airborne = air[i];
        let crouch = match gait {
            Gait::Walk => 0.01 + 0.01 * speed,
            Gait::Run => 0.06,
        };
        f.pelvis.z = base_z - a * crouch + 0.05 * airborne;
        f.pitch = a * lean;
        f.yaw += 0.08 * spread * a;
        f.spine_twist = -0.18 * spread * a;
        let elbow_active = if gait == Gait::Run { 1.45 } else { 0.2 };
        for side in [Side::Left, Side::Right] {
            let phi = -side.sign() * swing_amp * spread * a;
            let elbow = 0.2 + a * (elbow_active - 0.2) + 0.25 * phi.max(0.0);
            f.arms[side.index()] = swung_arm(side, phi, elbow);
        }
    }
}

fn side_step(
    body: &Body,
    style: &Style,
    rng: &mut ChaCha8Rng,
    side: Side,
    step_width: f64,
    steps: usize,
    step_s: f64,
) -> Take {
    let w = style.width;
    let mut plan = FootPlan::new(stance(body, Vector2::zeros(), 0.0, w));
    let lead_in = rng.random_range(0.5..0.9);
    let mut t = lead_in;
    let mut y = [plan.start[0].xy.y, plan.start[1].xy.y];
    let x0 = plan.start[0].xy.x;
    for _ in 0..steps {
        for (foot, out) in [(side, true), (side.other(), false)] {
            let target = if out {
                y[foot.index()] + side.sign() * step_width
            } else {
                y[side.index()] - side.sign() * w
            };
            let dur = step_s * rng.random_range(0.9..1.1);
            plan.steps.push(Step {
                side: foot,
                lift: t,
                land: t + dur,
                to: Print {
                    xy: Vector2::new(x0 + rng.random_range(-0.01..0.01), target),
                    yaw: 0.0,
                },
                height: rng.random_range(0.06..0.09),
                pitch: 0.05,
                lift_fraction: LIFT_FRACTION,
                push_off: false,
            });
            y[foot.index()] = target;
            t += dur + rng.random_range(0.1..0.25);
        }
    }
    let lead_out = rng.random_range(0.7..1.1);
    let end = plan.end_time();
    let n = frames_for(end + lead_out);
    let mut frames = follow_plan(
        body,
        &plan,
        n,
        w,
        Follow {
            sigma_s: 0.45 * step_s,
            swing_weight: 0.4,
            lead_s: 0.0,
        },
    );
    let act = activity(lead_in, end);
    for (i, f) in frames.iter_mut().enumerate() {
        let a = act.eval(i as f64 / FPS as f64);
        for s in [Side::Left, Side::Right] {
            // Arms float a little away from the body while stepping sideways.
            let mut arm = Arm::hanging(s);
            arm.upper = super::body::arm_dir(
                s,
                0.12 + 0.15 * a * style.arm_swing,
                std::f64::consts::FRAC_PI_2,
            );
            arm.fore = bend(arm.upper, Vector3::x(), 0.25);
            f.arms[s.index()] = arm;
        }
        f.roll = -side.sign() * 0.02 * a;
    }
    Take {
        lead_in: frames_for((lead_in - 0.45).max(0.0)),
        lead_out: frames_for((lead_out - 0.5).max(0.0)),
        frames,
    }
}

fn turn(
    body: &Body,
    style: &Style,
    rng: &mut ChaCha8Rng,
    side: Side,
    angle: f64,
    step_s: f64,
) -> Take {
    let w = style.width;
    let mut plan = FootPlan::new(stance(body, Vector2::zeros(), 0.0, w));
    let lead_in = rng.random_range(0.5..0.9);
    // At most about 50° between the feet at any time.
    let n = (angle / 0.87).ceil() as usize + 1;
    let mut t = lead_in;
    let mut foot = side;
    for k in 0..n {
        let yaw = side.sign() * angle * ((k + 1) as f64 / (n - 1) as f64).min(1.0);
        let print = stance(body, Vector2::zeros(), yaw, w)[foot.index()];
        let dur = step_s * rng.random_range(0.9..1.1);
        plan.steps.push(Step {
            side: foot,
            lift: t,
            land: t + dur,
            to: print,
            height: rng.random_range(0.06..0.09),
            pitch: 0.05,
            lift_fraction: LIFT_FRACTION,
            push_off: false,
        });
        t += dur + rng.random_range(0.04..0.14);
        foot = foot.other();
    }
    let lead_out = rng.random_range(0.7..1.1);
    let end = plan.end_time();
    let frames_n = frames_for(end + lead_out);
    let mut frames = follow_plan(
        body,
        &plan,
        frames_n,
        w,
        Follow {
            sigma_s: 0.3 * step_s,
            swing_weight: 0.5,
            lead_s: 0.0,
        },
    );
    let act = activity(lead_in, end);
    for (i, f) in frames.iter_mut().enumerate() {
        let a = act.eval(i as f64 / FPS as f64);
        // The chest leads the turn a little.
        f.spine_twist = side.sign() * 0.12 * a;
        for s in [Side::Left, Side::Right] {
            f.arms[s.index()] = swung_arm(s, 0.1 * a * style.arm_swing, 0.3 + 0.2 * a);
        }
    }
    Take {
        lead_in: frames_for((lead_in - 0.45).max(0.0)),
        lead_out: frames_for((lead_out - 0.5).max(0.0)),
        frames,
    }
}
