//! Footstep planning shared by the stepping skills: a plan of footprints with lift-off
//! and touch-down times; feet that stay planted between steps and swing on smooth
//! paths (lift, then travel, then set down, so a foot never slides on the floor); and a
//! pelvis that follows the support.

use nalgebra::{Vector2, Vector3};

use super::Side;
use super::body::{ANKLE_HEIGHT, Body, Controls, Foot};
use super::curves::{bump, minjerk, smooth};
use crate::skeleton::FPS;

/// Fraction of a walking swing at each end spent lifting or setting down before the
/// foot travels (keeps feet from skating at lift-off and touch-down).
pub(crate) const LIFT_FRACTION: f64 = 0.2;

/// Where a foot stands: ankle position on the floor and the foot's yaw.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Print {
    pub xy: Vector2<f64>,
    pub yaw: f64,
}

/// One step: a foot lifts at `lift`, swings with apex `height` and lands on `to` at `land`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Step {
    pub side: Side,
    pub lift: f64,
    pub land: f64,
    pub to: Print,
    pub height: f64,
    /// Largest toe-down pitch during the swing (toe-up before landing).
    pub pitch: f64,
    /// Fraction of the swing at each end with the foot only rising or sinking.
    pub lift_fraction: f64,
    /// A running push-off: the foot leaves the floor already rising (height follows
    /// sin(πs) rather than sin²(πs)), so it clears the floor before the body outruns it.
    pub push_off: bool,
}

/// A footstep plan.
#[derive(Debug, Clone)]
pub(crate) struct FootPlan {
    pub start: [Print; 2],
    pub steps: Vec<Step>,
}

impl FootPlan {
    pub(crate) fn new(start: [Print; 2]) -> Self {
        Self {
            start,
            steps: Vec::new(),
        }
    }

    /// Time the last step lands.
    pub(crate) fn end_time(&self) -> f64 {
        self.steps.iter().map(|s| s.land).fold(0.0, f64::max)
    }

    /// The last print of each foot.
    #[cfg(test)]
    pub(crate) fn final_prints(&self) -> [Print; 2] {
        let mut p = self.start;
        for s in &self.steps {
            p[s.side.index()] = s.to;
        }
        p
    }

    /// The foot of `side` at time `t`, and its swing phase (0..1) if it is swinging.
    pub(crate) fn foot(&self, side: Side, t: f64) -> (Foot, Option<f64>) {
        let mut at = self.start[side.index()];
        for s in self.steps.iter().filter(|s| s.side == side) {
            if t >= s.land {
                at = s.to;
                continue;
            }
            if t > s.lift {
                let ph = (t - s.lift) / (s.land - s.lift);
                let lf = s.lift_fraction;
                let travel = minjerk((ph - lf) / (1.0 - 2.0 * lf));
                let xy = at.xy + (s.to.xy - at.xy) * travel;
                let yaw = at.yaw + (s.to.yaw - at.yaw) * travel;
                // Toe-down pitch is bounded by the lift so that the toes clear the floor.
                let pmax = s.pitch.min(0.4 * s.height / 0.12);
                let pitch = pmax * bump(ph) * (std::f64::consts::PI * ph).cos();
                let rise = if s.push_off {
                    (std::f64::consts::PI * ph).sin()
                } else {
                    bump(ph)
                };
                let foot = Foot {
                    ankle: Vector3::new(xy.x, xy.y, ANKLE_HEIGHT + s.height * rise),
                    yaw,
                    pitch,
                };
                return (foot, Some(ph));
            }
            break;
        }
        (Foot::planted(at.xy, at.yaw), None)
    }
}

/// How the pelvis follows the feet.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Follow {
    /// Gaussian smoothing of the support centre, seconds.
    pub sigma_s: f64,
    /// Weight of a swinging foot in the support centre (a planted foot has 1).
    pub swing_weight: f64,
    /// How far ahead in time the pelvis follows the support centre, seconds (running:
    /// puts the pelvis over the stance foot at mid-stance rather than at touch-down).
    pub lead_s: f64,
}

/// Controls for `n` frames of a plan: feet from the plan, pelvis over the (smoothed)
/// support centre and facing the feet's mean yaw, standing height, arms hanging.
/// Callers add pelvis height changes, lean and arm motion.
pub(crate) fn follow_plan(
    body: &Body,
    plan: &FootPlan,
    n: usize,
    width: f64,
    follow: Follow,
) -> Vec<Controls> {
    let base = Controls::standing(body, width);
    let mut frames = Vec::with_capacity(n);
    let mut cx = Vec::with_capacity(n);
    let mut cy = Vec::with_capacity(n);
    let mut yaw = Vec::with_capacity(n);
    for i in 0..n {
        let t = i as f64 / FPS as f64;
        let (l, lp) = plan.foot(Side::Left, t);
        let (r, rp) = plan.foot(Side::Right, t);
        let w = |p: Option<f64>| {
            p.map_or(1.0, |ph| {
                1.0 - (1.0 - follow.swing_weight) * bump(ph).sqrt()
            })
        };
        let (wl, wr) = (w(lp), w(rp));
        let c = (l.ankle.xy() * wl + r.ankle.xy() * wr) / (wl + wr);
        cx.push(c.x);
        cy.push(c.y);
        yaw.push((l.yaw + r.yaw) / 2.0);
        let mut f = base;
        f.feet = [l, r];
        frames.push(f);
    }
    let sigma = follow.sigma_s * FPS as f64;
    let (cx, cy, yaw) = (smooth(&cx, sigma), smooth(&cy, sigma), smooth(&yaw, sigma));
    let lead = (follow.lead_s * FPS as f64).round() as usize;
    let ahead_of = |v: &[f64], i: usize| v[(i + lead).min(v.len() - 1)];
    let (cx, cy): (Vec<f64>, Vec<f64>) =
        (0..n).map(|i| (ahead_of(&cx, i), ahead_of(&cy, i))).unzip();
    for (i, f) in frames.iter_mut().enumerate() {
        // The ankles sit behind the hips: put the pelvis that far ahead of them.
        let ahead = Vector2::new(yaw[i].cos(), yaw[i].sin()) * body.ankle_back;
        f.pelvis.x = cx[i] + ahead.x;
        f.pelvis.y = cy[i] + ahead.y;
        f.yaw = yaw[i];
    }
    frames
}

/// The two prints of a neutral stance `width` apart, centred on `centre`, facing `yaw`.
pub(crate) fn stance(body: &Body, centre: Vector2<f64>, yaw: f64, width: f64) -> [Print; 2] {
    let fwd = Vector2::new(yaw.cos(), yaw.sin());
    let left = Vector2::new(-yaw.sin(), yaw.cos());
    [Side::Left, Side::Right].map(|s| Print {
        xy: centre - fwd * body.ankle_back + left * (s.sign() * width / 2.0),
        yaw,
    })
}

/// Body-frame forward offset of the right ankle from the left (for arm swing).
pub(crate) fn leg_spread(c: &Controls) -> f64 {
    let fwd = Vector2::new(c.yaw.cos(), c.yaw.sin());
    (c.feet[1].ankle.xy() - c.feet[0].ankle.xy()).dot(&fwd)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::skeleton::Skeleton;

    #[test]
    fn feet_stay_put_between_steps_and_lift_before_moving() {
        let body = Body::new(Skeleton::default());
        let mut plan = FootPlan::new(stance(&body, Vector2::zeros(), 0.0, 0.2));
        let to = Print {
            xy: plan.start[0].xy + Vector2::new(0.4, 0.0),
            yaw: 0.0,
        };
        plan.steps.push(Step {
            side: Side::Left,
            lift: 0.5,
            land: 1.0,
            to,
            height: 0.1,
            pitch: 0.2,
            lift_fraction: LIFT_FRACTION,
            push_off: false,
        });
        let (f, p) = plan.foot(Side::Left, 0.4);
        assert!(p.is_none() && (f.ankle.xy() - plan.start[0].xy).norm() < 1e-12);
        let (f, _) = plan.foot(Side::Left, 0.5 + 0.5 * 0.19);
        assert!(
            (f.ankle.xy() - plan.start[0].xy).norm() < 1e-12,
            "still lifting"
        );
        assert!(f.ankle.z > ANKLE_HEIGHT + 0.01);
        let (f, _) = plan.foot(Side::Left, 1.2);
        assert!((f.ankle.xy() - to.xy).norm() < 1e-12 && f.ankle.z == ANKLE_HEIGHT);
        assert_eq!(plan.final_prints()[0], to);
    }
}
