//! The shipped Digit model: masses, standing pose, loops, Jacobians against finite
//! differences, the observation and its mirror symmetry.

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robot_model::{
    DIGIT_OBSERVATION_DIM, Geometry, KinematicState, ObservationLayout, RobotModel, observe,
};

fn digit() -> RobotModel {
    RobotModel::digit()
}

/// A deterministic, non-trivial pose: standing plus a spread of offsets on every joint,
/// root tilted and moved, with velocities.
fn busy_state(m: &RobotModel) -> KinematicState {
    let mut s = m.standing_state();
    for (i, q) in s.q.iter_mut().enumerate() {
        *q += 0.15 * ((i as f64) * 1.7).sin();
    }
    for (i, qd) in s.qd.iter_mut().enumerate() {
        *qd = 0.8 * ((i as f64) * 0.9).cos();
    }
    s.root_pose = Isometry3::from_parts(
        Translation3::new(0.3, -0.2, 0.95),
        UnitQuaternion::from_euler_angles(0.1, -0.15, 0.7),
    );
    s.root_linear_velocity = Vector3::new(0.4, -0.1, 0.05);
    s.root_angular_velocity = Vector3::new(0.2, 0.3, -0.5);
    s
}

/// Mirror a Digit state in the sagittal plane: with the model's convention (right axes are
/// the mirror images of the left ones), the mirror of a pose swaps sides and negates angles.
fn mirror(m: &RobotModel, s: &KinematicState) -> KinematicState {
    let mut out = s.clone();
    for j in &m.joints()[..m.dof()] {
        let other = if let Some(r) = j.name.strip_prefix("left_") {
            format!("right_{r}")
        } else if let Some(l) = j.name.strip_prefix("right_") {
            format!("left_{l}")
        } else {
            panic!("Digit joints are all sided: {}", j.name)
        };
        let k = m.joint_index(&other).unwrap();
        out.q[k] = -s.q[j.index];
        out.qd[k] = -s.qd[j.index];
    }
    out
}

#[test]
fn mass_and_joint_lists() {
    let m = digit();
    let mass = m.total_mass();
    assert!((mass - 48.0).abs() <= 1.0, "total mass {mass} kg");
    let rods: f64 = m.loops().iter().map(|l| l.mass).sum();
    assert!(
        (rods - 2.0 * (0.18 + 0.09 + 0.08)).abs() < 1e-9,
        "rod mass counted: {rods}"
    );
    assert_eq!(m.root().name, "base");
    assert_eq!(m.dof(), 30);
    let motors = m.joint_names(m.motors());
    let expect_leg = ["hip_roll", "hip_yaw", "hip_pitch", "knee", "toe_a", "toe_b"];
    let expect_arm = ["shoulder_roll", "shoulder_pitch", "shoulder_yaw", "elbow"];
    let mut expect = Vec::new();
    for parts in [&expect_leg[..], &expect_arm[..]] {
        for side in ["left", "right"] {
            expect.extend(parts.iter().map(|p| format!("{side}_{p}")));
        }
    }
    assert_eq!(motors, expect);
    assert_eq!(m.passive_joints().len(), 10);
    for &j in m.passive_joints() {
        assert_eq!(m.joint(j).effort, 0.0, "{} is passive", m.joint(j).name);
        assert!(!m.joint(j).is_motor);
    }
    for &j in m.motors() {
        let jt = m.joint(j);
        assert!(
            jt.effort > 0.0 && jt.velocity > 0.0 && jt.damping > 0.0 && jt.armature > 0.0,
            "{}",
            jt.name
        );
        assert!(jt.lower < jt.upper);
    }
    assert_eq!(
        m.joint_by_name("left_shin").unwrap().spring_stiffness,
        6000.0
    );
    assert_eq!(
        m.joint_by_name("right_heel_spring")
            .unwrap()
            .spring_stiffness,
        4375.0
    );
    assert_eq!(
        m.link_names(m.end_effectors()),
        ["left_hand", "right_hand", "left_foot", "right_foot"]
    );
    assert_eq!(m.observed_joints().len(), 22);
    assert_eq!(m.loops().len(), 6);
    // Torque limits from the facts.
    assert_eq!(m.joint_by_name("right_knee").unwrap().effort, 231.0);
    assert_eq!(m.joint_by_name("left_toe_b").unwrap().effort, 42.0);
    // The plain URDF alone: the effort rule finds the same 20 motors.
    let plain = RobotModel::from_urdf_str(robot_model::DIGIT_URDF).unwrap();
    assert_eq!(plain.motors().len(), 20);
    assert!(plain.loops().is_empty());
    assert_eq!(
        plain.end_effectors().len(),
        4,
        "frames found by name without the loop file"
    );
}

#[test]
fn standing_pose_is_flat_footed_under_the_hips() {
    let m = digit();
    let s = m.standing_state();
    let h = s.root_pose.translation.z;
    assert!((0.9..=1.0).contains(&h), "standing pelvis height {h}");
    let poses = m.forward_kinematics(&s);
    for side in ["left", "right"] {
        let foot = poses[m.link_index(&format!("{side}_foot")).unwrap()];
        let hip = poses[m.link_index(&format!("{side}_hip_roll")).unwrap()];
        assert!(
            foot.translation.z.abs() < 1e-6,
            "{side} foot frame at z {}",
            foot.translation.z
        );
        let up = foot.rotation * Vector3::z();
        assert!(
            up.z > 1.0_f64.to_radians().cos(),
            "{side} foot tilted: {up}"
        );
        let fwd = foot.rotation * Vector3::x();
        assert!(fwd.x > 0.999, "{side} foot points forward: {fwd}");
        assert!(
            (foot.translation.y - hip.translation.y).abs() < 0.03,
            "{side} foot under the hip (y)"
        );
        assert!(
            (foot.translation.x - hip.translation.x).abs() < 0.03,
            "{side} foot under the hip (x)"
        );
        // The toe plate's collision box: its lowest corner touches the ground (within 1 cm).
        let plate = m.link_by_name(&format!("{side}_toe_roll")).unwrap();
        let shape = &plate.collisions[0];
        let Geometry::Box { size } = shape.geometry else {
            panic!("plate is a box")
        };
        let mut lowest = f64::INFINITY;
        for cx in [-0.5, 0.5] {
            for cy in [-0.5, 0.5] {
                for cz in [-0.5, 0.5] {
                    let c = Point3::new(cx * size.x, cy * size.y, cz * size.z);
                    lowest = lowest.min((poses[plate.index] * shape.origin * c).z);
                }
            }
        }
        assert!(lowest.abs() < 0.01, "{side} plate bottom at {lowest}");
    }
    // Symmetric, and the centre of mass is over the feet.
    let l = poses[m.link_index("left_foot").unwrap()].translation.vector;
    let r = poses[m.link_index("right_foot").unwrap()]
        .translation
        .vector;
    assert!((l.y + r.y).abs() < 1e-9 && (l.x - r.x).abs() < 1e-9);
    let com = m.center_of_mass(&s);
    assert!(com.y.abs() < 1e-9, "COM y {}", com.y);
    assert!(
        (com.x - l.x).abs() < 0.02,
        "COM x {} over the feet at {}",
        com.x,
        l.x
    );
    // Every joint within its limits.
    for j in &m.joints()[..m.dof()] {
        let q = s.q[j.index];
        assert!(
            q >= j.lower && q <= j.upper,
            "{} = {q} outside [{}, {}]",
            j.name,
            j.lower,
            j.upper
        );
    }
    // The facts' standing angles (left; right negated).
    let q = |n: &str| s.position(&m, n).unwrap();
    assert_eq!(q("left_hip_roll"), 0.31);
    assert_eq!(q("right_hip_roll"), -0.31);
    assert_eq!(q("left_shoulder_pitch"), 1.1);
    assert!((q("left_toe_pitch") + 0.126).abs() < 1e-3);
    assert!(q("left_tarsus").abs() < 1e-3);
}

#[test]
fn loops_close_and_couple_the_right_joints() {
    let m = digit();
    let s = m.standing_state();
    let err = m.max_loop_error(&s);
    assert!(err < 1e-4, "standing loop error {err} m");
    // Disturb the loop-driven joints; closing brings them back.
    let mut d = s.clone();
    for &j in m.solved_joints() {
        d.q[j] += 0.05;
    }
    assert!(m.max_loop_error(&d) > 1e-3);
    let left = m.close_loops(&mut d).unwrap();
    assert!(left < 1e-6);
    for &j in m.solved_joints() {
        assert!(
            (d.q[j] - s.q[j]).abs() < 1e-6,
            "{} returns",
            m.joint(j).name
        );
    }
    let idx = |n: &str| m.joint_index(n).unwrap();
    // Bending the knee drives the tarsus (achilles rod).
    let mut k = s.clone();
    k.q[idx("left_knee")] += 0.2;
    m.close_loops(&mut k).unwrap();
    let dt = k.q[idx("left_tarsus")] - s.q[idx("left_tarsus")];
    assert!(dt.abs() > 0.05, "tarsus follows the knee: {dt}");
    // Exactly 1:1 and opposite over the range, as on Digit: thigh, shin, rod and heel lever
    // form a parallelogram, so the knee motor carries the tarsus load without a lever (and the
    // simulation can replace the rod by a rotation lock).
    for bend in [-0.5, -0.01, 0.01, 0.5] {
        let mut b = s.clone();
        b.q[idx("left_knee")] += bend;
        m.close_loops(&mut b).unwrap();
        let ratio = (b.q[idx("left_tarsus")] - s.q[idx("left_tarsus")]) / bend;
        assert!(
            // (The URDF and loop file store 6 decimals.)
            (ratio + 1.0).abs() < 1e-4,
            "tarsus per knee, knee moved by {bend} rad: {ratio}"
        );
    }
    assert!((k.q[idx("right_tarsus")] - s.q[idx("right_tarsus")]).abs() < 1e-9);
    // Both toe motors together pitch the toe; in opposition they roll it.
    let mut t = s.clone();
    t.q[idx("left_toe_a")] += 0.1;
    t.q[idx("left_toe_b")] += 0.1;
    m.close_loops(&mut t).unwrap();
    let pitch = t.q[idx("left_toe_pitch")] - s.q[idx("left_toe_pitch")];
    let roll = t.q[idx("left_toe_roll")] - s.q[idx("left_toe_roll")];
    assert!(
        pitch.abs() > 0.05 && roll.abs() < 0.01,
        "common mode: pitch {pitch}, roll {roll}"
    );
    let mut t = s.clone();
    t.q[idx("left_toe_a")] += 0.1;
    t.q[idx("left_toe_b")] -= 0.1;
    m.close_loops(&mut t).unwrap();
    let pitch = t.q[idx("left_toe_pitch")] - s.q[idx("left_toe_pitch")];
    let roll = t.q[idx("left_toe_roll")] - s.q[idx("left_toe_roll")];
    assert!(
        roll.abs() > 0.05 && pitch.abs() < 0.02,
        "differential: pitch {pitch}, roll {roll}"
    );
}

/// Orientation difference as a world-frame rotation vector.
fn rot_diff(a: &UnitQuaternion<f64>, b: &UnitQuaternion<f64>) -> Vector3<f64> {
    (a * b.inverse()).scaled_axis()
}

/// Applies generalised coordinate `k` (0–5 root, 6+ joints) perturbed by `eps`.
fn perturb(s: &KinematicState, k: usize, eps: f64) -> KinematicState {
    let mut p = s.clone();
    if k < 3 {
        p.root_pose.translation.vector[k] += eps;
    } else if k < 6 {
        let mut w = Vector3::zeros();
        w[k - 3] = eps;
        p.root_pose.rotation = UnitQuaternion::from_scaled_axis(w) * p.root_pose.rotation;
    } else {
        p.q[k - 6] += eps;
    }
    p
}

#[test]
fn frame_jacobians_match_finite_differences() {
    let m = digit();
    let s = busy_state(&m);
    let eps = 1e-6;
    let mut frames: Vec<usize> = m.end_effectors().to_vec();
    frames.push(m.link_index("left_tarsus").unwrap());
    frames.push(m.link_index("right_toe_a").unwrap());
    for &f in &frames {
        let j = m.frame_jacobian(&s, f);
        assert_eq!(j.shape(), (6, 36));
        for k in 0..6 + m.dof() {
            let plus = m.link_pose(&perturb(&s, k, eps), f);
            let minus = m.link_pose(&perturb(&s, k, -eps), f);
            let dp = (plus.translation.vector - minus.translation.vector) / (2.0 * eps);
            let dr = rot_diff(&plus.rotation, &minus.rotation) / (2.0 * eps);
            for r in 0..3 {
                assert!(
                    (j[(r, k)] - dp[r]).abs() < 1e-6,
                    "{} lin row {r} col {k}: {} vs {}",
                    m.link(f).name,
                    j[(r, k)],
                    dp[r]
                );
                assert!(
                    (j[(r + 3, k)] - dr[r]).abs() < 1e-6,
                    "{} ang row {r} col {k}: {} vs {}",
                    m.link(f).name,
                    j[(r + 3, k)],
                    dr[r]
                );
            }
        }
    }
    // The Jacobian times the generalised velocity is the frame velocity.
    let dt = 1e-6;
    let f = m.link_index("left_hand").unwrap();
    let mut later = s.clone();
    later.root_pose.translation.vector += dt * s.root_linear_velocity;
    later.root_pose.rotation =
        UnitQuaternion::from_scaled_axis(dt * s.root_angular_velocity) * s.root_pose.rotation;
    for i in 0..m.dof() {
        later.q[i] += dt * s.qd[i];
    }
    let (v, w) = m.frame_velocity(&s, f);
    let fd_v =
        (m.link_pose(&later, f).translation.vector - m.link_pose(&s, f).translation.vector) / dt;
    let fd_w = rot_diff(
        &m.link_pose(&later, f).rotation,
        &m.link_pose(&s, f).rotation,
    ) / dt;
    assert!((v - fd_v).norm() < 1e-4, "{v} vs {fd_v}");
    assert!((w - fd_w).norm() < 1e-4, "{w} vs {fd_w}");
}

#[test]
fn loop_and_com_jacobians_match_finite_differences() {
    let m = digit();
    let s = busy_state(&m);
    let eps = 1e-6;
    let jl = m.loop_jacobian(&s);
    let jc = m.com_jacobian(&s);
    assert_eq!(jl.shape(), (6, 30));
    for k in 0..6 + m.dof() {
        let rp = m.loop_residuals(&perturb(&s, k, eps));
        let rm = m.loop_residuals(&perturb(&s, k, -eps));
        for (i, (a, b)) in rp.iter().zip(&rm).enumerate() {
            let fd = (a - b) / (2.0 * eps);
            let an = if k < 6 { 0.0 } else { jl[(i, k - 6)] };
            assert!((fd - an).abs() < 1e-6, "loop {i} col {k}: {an} vs {fd}");
        }
        let cp = m.center_of_mass(&perturb(&s, k, eps));
        let cm = m.center_of_mass(&perturb(&s, k, -eps));
        let fd = (cp - cm) / (2.0 * eps);
        for r in 0..3 {
            assert!((jc[(r, k)] - fd[r]).abs() < 1e-6, "com row {r} col {k}");
        }
    }
    // The loops really depend on the knee and toe motors.
    let knee = m.joint_index("left_knee").unwrap();
    assert!(jl.column(knee).amax() > 1e-3);
}

#[test]
fn observation_dimension_layout_and_invariance() {
    let m = digit();
    let s = busy_state(&m);
    let o = observe(&m, &s);
    assert_eq!(o.len(), DIGIT_OBSERVATION_DIM);
    let layout = ObservationLayout::new(&m);
    assert_eq!(layout.dim(), 69);
    assert_eq!(layout.end_effector_positions, 57..69);
    assert_eq!(
        layout.names[layout.joint_positions.start + 21],
        "q_right_tarsus"
    );
    assert_eq!(layout.names[57], "ee_left_hand_x");
    assert!(o.iter().all(|v| v.is_finite()));
    assert_eq!(o[0], 0.95);
    // Same pose elsewhere on the floor, facing elsewhere: same observation but height.
    let mut moved = s.clone();
    let turn = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), 2.0);
    moved.root_pose = Isometry3::from_parts(
        Translation3::new(-3.0, 5.0, 0.95),
        turn * s.root_pose.rotation,
    );
    moved.root_linear_velocity = turn * s.root_linear_velocity;
    moved.root_angular_velocity = turn * s.root_angular_velocity;
    let o2 = observe(&m, &moved);
    for (i, (a, b)) in o.iter().zip(&o2).enumerate() {
        assert!(
            (a - b).abs() < 1e-9,
            "slot {} ({}) changed: {a} vs {b}",
            i,
            layout.names[i]
        );
    }
    // The standing robot is upright: tangent (1, 0, 0), normal (0, 0, 1).
    let st = observe(&m, &m.standing_state());
    assert!((st[1] - 1.0).abs() < 1e-12 && (st[6] - 1.0).abs() < 1e-12);
}

#[test]
fn mirrored_pose_mirrors_the_end_effectors() {
    let m = digit();
    let mut s = busy_state(&m);
    s.root_pose = Isometry3::translation(0.0, 0.0, 0.95);
    s.root_linear_velocity = Vector3::zeros();
    s.root_angular_velocity = Vector3::zeros();
    let t = mirror(&m, &s);
    let layout = ObservationLayout::new(&m);
    let (o, om) = (observe(&m, &s), observe(&m, &t));
    let ee = |o: &[f64], k: usize| Vector3::from_column_slice(&o[57 + 3 * k..60 + 3 * k]);
    // left hand ↔ right hand, left foot ↔ right foot, with y negated.
    for (a, b) in [(0, 1), (1, 0), (2, 3), (3, 2)] {
        let p = ee(&o, a);
        let q = ee(&om, b);
        assert!(
            (p - Vector3::new(q.x, -q.y, q.z)).norm() < 1e-9,
            "{} vs mirrored {}",
            layout.names[57 + 3 * a],
            layout.names[57 + 3 * b]
        );
    }
    // The asymmetric pose really is asymmetric, so the check above can fail.
    assert!((ee(&o, 0).y + ee(&o, 1).y).abs() > 1e-3);
    // The standing pose is its own mirror.
    let st = m.standing_state();
    let stm = mirror(&m, &st);
    assert!(st.q.iter().zip(&stm.q).all(|(a, b)| (a - b).abs() < 1e-9));
    assert!(
        (m.max_loop_error(&t) - m.max_loop_error(&s)).abs() < 1e-9,
        "loops mirror too"
    );
}

#[test]
fn mirror_state_reflects_every_link() {
    let m = digit();
    let map = m.mirror_map().expect("Digit is left-right symmetric");
    assert!(
        map.iter().all(|&(_, sign)| sign == -1.0),
        "every mirrored Digit angle is negated"
    );
    let s = busy_state(&m);
    let t = m.mirror_state(&s).unwrap();
    // Agrees with the hand-written convention used above.
    let h = mirror(&m, &s);
    assert_eq!(t.q, h.q);
    let partner = m.mirror_links().unwrap();
    let (ps, pt) = (m.forward_kinematics(&s), m.forward_kinematics(&t));
    for l in m.links() {
        let a = ps[l.index].translation.vector;
        let b = pt[partner[l.index]].translation.vector;
        assert!(
            (robot_model::mirror::mirror_vector(&a) - b).norm() < 1e-9,
            "{}",
            l.name
        );
    }
    // Velocities: the mirrored hand velocity is the mirror of the partner's.
    let (lh, rh) = (
        m.link_index("left_hand").unwrap(),
        m.link_index("right_hand").unwrap(),
    );
    let (v, w) = m.frame_velocity(&s, lh);
    let (vm, wm) = m.frame_velocity(&t, rh);
    assert!((robot_model::mirror::mirror_vector(&v) - vm).norm() < 1e-9);
    assert!((robot_model::mirror::mirror_vector(&w) + wm).norm() < 1e-9);
    // A plain asymmetric URDF has no mirror.
    let one_arm = r#"<robot name="a"><link name="base"/><link name="left_arm"/>
        <joint name="left_shoulder" type="revolute"><parent link="base"/><child link="left_arm"/>
        <axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/></joint></robot>"#;
    assert!(
        RobotModel::from_urdf_str(one_arm)
            .unwrap()
            .mirror_map()
            .is_none()
    );
}

#[test]
fn joint_transforms_compose_to_the_link_poses_one_per_non_root_link() {
    let m = digit();
    let mut s = m.standing_state();
    // A pose away from standing, so every joint's motion counts.
    for (i, q) in s.q.iter_mut().enumerate() {
        *q += 0.01 * (i as f64 + 1.0);
    }
    let poses = m.forward_kinematics(&s);
    let tf = m.joint_transforms(&s);
    assert_eq!(tf.len(), m.links().len() - 1);
    let mut composed = vec![s.root_pose; m.links().len()];
    for &(parent, child, t) in &tf {
        assert!(parent < child, "parents first");
        composed[child] = composed[parent] * t;
    }
    for (i, (a, b)) in composed.iter().zip(&poses).enumerate() {
        assert!(
            (a.to_homogeneous() - b.to_homogeneous()).abs().max() < 1e-12,
            "link {} differs",
            m.link(i).name
        );
    }
}

#[test]
fn stick_figure_joins_each_link_to_its_parent_and_draws_each_rod_at_its_length() {
    let m = digit();
    let s = m.standing_state();
    let poses = m.forward_kinematics(&s);
    let fig = m.stick_figure(&poses);
    assert_eq!(fig.links.len(), m.links().len() - 1);
    assert_eq!(fig.rods.len(), m.loops().len());
    // Standing: the feet on the ground, the highest point well above the pelvis.
    let top = fig
        .links
        .iter()
        .flatten()
        .map(|p| p.z)
        .fold(f64::MIN, f64::max);
    assert!(top > s.root_pose.translation.z + 0.3, "top {top}");
    // Closed loops: each rod spans its length.
    for (rod, l) in fig.rods.iter().zip(m.loops()) {
        let len = (rod[1] - rod[0]).norm();
        assert!(
            (len - l.length).abs() < 1e-3,
            "{}: {len} vs {}",
            l.name,
            l.length
        );
    }
}

#[test]
fn largest_overshoot_names_the_joint_farthest_past_its_limits() {
    let m = digit();
    let mut q = m.standing_state().q.clone();
    assert_eq!(
        m.largest_overshoot(&q).1,
        0.0,
        "the standing pose is within range"
    );
    let k = m.joint_index("right_shoulder_roll").unwrap();
    let j = m.joint(k);
    q[k] = j.lower - 0.23;
    let (worst, by) = m.largest_overshoot(&q);
    assert_eq!(worst, k);
    assert!((by - 0.23).abs() < 1e-12, "overshoot {by}");
    assert!(by > robot_model::JOINT_RANGE_TOLERANCE);
    assert_eq!(j.overshoot(j.upper), 0.0);
    assert!((j.overshoot(j.upper + 0.05) - 0.05).abs() < 1e-12);
}
