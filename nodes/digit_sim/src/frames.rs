//! Conversions between nalgebra (f64, the model side) and rapier (glam, f32), and the joint
//! frame conventions shared by building the world and reading it back.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::{Matrix, Pose, Rotation, Vector};

/// Converts a nalgebra pose to rapier's (glam, f32) pose.
pub fn to_pose(iso: &Isometry3<f64>) -> Pose {
    let t = iso.translation.vector;
    let q = iso.rotation.quaternion();
    Pose::from_parts(
        Vector::new(t.x as f32, t.y as f32, t.z as f32),
        Rotation::from_xyzw(q.i as f32, q.j as f32, q.k as f32, q.w as f32).normalize(),
    )
}

/// Converts rapier's pose to a nalgebra pose.
pub fn from_pose(p: &Pose) -> Isometry3<f64> {
    let t = p.translation;
    let q = p.rotation;
    Isometry3::from_parts(
        Translation3::new(t.x as f64, t.y as f64, t.z as f64),
        UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
            q.w as f64, q.x as f64, q.y as f64, q.z as f64,
        )),
    )
}

/// Converts a nalgebra vector to rapier's.
pub fn to_vec(v: &Vector3<f64>) -> Vector {
    Vector::new(v.x as f32, v.y as f32, v.z as f32)
}

/// Converts rapier's vector to nalgebra.
pub fn from_vec(v: Vector) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

pub(crate) fn to_mat(m: &Matrix3<f64>) -> Matrix {
    // glam matrices are column-major, like nalgebra's storage.
    let c = |j: usize| Vector::new(m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32);
    Matrix::from_cols(c(0), c(1), c(2))
}

/// A rotation taking the x axis onto `axis` (the joint frame convention of rapier).
pub(crate) fn x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // Antiparallel: half a turn about any perpendicular axis.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// Pose of a rod body: origin at `a`, x axis towards `b`.
pub fn rod_pose(a: &Point3<f64>, b: &Point3<f64>) -> Isometry3<f64> {
    let d = b - a;
    Isometry3::from_parts(a.coords.into(), x_to(&d))
}

/// Joint angle of a tree joint from two body poses: rotation of frame 2 relative to frame 1
/// about frame 1's x axis.
pub fn joint_angle(
    p1: &Isometry3<f64>,
    f1: &Isometry3<f64>,
    p2: &Isometry3<f64>,
    f2: &Isometry3<f64>,
) -> f64 {
    let rel: UnitQuaternion<f64> =
        (p1.rotation * f1.rotation).inverse() * (p2.rotation * f2.rotation);
    let q = rel.quaternion();
    // Twist about x of the (nearly pure-x) relative rotation.
    let a = 2.0 * q.i.atan2(q.w);
    if a > std::f64::consts::PI {
        a - std::f64::consts::TAU
    } else if a < -std::f64::consts::PI {
        a + std::f64::consts::TAU
    } else {
        a
    }
}
