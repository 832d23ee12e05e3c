//! Jumping skills: hop forward, jump in place, celebrate (cheer with hops). The pelvis
//! crouches, pushes off, flies on a ballistic arc (g = 9.81 m/s²) and absorbs the
//! landing; feet stay planted on the floor except in flight, when they travel with the
//! body from the take-off prints to the landing prints.

use nalgebra::{Vector2, Vector3};
use rand::Rng;
use rand_chacha::ChaCha8Rng;

use super::body::{Arm, Body, Controls, Foot, arm_dir, bend};
use super::curves::{Track, bump, hermite, minjerk};
use super::gait::{Print, stance};
use super::locomotion::swung_arm;
use super::{Action, Side, Skill, Style, Take, frames_for};
use crate::skeleton::FPS;

const G: f64 = 9.81;

pub(crate) fn sample(skill: Skill, rng: &mut impl Rng, max_s: f64) -> Action {
    match skill {
        Skill::HopForward => {
            let hops_max = (((max_s - 2.4) / 0.8).floor() as usize).clamp(1, 4);
            Action::HopForward {
                distance: rng.random_range(0.25..0.8),
                height: rng.random_range(0.08..0.22),
                hops: rng.random_range(1..=hops_max),
            }
        }
        Skill::JumpInPlace => {
            let max = (((max_s - 1.2) / 1.3).floor() as usize).clamp(1, 3);
            Action::JumpInPlace {
                height: rng.random_range(0.1..0.3),
                jumps: rng.random_range(1..=max),
            }
        }
        _ => {
            let max = (((max_s - 2.2) / 0.55).floor() as usize).clamp(2, 6);
            Action::Celebrate {
                height: rng.random_range(0.06..0.14),
                hops: rng.random_range(2..=max),
                arm_amplitude: rng.random_range(0.5..1.0),
            }
        }
    }
}

/// One jump of a series.
struct Jump {
    distance: f64,
    height: f64,
    crouch: f64,
    /// Jump again straight out of this landing (no standing up in between).
    rebound: bool,
}

/// A piece of a one-dimensional trajectory.
#[derive(Clone, Copy)]
enum Piece {
    Hermite {
        t0: f64,
        t1: f64,
        p0: f64,
        p1: f64,
        v0: f64,
        v1: f64,
    },
    Ballistic {
        t0: f64,
        t1: f64,
        p0: f64,
        v0: f64,
        g: f64,
    },
}

impl Piece {
    fn span(&self) -> (f64, f64) {
        match *self {
            Piece::Hermite { t0, t1, .. } | Piece::Ballistic { t0, t1, .. } => (t0, t1),
        }
    }
    fn eval(&self, t: f64) -> f64 {
        match *self {
            Piece::Hermite {
                t0,
                t1,
                p0,
                p1,
                v0,
                v1,
            } => hermite(t0, t1, p0, p1, v0, v1, t),
            Piece::Ballistic { t0, p0, v0, g, .. } => {
                let s = t - t0;
                p0 + v0 * s - 0.5 * g * s * s
            }
        }
    }
    fn end_value(&self) -> f64 {
        self.eval(self.span().1)
    }
}

/// Piecewise trajectory, held constant outside its pieces.
#[derive(Default)]
struct Path1 {
    pieces: Vec<Piece>,
    start: f64,
}

impl Path1 {
    fn eval(&self, t: f64) -> f64 {
        let mut v = self.start;
        for p in &self.pieces {
            let (t0, t1) = p.span();
            if t < t0 {
                break;
            }
            if t <= t1 {
                return p.eval(t);
            }
            v = p.end_value();
        }
        v
    }
}

struct Flight {
    t0: f64,
    t1: f64,
    from: [Print; 2],
    to: [Print; 2],
    z_takeoff: f64,
    tuck: f64,
}

#[derive(Clone, Copy, PartialEq)]
enum Arms {
    Swing,
    Cheer(f64),
}

pub(crate) fn generate(action: &Action, body: &Body, style: &Style, rng: &mut ChaCha8Rng) -> Take {
    let (jumps, arms): (Vec<Jump>, Arms) = match *action {
        Action::HopForward {
            distance,
            height,
            hops,
        } => (
            (0..hops)
                .map(|i| Jump {
                    distance: distance * rng.random_range(0.9..1.1),
                    height: height * rng.random_range(0.9..1.1),
                    crouch: rng.random_range(0.12..0.2),
                    rebound: i + 1 < hops,
                })
                .collect(),
            Arms::Swing,
        ),
        Action::JumpInPlace { height, jumps } => {
            let rebound = rng.random::<f64>() < 0.4;
            (
                (0..jumps)
                    .map(|i| Jump {
                        distance: 0.0,
                        height: height * rng.random_range(0.9..1.1),
                        crouch: rng.random_range(0.12..0.24),
                        rebound: rebound && i + 1 < jumps,
                    })
                    .collect(),
                Arms::Swing,
            )
        }
        Action::Celebrate {
            height,
            hops,
            arm_amplitude,
        } => (
            (0..hops)
                .map(|i| Jump {
                    distance: rng.random_range(-0.03..0.03),
                    height: height * rng.random_range(0.85..1.15),
                    crouch: rng.random_range(0.06..0.11),
                    rebound: i + 1 < hops,
                })
                .collect(),
            Arms::Cheer(arm_amplitude),
        ),
        _ => unreachable!("not a jumping action"),
    };
    series(body, style, rng, &jumps, arms)
}

fn series(body: &Body, style: &Style, rng: &mut ChaCha8Rng, jumps: &[Jump], arms: Arms) -> Take {
    let w = style.width;
    let stand = Controls::standing(body, w);
    let lead_in = rng.random_range(0.4..0.8);
    let mut plan = Plan::new(body, w, stand.pelvis.z, lead_in);
    for (i, j) in jumps.iter().enumerate() {
        plan.jump(body, w, j, i + 1 < jumps.len(), rng);
    }
    let t = plan.t;
    let lead_out = rng.random_range(0.6..1.0);
    let end = t + lead_out;
    let n = frames_for(end);

    let cheer = match arms {
        Arms::Cheer(a) => Some(cheer_tracks(lead_in, &plan.flights, t, a)),
        Arms::Swing => None,
    };
    let frames = (0..n)
        .map(|i| pose(i as f64 / FPS as f64, stand, &plan, cheer.as_ref(), style))
        .collect();
    Take {
        lead_in: frames_for((lead_in - 0.05).max(0.0)),
        lead_out: frames_for((lead_out - 0.1).max(0.0)),
        frames,
    }
}

/// A jump series laid out in time: the pelvis height and forward paths, the flights,
/// the stance prints and the arm phase.
struct Plan {
    /// Standing pelvis height.
    zs: f64,
    z: Path1,
    x: Path1,
    flights: Vec<Flight>,
    /// The prints the feet stand on from each time on.
    stances: Vec<(f64, [Print; 2])>,
    /// Arm phase keys: -1 = swung back (crouch), 1 = forward/up (flight), 0 = rest.
    arm: Track,
    /// End of what is planned so far.
    t: f64,
    /// Forward position of the current prints.
    centre: f64,
    /// When rebounding: (depth, pelvis x relative to the prints, x velocity, landing time).
    crouched: Option<(f64, f64, f64, f64)>,
}

/// A jump's take-off: vertical speed, flight time, forward lean of the pelvis over the
/// prints at take-off (and back at landing) and forward speed in flight.
struct Takeoff {
    v0: f64,
    tf: f64,
    lean: f64,
    u: f64,
}

impl Plan {
    fn new(body: &Body, w: f64, zs: f64, lead_in: f64) -> Plan {
        Plan {
            zs,
            z: Path1 {
                pieces: vec![],
                start: zs,
            },
            x: Path1 {
                pieces: vec![],
                start: 0.0,
            },
            flights: Vec::new(),
            stances: vec![(0.0, stance(body, Vector2::zeros(), 0.0, w))],
            arm: Track::new().key(0.0, 0.0).key(lead_in, 0.0),
            t: lead_in,
            centre: 0.0,
            crouched: None,
        }
    }

    /// Adds a jump: crouch (unless rebounding), push off, fly, land; `more` when another
    /// jump follows.
    fn jump(&mut self, body: &Body, w: f64, j: &Jump, more: bool, rng: &mut ChaCha8Rng) {
        let v0 = (2.0 * G * j.height).sqrt();
        let tf = 2.0 * v0 / G;
        let lean = (0.25 * j.distance.abs()).min(0.1) * j.distance.signum();
        let u = (j.distance - 2.0 * lean) / tf;
        let off = Takeoff { v0, tf, lean, u };
        let stance_start = self.crouch(j, rng);
        self.push_off(j, &off, stance_start);
        self.fly(body, w, j, &off);
        self.land(j, &off, more, rng);
    }

    /// Where the push-off's stance starts: (crouch depth, pelvis x, x velocity, time);
    /// from standing, crouches first.
    fn crouch(&mut self, j: &Jump, rng: &mut ChaCha8Rng) -> (f64, f64, f64, f64) {
        match self.crouched {
            Some((d, xr, vx, t_land)) => (d, self.centre + xr, vx, t_land),
            None => {
                let (t, zs) = (self.t, self.zs);
                let tc = rng.random_range(0.35..0.6);
                self.z.pieces.push(Piece::Hermite {
                    t0: t,
                    t1: t + tc,
                    p0: zs,
                    p1: zs - j.crouch,
                    v0: 0.0,
                    v1: 0.0,
                });
                self.arm.push(t + tc, -1.0);
                self.t += tc;
                (j.crouch, self.centre, 0.0, t)
            }
        }
    }

    fn push_off(&mut self, j: &Jump, off: &Takeoff, stance: (f64, f64, f64, f64)) {
        let (depth, x_from, vx_from, t_stance_start) = stance;
        let (t, zs) = (self.t, self.zs);
        let tp = (2.0 * j.crouch / off.v0).clamp(0.15, 0.35);
        self.z.pieces.push(Piece::Hermite {
            t0: t,
            t1: t + tp,
            p0: zs - depth,
            p1: zs,
            v0: 0.0,
            v1: off.v0,
        });
        self.x.pieces.push(Piece::Hermite {
            t0: t_stance_start,
            t1: t + tp,
            p0: x_from,
            p1: self.centre + off.lean,
            v0: vx_from,
            v1: off.u,
        });
        self.t += tp;
    }

    fn fly(&mut self, body: &Body, w: f64, j: &Jump, off: &Takeoff) {
        let (t, zs, tf) = (self.t, self.zs, off.tf);
        let from = self.stances.last().expect("a stance").1;
        let to = stance(body, Vector2::new(self.centre + j.distance, 0.0), 0.0, w);
        self.z.pieces.push(Piece::Ballistic {
            t0: t,
            t1: t + tf,
            p0: zs,
            v0: off.v0,
            g: G,
        });
        self.x.pieces.push(Piece::Ballistic {
            t0: t,
            t1: t + tf,
            p0: self.centre + off.lean,
            v0: off.u,
            g: 0.0,
        });
        self.flights.push(Flight {
            t0: t,
            t1: t + tf,
            from,
            to,
            z_takeoff: zs,
            tuck: 0.08 + 0.5 * j.height,
        });
        self.arm.push(t + 0.5 * tf, 1.0);
        self.t += tf;
        self.centre += j.distance;
        self.stances.push((self.t, to));
    }

    /// Lands and absorbs; then either stays crouched for a rebound or stands up (and
    /// pauses before a next jump).
    fn land(&mut self, j: &Jump, off: &Takeoff, more: bool, rng: &mut ChaCha8Rng) {
        let (zs, lean, u) = (self.zs, off.lean, off.u);
        let land_depth = j.crouch * rng.random_range(0.7..1.0);
        let tl = (2.0 * land_depth / off.v0).clamp(0.15, 0.4);
        let land_t = self.t;
        self.z.pieces.push(Piece::Hermite {
            t0: land_t,
            t1: land_t + tl,
            p0: zs,
            p1: zs - land_depth,
            v0: -off.v0,
            v1: 0.0,
        });
        self.t += tl;
        if j.rebound && more {
            // Straight into the next push: its stance starts at this landing.
            self.arm.push(self.t, -0.6);
            self.crouched = Some((land_depth, -lean, u, land_t));
            return;
        }
        let t = self.t;
        let tr = rng.random_range(0.45..0.75);
        self.z.pieces.push(Piece::Hermite {
            t0: t,
            t1: t + tr,
            p0: zs - land_depth,
            p1: zs,
            v0: 0.0,
            v1: 0.0,
        });
        self.x.pieces.push(Piece::Hermite {
            t0: land_t,
            t1: t + tr,
            p0: self.centre - lean,
            p1: self.centre,
            v0: u,
            v1: 0.0,
        });
        self.arm.push(t, 0.3);
        self.t += tr;
        self.arm.push(self.t, 0.0);
        self.crouched = None;
        if more {
            self.t += rng.random_range(0.15..0.5);
            self.arm.push(self.t, 0.0);
        }
    }
}

/// The body at time `tt` of a planned series: pelvis on its paths, feet on the prints
/// or in flight, crouch in the trunk, arms swinging with the jumps or cheering.
fn pose(
    tt: f64,
    stand: Controls,
    plan: &Plan,
    cheer: Option<&(Track, Track)>,
    style: &Style,
) -> Controls {
    let (x, z) = (&plan.x, &plan.z);
    let mut c = stand;
    c.pelvis = Vector3::new(x.eval(tt), 0.0, z.eval(tt));
    c.feet = feet_at(tt, &plan.stances, &plan.flights, c.pelvis, x, z);
    let crouch = ((plan.zs - c.pelvis.z) / 0.2).clamp(0.0, 1.5);
    c.pitch = 0.3 * crouch;
    c.spine_flex = 0.15 * crouch;
    c.neck_pitch = -0.1 * crouch;
    match cheer {
        None => {
            let phase = plan.arm.eval(tt);
            let phi = if phase >= 0.0 {
                0.0 + 1.9 * phase
            } else {
                0.9 * phase
            } * style.arm_swing.min(1.1);
            for s in [Side::Left, Side::Right] {
                c.arms[s.index()] = swung_arm(s, phi, 0.25 + 0.3 * phase.abs());
            }
        }
        Some((elev, elbow)) => {
            let (e, b) = (elev.eval(tt), elbow.eval(tt));
            for s in [Side::Left, Side::Right] {
                let upper = arm_dir(s, e, 0.5 + 0.6 * (e / 3.0).min(1.0) * 0.5);
                let toward = Vector3::new(0.3, -s.sign() * 0.3, 1.0);
                c.arms[s.index()] = Arm {
                    upper,
                    fore: bend(upper, toward, b),
                };
            }
        }
    }
    c
}

/// Cheering arms: up overhead from the first crouch, pumping with each hop, down after.
fn cheer_tracks(lead_in: f64, flights: &[Flight], end: f64, amp: f64) -> (Track, Track) {
    let mut elev = Track::new().key(lead_in, 0.12);
    let mut elbow = Track::new().key(lead_in, 0.2);
    let first = flights.first().map_or(lead_in + 0.5, |f| f.t0);
    let up = (lead_in + first) / 2.0 + 0.1;
    elev.push(up.max(lead_in + 0.2), 2.5);
    elbow.push(up.max(lead_in + 0.2), 0.5 + 0.6 * amp);
    for f in flights {
        let mid = (f.t0 + f.t1) / 2.0;
        if mid > elev.end() + 0.05 {
            elev.push(mid, 2.75 + 0.3 * amp);
            elbow.push(mid, 0.15);
        }
        let low = f.t1 + 0.12;
        if low > elev.end() + 0.05 {
            elev.push(low, 2.75 - 0.45 * amp);
            elbow.push(low, 0.4 + 1.0 * amp);
        }
    }
    let down = elev.end().max(end - 0.2) + 0.6;
    elev.push(down, 0.12);
    elbow.push(down, 0.2);
    (elev, elbow)
}

fn feet_at(
    t: f64,
    stances: &[(f64, [Print; 2])],
    flights: &[Flight],
    pelvis: Vector3<f64>,
    x: &Path1,
    z: &Path1,
) -> [Foot; 2] {
    if let Some(f) = flights.iter().find(|f| t > f.t0 && t < f.t1) {
        let s = (t - f.t0) / (f.t1 - f.t0);
        let p_to = Vector2::new(x.eval(f.t0), 0.0);
        let p_land = Vector2::new(x.eval(f.t1), 0.0);
        return [Side::Left, Side::Right].map(|side| {
            let i = side.index();
            let off0 = f.from[i].xy - p_to;
            let off1 = f.to[i].xy - p_land;
            let off = off0 + (off1 - off0) * minjerk(s);
            let xy = pelvis.xy() + off;
            // The knees pull up from the first instant of flight, so the feet clear
            // the floor faster than they travel with the body.
            let lift =
                (z.eval(t) - f.z_takeoff).max(0.0) + f.tuck * (std::f64::consts::PI * s).sin();
            Foot {
                ankle: Vector3::new(xy.x, xy.y, super::body::ANKLE_HEIGHT + lift),
                yaw: 0.0,
                pitch: 0.25 * bump(s),
            }
        });
    }
    let prints = stances
        .iter()
        .rev()
        .find(|(t0, _)| t >= *t0)
        .map_or(stances[0].1, |s| s.1);
    prints.map(|p| Foot::planted(p.xy, p.yaw))
}
