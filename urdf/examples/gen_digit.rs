//! Writes `urdf/digit.urdf` and `urdf/digit_loops.json` from Digit v3's approximate
//! dimensions, masses, limits and standing angles written below:
//! `cargo run -p robot_model --release --example gen_digit`.
//!
//! Method: the left side is designed *as it stands* — every link frame's pose in the base
//! frame at the standing pose, from the segment lengths and masses below. Each joint's URDF
//! origin is then `W_parent⁻¹ · W_child · motion(axis, −q_stand)`, so that the
//! standing angles reproduce exactly this geometry (feet flat, under the hips). The right
//! side is the mirror image (y → −y): positions mirrored, rotations `M R M`, axes `M a`, so a
//! mirrored pose is obtained by negating every angle (and limits become `[−upper, −lower]`).
//! Rod lengths are the attachment-point distances in the standing pose.

use std::collections::BTreeMap;
use std::f64::consts::FRAC_PI_2;
use std::fmt::Write as _;

use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion, Vector3};
use robot_model::{LoopFile, LoopSpec, SpringSpec};

/// A primitive used for collision and, separately, for computing inertia.
#[derive(Clone, Copy)]
enum Geom {
    Box([f64; 3]),
    Cyl(f64, f64),
    Sphere(f64),
}

impl Geom {
    /// Inertia about the shape centre in the shape frame for mass `m`.
    fn inertia(&self, m: f64) -> Matrix3<f64> {
        match *self {
            Geom::Box([a, b, c]) => Matrix3::from_diagonal(&Vector3::new(
                m * (b * b + c * c) / 12.0,
                m * (a * a + c * c) / 12.0,
                m * (a * a + b * b) / 12.0,
            )),
            Geom::Cyl(r, h) => {
                let t = m * (3.0 * r * r + h * h) / 12.0;
                Matrix3::from_diagonal(&Vector3::new(t, t, m * r * r / 2.0))
            }
            Geom::Sphere(r) => Matrix3::from_diagonal_element(0.4 * m * r * r),
        }
    }
    fn xml(&self) -> String {
        match *self {
            Geom::Box([a, b, c]) => format!("<box size=\"{a:.4} {b:.4} {c:.4}\"/>"),
            Geom::Cyl(r, l) => format!("<cylinder radius=\"{r:.4}\" length=\"{l:.4}\"/>"),
            Geom::Sphere(r) => format!("<sphere radius=\"{r:.4}\"/>"),
        }
    }
}

#[derive(Clone)]
struct LinkSpec {
    name: String,
    mass: f64,
    /// Shape whose inertia stands for the link's, and its pose (centre = COM) in the link frame.
    mass_shape: Option<(Geom, Isometry3<f64>)>,
    collisions: Vec<(Geom, Isometry3<f64>)>,
    /// Link frame in the base frame at the standing pose.
    world: Isometry3<f64>,
}

#[derive(Clone)]
struct JointSpec {
    name: String,
    parent: String,
    child: String,
    fixed: bool,
    axis: Vector3<f64>,
    q_stand: f64,
    lower: f64,
    upper: f64,
    effort: f64,
    velocity: f64,
}

const M: Matrix3<f64> = Matrix3::new(1.0, 0.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0);

fn mirror_iso(iso: &Isometry3<f64>) -> Isometry3<f64> {
    let r = M * iso.rotation.to_rotation_matrix().matrix() * M;
    Isometry3::from_parts(
        Translation3::from(M * iso.translation.vector),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r)),
    )
}

fn iso(p: Vector3<f64>, r: Rotation3<f64>) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::from(p),
        UnitQuaternion::from_rotation_matrix(&r),
    )
}

fn ry(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::y_axis(), a)
}
fn rx(a: f64) -> Rotation3<f64> {
    Rotation3::from_axis_angle(&Vector3::x_axis(), a)
}

/// Direction at angle `a` from straight down, positive towards +x (sagittal plane).
fn down(a: f64) -> Vector3<f64> {
    Vector3::new(a.sin(), 0.0, -a.cos())
}
/// Frame whose x axis points along `down(a)` and whose y axis is the world y.
fn seg_frame(a: f64) -> Rotation3<f64> {
    ry(FRAC_PI_2 - a)
}
/// A cylinder along a segment frame's x axis, from 0 to `len`.
fn along_x(len: f64) -> Isometry3<f64> {
    iso(Vector3::new(len / 2.0, 0.0, 0.0), ry(FRAC_PI_2))
}
fn at(x: f64, y: f64, z: f64) -> Isometry3<f64> {
    Isometry3::translation(x, y, z)
}
fn deg(d: f64) -> f64 {
    d.to_radians()
}

/// A rod: (name, body_a, point_a in the base frame, body_b, point_b in the base frame, mass).
type Rod = (String, String, Vector3<f64>, String, Vector3<f64>, f64);

struct Side {
    links: Vec<LinkSpec>,
    joints: Vec<JointSpec>,
    rods: Vec<Rod>,
}

fn link(
    name: &str,
    mass: f64,
    world: Isometry3<f64>,
    shape: Option<(Geom, Isometry3<f64>)>,
    coll: Vec<(Geom, Isometry3<f64>)>,
) -> LinkSpec {
    LinkSpec {
        name: name.into(),
        mass,
        mass_shape: shape,
        collisions: coll,
        world,
    }
}

#[allow(clippy::too_many_arguments)]
fn joint(
    name: &str,
    parent: &str,
    axis: Vector3<f64>,
    q: f64,
    lo: f64,
    hi: f64,
    effort: f64,
    vel: f64,
) -> JointSpec {
    JointSpec {
        name: name.into(),
        parent: parent.into(),
        child: name.into(),
        fixed: false,
        axis,
        q_stand: q,
        lower: lo,
        upper: hi,
        effort,
        velocity: vel,
    }
}

fn fixed(name: &str, parent: &str, child: &str) -> JointSpec {
    JointSpec {
        name: name.into(),
        parent: parent.into(),
        child: child.into(),
        fixed: true,
        axis: Vector3::x(),
        q_stand: 0.0,
        lower: 0.0,
        upper: 0.0,
        effort: 0.0,
        velocity: 0.0,
    }
}

/// Height of the toe-roll joint above the sole.
const SOLE_BELOW_TOE_JOINT: f64 = 0.0315;

/// The left side, designed in the standing pose with the base frame at the origin: the leg
/// (links, joints and rods from the hip down), then the arm.
fn left_side() -> Side {
    let mut s = Side {
        links: Vec::new(),
        joints: Vec::new(),
        rods: Vec::new(),
    };
    let p_hp = left_hip(&mut s);
    let (p_kn, p_ta) = left_thigh_and_shin(&mut s, p_hp);
    let (a_tarsus, r_ta, heel_tip) = left_tarsus(&mut s, p_hp, p_ta);
    let p_toe = left_toe_motors(&mut s, p_ta, a_tarsus, r_ta);
    left_foot(&mut s, p_toe);
    // Achilles rod: from the heel tip up to the thigh, equal and parallel to the line from the
    // tarsus axis to the knee axis, so thigh, shin, rod and heel lever form a parallelogram:
    // the tarsus keeps the thigh's orientation and the coupling is exactly 1:1 over the whole
    // range (tarsus = -knee, as on Digit). The simulation can then replace the rod by a
    // rotation lock (`RodModel::Coupled`). (Anchoring it behind the hip gives 2.1:1 and
    // loads the knee twice as much; a parallel rod with equal moment arms but 0.50 m long is
    // 1:1 only near the standing pose, ~0.9:1 at ±0.3 rad of knee.)
    let thigh_end = heel_tip + (p_kn - p_ta);
    s.rods.insert(
        0,
        (
            "left_achilles_rod".into(),
            "left_hip_pitch".into(),
            thigh_end,
            "left_heel_spring".into(),
            heel_tip,
            0.18,
        ),
    );
    let (p_sp, r_up) = left_upper_arm(&mut s);
    left_forearm(&mut s, p_sp, r_up);
    s
}

/// Hip roll (x) and yaw (z) stacked below the pelvis; returns the hip-pitch joint position.
fn left_hip(s: &mut Side) -> Vector3<f64> {
    let (x, z) = (Vector3::x(), Vector3::z());
    let id = Rotation3::identity();
    let p_hr = Vector3::new(-0.001, 0.091, 0.0);
    s.links.push(link(
        "left_hip_roll",
        0.92,
        iso(p_hr, id),
        Some((Geom::Cyl(0.045, 0.08), at(-0.01, 0.0, -0.03))),
        vec![],
    ));
    s.joints.push(joint(
        "left_hip_roll",
        "base",
        x,
        0.31,
        deg(-60.0),
        deg(60.0),
        127.0,
        12.0,
    ));
    let p_hy = p_hr + Vector3::new(-0.020, 0.0, -0.064);
    s.links.push(link(
        "left_hip_yaw",
        0.82,
        iso(p_hy, id),
        Some((Geom::Cyl(0.045, 0.068), at(0.0, 0.0, -0.034))),
        vec![],
    ));
    s.joints.push(joint(
        "left_hip_yaw",
        "left_hip_roll",
        z,
        0.0,
        deg(-40.0),
        deg(40.0),
        79.0,
        12.0,
    ));
    p_hy + Vector3::new(0.0, 0.0, -0.068)
}

/// Hip pitch (the thigh), knee and shin (all about y); returns the knee and tarsus joint
/// positions.
fn left_thigh_and_shin(s: &mut Side, p_hp: Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let y = Vector3::y();
    // Digitigrade zig-zag (angles from straight down, + forward): thigh and knee link
    // forward, shin back, tarsus forward so that the toe lands under the hip.
    let (a_thigh, a_knee, a_shin) = (deg(45.0), deg(40.0), deg(-50.0));
    let thigh_box = Geom::Box([0.16, 0.09, 0.11]);
    s.links.push(link(
        "left_hip_pitch",
        6.24,
        iso(p_hp, seg_frame(a_thigh)),
        Some((thigh_box, at(0.06, 0.0, 0.0))),
        vec![(thigh_box, at(0.06, 0.0, 0.0))],
    ));
    s.joints.push(joint(
        "left_hip_pitch",
        "left_hip_yaw",
        y,
        0.2,
        deg(-60.0),
        deg(90.0),
        217.0,
        9.0,
    ));
    let p_kn = p_hp + 0.120 * down(a_thigh);
    s.links.push(link(
        "left_knee",
        1.23,
        iso(p_kn, seg_frame(a_knee)),
        Some((Geom::Cyl(0.03, 0.077), along_x(0.077))),
        vec![],
    ));
    s.joints.push(joint(
        "left_knee",
        "left_hip_pitch",
        y,
        0.19,
        deg(-80.0),
        deg(58.4),
        231.0,
        9.0,
    ));
    let p_sh = p_kn + 0.077 * down(a_knee);
    let shin_l = 0.435;
    s.links.push(link(
        "left_shin",
        0.90,
        iso(p_sh, seg_frame(a_shin)),
        Some((Geom::Cyl(0.025, shin_l), along_x(shin_l))),
        vec![(Geom::Cyl(0.025, 0.40), along_x(shin_l))],
    ));
    s.joints.push(joint(
        "left_shin",
        "left_knee",
        y,
        0.0,
        -0.35,
        0.35,
        0.0,
        20.0,
    ));
    (p_kn, p_sh + shin_l * down(a_shin))
}

/// Length of the tarsus, from its joint to the toe joints.
const TARSUS_LENGTH: f64 = 0.410;

/// The tarsus and the heel spring behind it; returns the tarsus angle, its frame and the
/// heel-spring tip (where the achilles rod pulls).
fn left_tarsus(
    s: &mut Side,
    p_hp: Vector3<f64>,
    p_ta: Vector3<f64>,
) -> (f64, Rotation3<f64>, Vector3<f64>) {
    let y = Vector3::y();
    // Tarsus angle that puts the toe joint straight below the hip-pitch joint.
    let a_tarsus = ((p_hp.x - p_ta.x) / TARSUS_LENGTH).asin();
    let r_ta = seg_frame(a_tarsus);
    s.links.push(link(
        "left_tarsus",
        1.32,
        iso(p_ta, r_ta),
        Some((Geom::Box([0.30, 0.05, 0.05]), at(0.15, 0.0, 0.0))),
        vec![(Geom::Box([0.38, 0.04, 0.04]), at(0.205, 0.0, 0.0))],
    ));
    s.joints.push(joint(
        "left_tarsus",
        "left_shin",
        y,
        0.0,
        deg(-50.3),
        deg(71.6),
        0.0,
        20.0,
    ));
    // Heel spring: a short lever behind the tarsus joint; the achilles rod pulls on its tip.
    let p_hs = p_ta + Vector3::new(-0.030, 0.0, 0.016);
    let heel_tip = p_hs + Vector3::new(-0.050, 0.0, 0.010);
    let tip_local = iso(p_hs, r_ta).inverse() * Point3::from(heel_tip);
    s.links.push(link(
        "left_heel_spring",
        0.23,
        iso(p_hs, r_ta),
        Some((
            Geom::Box([0.06, 0.02, 0.02]),
            at(tip_local.x / 2.0, 0.0, tip_local.z / 2.0),
        )),
        vec![],
    ));
    s.joints.push(joint(
        "left_heel_spring",
        "left_tarsus",
        y,
        0.0,
        deg(-6.0),
        deg(6.0),
        0.0,
        20.0,
    ));
    (a_tarsus, r_ta, heel_tip)
}

/// The two toe motors on the tarsus and their rods to the foot plate; returns the toe joint
/// position.
fn left_toe_motors(
    s: &mut Side,
    p_ta: Vector3<f64>,
    a_tarsus: f64,
    r_ta: Rotation3<f64>,
) -> Vector3<f64> {
    // Their cranks and the plate brackets form parallelograms with the tarsus, 0.04 m in
    // front of it and ±0.018 m either side of the plate centre.
    let t_dir = down(a_tarsus);
    let normal = Vector3::new(a_tarsus.cos(), 0.0, a_tarsus.sin());
    let lever = 0.04 * normal;
    let p_toe = p_ta + TARSUS_LENGTH * t_dir;
    for (name, along, side, mass, rod_mass) in [
        ("left_toe_a", 0.07, 0.018, 0.14, 0.09),
        ("left_toe_b", 0.12, -0.018, 0.14, 0.08),
    ] {
        let p = p_ta + along * t_dir;
        let crank = p + lever + Vector3::new(0.0, side, 0.0);
        let crank_local = iso(p, r_ta).inverse() * Point3::from(crank);
        s.links.push(link(
            name,
            mass,
            iso(p, r_ta),
            Some((
                Geom::Sphere(0.025),
                at(
                    crank_local.x / 2.0,
                    crank_local.y / 2.0,
                    crank_local.z / 2.0,
                ),
            )),
            vec![],
        ));
        s.joints.push(joint(
            name,
            "left_tarsus",
            Vector3::y(),
            0.0,
            deg(-46.0),
            deg(45.0),
            42.0,
            11.5,
        ));
        let plate = p_toe + lever + Vector3::new(0.0, side, 0.0);
        let rod = format!("{name}_rod");
        s.rods.push((
            rod,
            name.to_owned(),
            crank,
            "left_toe_roll".to_owned(),
            plate,
            rod_mass,
        ));
    }
    p_toe
}

/// Toe pitch (y), toe roll (x, the foot plate) and the sole frame `left_foot`.
fn left_foot(s: &mut Side, p_toe: Vector3<f64>) {
    let id = Rotation3::identity();
    s.links.push(link(
        "left_toe_pitch",
        0.04,
        iso(p_toe, id),
        Some((Geom::Sphere(0.015), at(0.0, 0.0, 0.0))),
        vec![],
    ));
    s.joints.push(joint(
        "left_toe_pitch",
        "left_tarsus",
        Vector3::y(),
        -0.126,
        deg(-44.0),
        deg(34.0),
        0.0,
        20.0,
    ));
    let plate = Geom::Box([0.235, 0.08, 0.023]);
    let plate_at = at(0.0, 0.0, -SOLE_BELOW_TOE_JOINT + 0.0115);
    s.links.push(link(
        "left_toe_roll",
        0.53,
        iso(p_toe, id),
        Some((plate, plate_at)),
        vec![(plate, plate_at)],
    ));
    s.joints.push(joint(
        "left_toe_roll",
        "left_toe_pitch",
        Vector3::x(),
        0.0,
        deg(-37.0),
        deg(33.0),
        0.0,
        20.0,
    ));
    s.links.push(link(
        "left_foot",
        0.0,
        iso(p_toe - SOLE_BELOW_TOE_JOINT * Vector3::z(), id),
        None,
        vec![],
    ));
    s.joints
        .push(fixed("left_foot_fixed", "left_toe_roll", "left_foot"));
}

/// Shoulder roll (x) and pitch (y); returns the shoulder-pitch joint position and the upper
/// arm's frame.
fn left_upper_arm(s: &mut Side) -> (Vector3<f64>, Rotation3<f64>) {
    let id = Rotation3::identity();
    let p_sr = Vector3::new(-0.001, 0.12, 0.40);
    s.links.push(link(
        "left_shoulder_roll",
        0.54,
        iso(p_sr, id),
        Some((
            Geom::Cyl(0.04, 0.064),
            iso(Vector3::new(0.0, 0.032, 0.0), rx(FRAC_PI_2)),
        )),
        vec![],
    ));
    s.joints.push(joint(
        "left_shoulder_roll",
        "base",
        Vector3::x(),
        -0.15,
        deg(-75.0),
        deg(75.0),
        127.0,
        12.0,
    ));
    let r_up = rx(0.10); // upper arm hangs slightly outwards
    let p_sp = p_sr + Vector3::new(0.0, 0.064, 0.0);
    s.links.push(link(
        "left_shoulder_pitch",
        1.44,
        iso(p_sp, r_up),
        Some((Geom::Cyl(0.045, 0.193), at(0.0, 0.0, -0.0965))),
        vec![(Geom::Cyl(0.04, 0.15), at(0.0, 0.0, -0.10))],
    ));
    s.joints.push(joint(
        "left_shoulder_pitch",
        "left_shoulder_roll",
        Vector3::y(),
        1.1,
        deg(-145.0),
        deg(145.0),
        127.0,
        12.0,
    ));
    (p_sp, r_up)
}

/// Shoulder yaw (along the upper arm), elbow (y) and the hand frame.
fn left_forearm(s: &mut Side, p_sp: Vector3<f64>, r_up: Rotation3<f64>) {
    let p_sy = p_sp + r_up * Vector3::new(0.0, 0.0, -0.193);
    s.links.push(link(
        "left_shoulder_yaw",
        1.07,
        iso(p_sy, r_up),
        Some((Geom::Cyl(0.04, 0.189), at(0.0, 0.0, -0.0945))),
        vec![(Geom::Cyl(0.04, 0.15), at(0.0, 0.0, -0.095))],
    ));
    s.joints.push(joint(
        "left_shoulder_yaw",
        "left_shoulder_pitch",
        Vector3::z(),
        0.0,
        deg(-100.0),
        deg(100.0),
        79.0,
        12.0,
    ));
    let r_fore = r_up * ry(deg(-50.0)); // forearm forward and down
    let p_el = p_sy + r_up * Vector3::new(0.0, 0.0, -0.189);
    s.links.push(link(
        "left_elbow",
        0.55,
        iso(p_el, r_fore),
        Some((Geom::Cyl(0.03, 0.30), at(0.0, 0.0, -0.15))),
        vec![(Geom::Cyl(0.03, 0.32), at(0.0, 0.0, -0.20))],
    ));
    s.joints.push(joint(
        "left_elbow",
        "left_shoulder_yaw",
        Vector3::y(),
        -0.145,
        deg(-77.5),
        deg(77.5),
        127.0,
        12.0,
    ));
    s.links.push(link(
        "left_hand",
        0.0,
        iso(p_el + r_fore * Vector3::new(0.0, 0.0, -0.377), r_fore),
        None,
        vec![],
    ));
    s.joints
        .push(fixed("left_hand_fixed", "left_elbow", "left_hand"));
}

fn mirror_side(s: &Side) -> Side {
    let rn = |n: &str| n.replacen("left_", "right_", 1);
    let links = s
        .links
        .iter()
        .map(|l| LinkSpec {
            name: rn(&l.name),
            mass: l.mass,
            mass_shape: l.mass_shape.map(|(g, i)| (g, mirror_iso(&i))),
            collisions: l
                .collisions
                .iter()
                .map(|(g, i)| (*g, mirror_iso(i)))
                .collect(),
            world: mirror_iso(&l.world),
        })
        .collect();
    let joints = s
        .joints
        .iter()
        .map(|j| JointSpec {
            name: rn(&j.name),
            parent: rn(&j.parent),
            child: rn(&j.child),
            axis: M * j.axis,
            q_stand: -j.q_stand,
            lower: -j.upper,
            upper: -j.lower,
            ..j.clone()
        })
        .collect();
    let rods = s
        .rods
        .iter()
        .map(|(n, a, pa, b, pb, m)| (rn(n), rn(a), M * pa, rn(b), M * pb, *m))
        .collect();
    Side {
        links,
        joints,
        rods,
    }
}

fn f(v: f64) -> String {
    let s = format!("{v:.6}");
    if s == "-0.000000" {
        "0.000000".into()
    } else {
        s
    }
}
fn v3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", f(v.x), f(v.y), f(v.z))
}
fn rpy(r: &UnitQuaternion<f64>) -> String {
    let (a, b, c) = r.euler_angles();
    format!("{} {} {}", f(a), f(b), f(c))
}
fn origin(i: &Isometry3<f64>) -> String {
    format!(
        "<origin xyz=\"{}\" rpy=\"{}\"/>",
        v3(&i.translation.vector),
        rpy(&i.rotation)
    )
}

/// What the generator writes: `digit.urdf`, `digit_loops.json`, and a summary line.
pub struct Generated {
    /// The URDF document.
    pub urdf: String,
    /// The closed loops and what URDF cannot express, as pretty JSON.
    pub loops_json: String,
    /// Mass, base height, torso centre of mass and tarsus angle, for the terminal.
    pub summary: String,
}

/// The two files' contents (`tests/generator.rs` checks them against the committed files).
pub fn generate() -> Generated {
    let left = left_side();
    let right = mirror_side(&left);
    let (mut links, joints, rods) = both_sides(&left, &right);
    let (mass, base_com_x) = add_base(&mut links, &rods);
    let world = |name: &str| {
        links
            .iter()
            .find(|l| l.name == name)
            .unwrap_or_else(|| panic!("{name}"))
            .world
    };
    let urdf = urdf_xml(&links, &joints, &world);
    let file = loop_file(&joints, &rods, &world);
    let h = -world("left_foot").translation.z;
    Generated {
        urdf,
        loops_json: serde_json::to_string_pretty(&file).unwrap() + "\n",
        summary: format!(
            "mass {mass:.3} kg, base height {h:.4} m, torso COM x {base_com_x:.4} m, tarsus angle {:.1} deg",
            a_tarsus_deg()
        ),
    }
}

fn main() {
    let g = generate();
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    std::fs::write(dir.join("digit.urdf"), g.urdf).unwrap();
    std::fs::write(dir.join("digit_loops.json"), g.loops_json).unwrap();
    println!("wrote digit.urdf and digit_loops.json: {}", g.summary);
}

/// Both sides' links, joints and rods in file order: left leg, right leg, left arm, right
/// arm (the motor order of Digit's API), fixed joints last.
fn both_sides(left: &Side, right: &Side) -> (Vec<LinkSpec>, Vec<JointSpec>, Vec<Rod>) {
    let mut links = Vec::new();
    let mut joints = Vec::new();
    let leg = |s: &Side| {
        s.links
            .iter()
            .position(|l| l.name.contains("shoulder"))
            .unwrap()
    };
    let (nl, nr) = (leg(left), leg(right));
    links.extend_from_slice(&left.links[..nl]);
    links.extend_from_slice(&right.links[..nr]);
    links.extend_from_slice(&left.links[nl..]);
    links.extend_from_slice(&right.links[nr..]);
    joints.extend_from_slice(&left.joints[..nl]);
    joints.extend_from_slice(&right.joints[..nr]);
    joints.extend_from_slice(&left.joints[nl..]);
    joints.extend_from_slice(&right.joints[nr..]);
    // Fixed frames last, so URDF order equals the model's movable-first numbering.
    joints.sort_by_key(|j| j.fixed);
    let rods: Vec<_> = left.rods.iter().chain(right.rods.iter()).cloned().collect();
    (links, joints, rods)
}

/// Puts the torso (`base`, 15.03 kg) first, its COM x set so the whole robot's COM is over
/// the feet; returns the total mass and that COM x.
fn add_base(links: &mut Vec<LinkSpec>, rods: &[Rod]) -> (f64, f64) {
    let base_mass = 15.03;
    let foot_x = links
        .iter()
        .find(|l| l.name == "left_foot")
        .unwrap()
        .world
        .translation
        .x;
    let mut moment = 0.0;
    let mut mass = base_mass;
    for l in links.iter() {
        if let Some((_, c)) = &l.mass_shape {
            moment += l.mass * (l.world * Point3::from(c.translation.vector)).x;
        }
        mass += l.mass;
    }
    for (_, _, pa, _, pb, m) in rods {
        moment += m * 0.5 * (pa.x + pb.x);
        mass += m;
    }
    let base_com_x = (mass * foot_x - moment) / base_mass;
    let torso_mass_shape = (Geom::Box([0.20, 0.26, 0.44]), at(base_com_x, 0.0, 0.15));
    let base = link(
        "base",
        base_mass,
        Isometry3::identity(),
        Some(torso_mass_shape),
        vec![(Geom::Box([0.24, 0.26, 0.44]), at(-0.02, 0.0, 0.22))],
    );
    links.insert(0, base);
    (mass, base_com_x)
}

/// The URDF document; `world` is a link's frame at the standing pose.
fn urdf_xml(
    links: &[LinkSpec],
    joints: &[JointSpec],
    world: &dyn Fn(&str) -> Isometry3<f64>,
) -> String {
    let mut x = String::new();
    writeln!(x, "<?xml version=\"1.0\"?>").unwrap();
    writeln!(
        x,
        "<!-- Digit v3 (approximate), written for Words into Action from Agility Robotics' published Digit figures, see urdf/README.md."
    )
    .unwrap();
    writeln!(x, "     Generated by urdf/examples/gen_digit.rs (cargo run, package robot_model, example gen_digit); edit the generator, not this file.").unwrap();
    writeln!(
        x,
        "     z up, x forward. Passive joints have effort 0. Closed loops (achilles and toe rods),"
    )
    .unwrap();
    writeln!(
        x,
        "     springs, armature, motor order and the standing pose are in digit_loops.json. -->"
    )
    .unwrap();
    writeln!(x, "<robot name=\"digit\">").unwrap();
    for l in links {
        link_xml(&mut x, l);
    }
    for j in joints {
        joint_xml(&mut x, j, &world(&j.parent), &world(&j.child));
    }
    writeln!(x, "</robot>").unwrap();
    x
}

fn link_xml(x: &mut String, l: &LinkSpec) {
    writeln!(x, "  <link name=\"{}\">", l.name).unwrap();
    if let Some((g, c)) = &l.mass_shape {
        let r = c.rotation.to_rotation_matrix();
        let i = r.matrix() * g.inertia(l.mass) * r.matrix().transpose();
        writeln!(x, "    <inertial>").unwrap();
        writeln!(
            x,
            "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
            v3(&c.translation.vector)
        )
        .unwrap();
        writeln!(x, "      <mass value=\"{}\"/>", f(l.mass)).unwrap();
        writeln!(
            x,
            "      <inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
            f(i[(0, 0)]),
            f(i[(0, 1)]),
            f(i[(0, 2)]),
            f(i[(1, 1)]),
            f(i[(1, 2)]),
            f(i[(2, 2)])
        )
        .unwrap();
        writeln!(x, "    </inertial>").unwrap();
    }
    for (g, c) in &l.collisions {
        writeln!(
            x,
            "    <collision>\n      {}\n      <geometry>{}</geometry>\n    </collision>",
            origin(c),
            g.xml()
        )
        .unwrap();
    }
    writeln!(x, "  </link>").unwrap();
}

/// One joint; `wp`, `wc` are its parent's and child's frames at the standing pose.
fn joint_xml(x: &mut String, j: &JointSpec, wp: &Isometry3<f64>, wc: &Isometry3<f64>) {
    let motion =
        UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(j.axis), -j.q_stand);
    let o = wp.inverse() * wc * Isometry3::from_parts(Translation3::identity(), motion);
    let kind = if j.fixed { "fixed" } else { "revolute" };
    writeln!(x, "  <joint name=\"{}\" type=\"{kind}\">", j.name).unwrap();
    writeln!(x, "    {}", origin(&o)).unwrap();
    writeln!(
        x,
        "    <parent link=\"{}\"/>\n    <child link=\"{}\"/>",
        j.parent, j.child
    )
    .unwrap();
    if !j.fixed {
        writeln!(x, "    <axis xyz=\"{}\"/>", v3(&j.axis)).unwrap();
        writeln!(
            x,
            "    <limit lower=\"{}\" upper=\"{}\" effort=\"{}\" velocity=\"{}\"/>",
            f(j.lower),
            f(j.upper),
            f(j.effort),
            f(j.velocity)
        )
        .unwrap();
        writeln!(x, "    <dynamics damping=\"1.0\" friction=\"0.0\"/>").unwrap();
    }
    writeln!(x, "  </joint>").unwrap();
}

const SIDES: [&str; 2] = ["left_", "right_"];

/// Left limb then right limb, each in `parts` order.
fn both(parts: &[&str]) -> Vec<String> {
    SIDES
        .iter()
        .flat_map(|s| parts.iter().map(move |p| format!("{s}{p}")))
        .collect()
}

/// The loop file, written through the crate's own schema type.
fn loop_file(
    joints: &[JointSpec],
    rods: &[Rod],
    world: &dyn Fn(&str) -> Isometry3<f64>,
) -> LoopFile {
    let mut motors = both(&["hip_roll", "hip_yaw", "hip_pitch", "knee", "toe_a", "toe_b"]);
    motors.extend(both(&[
        "shoulder_roll",
        "shoulder_pitch",
        "shoulder_yaw",
        "elbow",
    ]));
    let mut observed = motors.clone();
    observed.extend(both(&["tarsus"]));
    let standing = joints
        .iter()
        .filter(|j| !j.fixed)
        .map(|j| (j.name.clone(), round6(j.q_stand)))
        .collect();
    LoopFile {
        schema_version: robot_model::loops::LOOP_FILE_SCHEMA_VERSION,
        robot: "digit".into(),
        description: "Closed loops of digit.urdf (rods with a ball joint at each end: |p_a - p_b| = length, points in each body's frame, metres) and what URDF cannot express: motor order, observed joints, end effectors, loop-solved passive joints, springs (N m/rad), armature (kg m^2) and the standing pose (rad). Generated by examples/gen_digit.rs.".into(),
        loops: loop_specs(rods, world),
        motors: Some(motors),
        observed_joints: Some(observed),
        end_effectors: Some(["left_hand", "right_hand", "left_foot", "right_foot"].map(String::from).to_vec()),
        solved_joints: Some(both(&["tarsus", "toe_pitch", "toe_roll"])),
        springs: springs(),
        armature: armature(),
        standing_pose: standing,
    }
}

/// The rods with their ends in their bodies' frames and their standing-pose lengths.
fn loop_specs(rods: &[Rod], world: &dyn Fn(&str) -> Isometry3<f64>) -> Vec<LoopSpec> {
    let local = |body: &str, p: &Vector3<f64>| {
        let q = world(body).inverse() * Point3::from(*p);
        [round6(q.x), round6(q.y), round6(q.z)]
    };
    rods
        .iter()
        .map(|(n, a, pa, b, pb, m)| LoopSpec {
            name: n.clone(),
            body_a: a.clone(),
            point_a: local(a, pa),
            body_b: b.clone(),
            point_b: local(b, pb),
            length: round6((pa - pb).norm()),
            mass: *m,
            description: if n.contains("achilles") {
                "Achilles rod: thigh to the heel-spring tip, equal and parallel to the tarsus-knee line (a parallelogram with thigh, shin and heel lever); couples knee and tarsus exactly 1:1.".into()
            } else {
                "Toe rod: toe motor crank to the foot-plate bracket; the two toe rods set toe pitch and roll.".into()
            },
        })
        .collect()
}

/// Reflected rotor inertia of each motor, kg·m².
fn armature() -> BTreeMap<String, f64> {
    let mut armature = BTreeMap::new();
    for (p, a) in [
        ("hip_roll", 0.17),
        ("hip_yaw", 0.07),
        ("hip_pitch", 0.12),
        ("knee", 0.12),
        ("toe_a", 0.036),
        ("toe_b", 0.036),
        ("shoulder_roll", 0.17),
        ("shoulder_pitch", 0.17),
        ("shoulder_yaw", 0.07),
        ("elbow", 0.17),
    ] {
        for s in SIDES {
            armature.insert(format!("{s}{p}"), a);
        }
    }
    armature
}

/// The passive springs: shin and heel spring, N·m/rad.
fn springs() -> BTreeMap<String, SpringSpec> {
    let mut springs = BTreeMap::new();
    for (p, k) in [("shin", 6000.0), ("heel_spring", 4375.0)] {
        for s in SIDES {
            springs.insert(
                format!("{s}{p}"),
                SpringSpec {
                    stiffness: k,
                    rest: 0.0,
                },
            );
        }
    }
    springs
}

fn a_tarsus_deg() -> f64 {
    let s = left_side();
    let t = s
        .links
        .iter()
        .find(|l| l.name == "left_tarsus")
        .unwrap()
        .world;
    let d = t.rotation * Vector3::x();
    d.x.atan2(-d.z).to_degrees()
}

fn round6(v: f64) -> f64 {
    // Adding 0.0 turns −0.0 into 0.0 for tidier files.
    (v * 1e6).round() / 1e6 + 0.0
}
