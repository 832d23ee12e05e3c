//! The body model of the generator: per-frame controls (pelvis pose, spine, arm and
//! foot targets) turned into joint rotations — analytic two-bone leg IK and aimed arm
//! bones — and then into positions by the skeleton's forward kinematics, so every bone
//! keeps its length exactly.

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector2, Vector3};

use super::Side;
use super::curves::softmin;
use crate::skeleton::{NUM_JOINTS, Skeleton, joint};

/// Height of the ankle joint above the floor when the foot is flat. As in HumanML3D,
/// the floor is at the lowest joint: a flat foot's ball joint is at z = 0.
pub(crate) const ANKLE_HEIGHT: f64 = 0.06;

/// An arm pose: upper-arm and forearm directions (unit) in the chest (spine3) frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Arm {
    pub upper: Vector3<f64>,
    pub fore: Vector3<f64>,
}

impl Arm {
    /// Relaxed, hanging at the side with the elbow slightly bent.
    pub(crate) fn hanging(side: Side) -> Arm {
        let upper = arm_dir(side, 0.12, std::f64::consts::FRAC_PI_2);
        Arm {
            upper,
            fore: bend(upper, Vector3::x(), 0.2),
        }
    }

    /// Interpolates directions (normalised lerp), `w` = 0 gives `self`.
    pub(crate) fn blend(&self, other: &Arm, w: f64) -> Arm {
        let mix = |a: Vector3<f64>, b: Vector3<f64>| {
            let v = a * (1.0 - w) + b * w;
            if v.norm() < 1e-6 { b } else { v.normalize() }
        };
        Arm {
            upper: mix(self.upper, other.upper),
            fore: mix(self.fore, other.fore),
        }
    }
}

/// Direction in the chest frame `elevation` radians up from hanging straight down,
/// turned `azimuth` from the forward plane toward the arm's own side (0 = forward,
/// π/2 = out to the side).
pub(crate) fn arm_dir(side: Side, elevation: f64, azimuth: f64) -> Vector3<f64> {
    let (se, ce) = elevation.sin_cos();
    let (sa, ca) = azimuth.sin_cos();
    Vector3::new(se * ca, side.sign() * se * sa, -ce).normalize()
}

/// `upper` turned by `angle` toward `toward` (the elbow's bend).
pub(crate) fn bend(upper: Vector3<f64>, toward: Vector3<f64>, angle: f64) -> Vector3<f64> {
    let w = toward - upper * upper.dot(&toward);
    if w.norm() < 1e-9 {
        return upper;
    }
    (upper * angle.cos() + w.normalize() * angle.sin()).normalize()
}

/// A foot target: ankle position in the world and the foot's yaw and pitch (pitch > 0
/// turns the toes down).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Foot {
    pub ankle: Vector3<f64>,
    pub yaw: f64,
    pub pitch: f64,
}

impl Foot {
    /// A flat foot resting on the floor at `xy`.
    pub(crate) fn planted(xy: Vector2<f64>, yaw: f64) -> Foot {
        Foot {
            ankle: Vector3::new(xy.x, xy.y, ANKLE_HEIGHT),
            yaw,
            pitch: 0.0,
        }
    }
}

/// Everything that poses the body in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Controls {
    /// Pelvis position, world.
    pub pelvis: Vector3<f64>,
    /// Pelvis heading about z (0 = facing +x).
    pub yaw: f64,
    /// Pelvis forward tilt.
    pub pitch: f64,
    /// Pelvis roll (positive lowers the right side).
    pub roll: f64,
    /// Forward bend of the whole spine (split over its three joints).
    pub spine_flex: f64,
    /// Twist of the whole spine about its axis (positive turns the chest left).
    pub spine_twist: f64,
    /// Nod of the head (positive looks down).
    pub neck_pitch: f64,
    /// Left and right arm.
    pub arms: [Arm; 2],
    /// Left and right foot.
    pub feet: [Foot; 2],
}

impl Controls {
    /// Standing upright at the origin facing +x, feet `width` apart (ankle centres).
    pub(crate) fn standing(body: &Body, width: f64) -> Controls {
        let feet = [Side::Left, Side::Right]
            .map(|s| Foot::planted(Vector2::new(-body.ankle_back, s.sign() * width / 2.0), 0.0));
        let mut c = Controls {
            pelvis: Vector3::zeros(),
            yaw: 0.0,
            pitch: 0.0,
            roll: 0.0,
            spine_flex: 0.0,
            spine_twist: 0.0,
            neck_pitch: 0.0,
            arms: [Arm::hanging(Side::Left), Arm::hanging(Side::Right)],
            feet,
        };
        c.pelvis.z = body.standing_height(width);
        c
    }

    /// The same pose turned by `yaw` about the vertical through the origin and moved by
    /// `shift` (horizontal).
    pub(crate) fn transformed(&self, yaw: f64, shift: Vector2<f64>) -> Controls {
        let r = Rotation3::from_axis_angle(&Vector3::z_axis(), yaw);
        let mv = |p: Vector3<f64>| r * p + Vector3::new(shift.x, shift.y, 0.0);
        let mut c = *self;
        c.pelvis = mv(self.pelvis);
        c.yaw += yaw;
        for f in &mut c.feet {
            f.ankle = mv(f.ankle);
            f.yaw += yaw;
        }
        c
    }
}

/// The generator's body: a skeleton plus the derived leg geometry.
#[derive(Debug, Clone)]
pub(crate) struct Body {
    pub skeleton: Skeleton,
    thigh: f64,
    shank: f64,
    /// How far the ankle sits behind the hip in the rest pose.
    pub ankle_back: f64,
}

impl Body {
    pub(crate) fn new(skeleton: Skeleton) -> Body {
        let thigh = skeleton.offsets[joint::LEFT_KNEE].norm();
        let shank = skeleton.offsets[joint::LEFT_ANKLE].norm();
        let ankle_back =
            -(skeleton.offsets[joint::LEFT_KNEE] + skeleton.offsets[joint::LEFT_ANKLE]).x;
        Body {
            skeleton,
            thigh,
            shank,
            ankle_back,
        }
    }

    /// Longest hip-to-ankle distance the generator plans with (knees never lock).
    pub(crate) fn reach(&self) -> f64 {
        0.985 * (self.thigh + self.shank)
    }

    /// Pelvis height standing with nearly straight legs, feet `width` apart.
    pub(crate) fn standing_height(&self, width: f64) -> f64 {
        let hip = self.skeleton.offsets[joint::LEFT_HIP];
        let lateral = width / 2.0 - hip.y;
        let r = 0.975 * (self.thigh + self.shank);
        ANKLE_HEIGHT + (r * r - lateral * lateral).sqrt() - hip.z
    }

    /// Hip position of `side` for the pelvis pose of `c`.
    pub(crate) fn hip(&self, c: &Controls, side: Side) -> Vector3<f64> {
        c.pelvis + pelvis_rotation(c) * self.skeleton.offsets[hip_index(side)]
    }

    /// Lowers the pelvis where needed so both ankle targets stay within reach: a smooth
    /// minimum of the wanted height and the highest height each leg allows.
    pub(crate) fn settle_pelvis(&self, frames: &mut [Controls]) {
        let reach = self.reach();
        for c in frames {
            let r = pelvis_rotation(c);
            let mut limits = vec![c.pelvis.z];
            for side in [Side::Left, Side::Right] {
                let off = r * self.skeleton.offsets[hip_index(side)];
                let foot = c.feet[side.index()].ankle;
                let dh = (Vector2::new(c.pelvis.x + off.x, c.pelvis.y + off.y) - foot.xy()).norm();
                let dh = dh.min(0.98 * reach);
                limits.push(foot.z - off.z + (reach * reach - dh * dh).sqrt());
            }
            c.pelvis.z = softmin(&limits, 0.008);
        }
    }

    /// Joint rotations (local, per joint) realising the controls.
    pub(crate) fn pose(&self, c: &Controls) -> [UnitQuaternion<f64>; NUM_JOINTS] {
        let off = &self.skeleton.offsets;
        let mut local = [UnitQuaternion::identity(); NUM_JOINTS];
        let rp = pelvis_rotation(c);
        local[joint::PELVIS] = rp;
        let seg = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), c.spine_twist / 3.0)
            * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), c.spine_flex / 3.0);
        for j in [joint::SPINE1, joint::SPINE2, joint::SPINE3] {
            local[j] = seg;
        }
        local[joint::NECK] = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), c.neck_pitch);
        let chest = rp * seg * seg * seg;

        for side in [Side::Left, Side::Right] {
            let (collar, shoulder, elbow, wrist) = match side {
                Side::Left => (
                    joint::LEFT_COLLAR,
                    joint::LEFT_SHOULDER,
                    joint::LEFT_ELBOW,
                    joint::LEFT_WRIST,
                ),
                Side::Right => (
                    joint::RIGHT_COLLAR,
                    joint::RIGHT_SHOULDER,
                    joint::RIGHT_ELBOW,
                    joint::RIGHT_WRIST,
                ),
            };
            let arm = c.arms[side.index()];
            let up = chest * arm.upper;
            let fore = chest * arm.fore;
            let fwd = chest * Vector3::x();
            // Twist the upper arm so that the elbow bends in the plane of the forearm.
            let hint = perp(fore, up) + perp(fwd, up) * 0.05;
            let g_sh = align(off[elbow], Vector3::x(), up, hint);
            local[collar] = UnitQuaternion::identity();
            local[shoulder] = chest.inverse() * g_sh;
            let g_el = between(&(g_sh * off[wrist]), &fore) * g_sh;
            local[elbow] = g_sh.inverse() * g_el;
        }

        for side in [Side::Left, Side::Right] {
            let (hip, knee, ankle, toe) = leg_joints(side);
            let foot = c.feet[side.index()];
            let h = c.pelvis + rp * off[hip];
            let fwd_foot = Vector3::new(foot.yaw.cos(), foot.yaw.sin(), 0.0);
            let fwd_pelvis = rp * Vector3::x();
            let knee_dir = (fwd_foot + fwd_pelvis).normalize();
            let (k, a) = self.leg_ik(h, foot.ankle, knee_dir);
            let g_hip = align(off[knee], Vector3::x(), k - h, knee_dir);
            local[hip] = rp.inverse() * g_hip;
            let g_knee = between(&(g_hip * off[ankle]), &(a - k)) * g_hip;
            local[knee] = g_hip.inverse() * g_knee;
            let g_ankle = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), foot.yaw)
                * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), foot.pitch);
            local[ankle] = g_knee.inverse() * g_ankle;
            let _ = toe;
        }
        local
    }

    /// Joint positions of the controls (forward kinematics of [`Body::pose`]).
    pub(crate) fn solve(&self, c: &Controls) -> [Vector3<f64>; NUM_JOINTS] {
        self.skeleton.forward_kinematics(c.pelvis, &self.pose(c))
    }

    /// Two-bone IK: knee and (reachable) ankle positions for hip `h` and ankle target
    /// `a`, bending the knee toward `knee_dir`.
    fn leg_ik(
        &self,
        h: Vector3<f64>,
        a: Vector3<f64>,
        knee_dir: Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let (l1, l2) = (self.thigh, self.shank);
        let d_vec = a - h;
        let dist = d_vec.norm().clamp((l1 - l2).abs() + 1e-4, l1 + l2 - 1e-6);
        let u = d_vec.normalize();
        let mut w = perp(knee_dir, u);
        if w.norm() < 1e-9 {
            w = perp(Vector3::x(), u);
        }
        let w = w.normalize();
        let cos_a = ((l1 * l1 + dist * dist - l2 * l2) / (2.0 * l1 * dist)).clamp(-1.0, 1.0);
        let sin_a = (1.0 - cos_a * cos_a).sqrt();
        let k = h + (u * cos_a + w * sin_a) * l1;
        (k, h + u * dist)
    }
}

fn hip_index(side: Side) -> usize {
    match side {
        Side::Left => joint::LEFT_HIP,
        Side::Right => joint::RIGHT_HIP,
    }
}

fn leg_joints(side: Side) -> (usize, usize, usize, usize) {
    match side {
        Side::Left => (
            joint::LEFT_HIP,
            joint::LEFT_KNEE,
            joint::LEFT_ANKLE,
            joint::LEFT_FOOT,
        ),
        Side::Right => (
            joint::RIGHT_HIP,
            joint::RIGHT_KNEE,
            joint::RIGHT_ANKLE,
            joint::RIGHT_FOOT,
        ),
    }
}

pub(crate) fn pelvis_rotation(c: &Controls) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::z_axis(), c.yaw)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), c.pitch)
        * UnitQuaternion::from_axis_angle(&Vector3::x_axis(), c.roll)
}

/// Component of `v` perpendicular to `axis` (unit or not).
fn perp(v: Vector3<f64>, axis: Vector3<f64>) -> Vector3<f64> {
    let a = axis.normalize();
    v - a * a.dot(&v)
}

fn between(u: &Vector3<f64>, v: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(u, v).unwrap_or_else(|| {
        let p = perp(Vector3::x(), *u);
        let p = if p.norm() < 1e-6 {
            perp(Vector3::y(), *u)
        } else {
            p
        };
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(p), std::f64::consts::PI)
    })
}

/// Rotation taking direction `a0` onto `a1` and, as nearly as possible, `b0` onto `b1`.
fn align(
    a0: Vector3<f64>,
    b0: Vector3<f64>,
    a1: Vector3<f64>,
    b1: Vector3<f64>,
) -> UnitQuaternion<f64> {
    let frame = |a: Vector3<f64>, b: Vector3<f64>| -> Option<Matrix3<f64>> {
        let e1 = a.normalize();
        let e2 = perp(b, e1);
        if e2.norm() < 1e-9 {
            return None;
        }
        let e2 = e2.normalize();
        Some(Matrix3::from_columns(&[e1, e2, e1.cross(&e2)]))
    };
    match (frame(a0, b0), frame(a1, b1)) {
        (Some(f0), Some(f1)) => UnitQuaternion::from_rotation_matrix(
            &Rotation3::from_matrix_unchecked(f1 * f0.transpose()),
        ),
        _ => between(&a0, &a1),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_reaches_targets_and_keeps_bones() {
        let body = Body::new(Skeleton::default());
        let mut c = Controls::standing(&body, 0.2);
        c.feet[0].ankle += Vector3::new(0.3, 0.05, 0.2);
        c.feet[1].pitch = 0.3;
        c.arms[0] = Arm {
            upper: arm_dir(Side::Left, 2.8, 0.5),
            fore: bend(arm_dir(Side::Left, 2.8, 0.5), Vector3::x(), 0.4),
        };
        let p = body.solve(&c);
        assert!((p[joint::LEFT_ANKLE] - c.feet[0].ankle).norm() < 1e-9);
        assert!((p[joint::RIGHT_ANKLE] - c.feet[1].ankle).norm() < 1e-9);
        assert!(
            p[joint::LEFT_KNEE].x > p[joint::LEFT_HIP].x - 0.05,
            "knee bends forward"
        );
        assert!(
            p[joint::LEFT_WRIST].z > p[joint::HEAD].z,
            "arm raised overhead"
        );
        let up = (p[joint::LEFT_ELBOW] - p[joint::LEFT_SHOULDER]).normalize();
        assert!(up.z > 0.9);
        let stand = body.solve(&Controls::standing(&body, 0.2));
        assert!(
            stand[joint::LEFT_FOOT].z.abs() < 1e-9,
            "flat toes on the floor"
        );
        assert!(stand[joint::LEFT_WRIST].z < stand[joint::PELVIS].z);
    }
}
