//! A hand-written two-link arm with a fixed tool frame and a passive slider: poses, Jacobians
//! and masses checked against hand computation, and the error paths.

use std::f64::consts::FRAC_PI_2;

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};
use robot_model::{JointKind, ModelError, RobotModel, observe};

const ARM: &str = r#"<?xml version="1.0"?>
<robot name="arm">
  <link name="base">
    <inertial><origin xyz="0 0 0.05"/><mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="upper">
    <inertial><origin xyz="0.25 0 0"/><mass value="2.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.04" iyz="0" izz="0.04"/></inertial>
    <collision><origin xyz="0.25 0 0" rpy="0 1.5707963 0"/>
      <geometry><cylinder radius="0.03" length="0.5"/></geometry></collision>
  </link>
  <link name="lower">
    <inertial><origin xyz="0.2 0 0"/><mass value="1.0"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>
  </link>
  <link name="tool"/>
  <link name="slider">
    <inertial><mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/></inertial>
  </link>
  <joint name="tool_fixed" type="fixed">
    <origin xyz="0.4 0 0" rpy="1.5707963267948966 0 0"/>
    <parent link="lower"/><child link="tool"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <origin xyz="0 0 0.1"/>
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="3"/>
    <dynamics damping="0.5"/>
  </joint>
  <joint name="elbow" type="revolute">
    <origin xyz="0.5 0 0"/>
    <parent link="upper"/><child link="lower"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="5" velocity="3"/>
  </joint>
  <joint name="slide" type="prismatic">
    <origin xyz="0 0 -0.2"/>
    <parent link="base"/><child link="slider"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.1" upper="0.1" effort="0" velocity="1"/>
  </joint>
</robot>
"#;

fn arm() -> RobotModel {
    RobotModel::from_urdf_str(ARM).expect("the test arm parses")
}

fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol
}

#[test]
fn structure_and_roles_without_a_loop_file() {
    let m = arm();
    assert_eq!(m.dof(), 3);
    assert_eq!(m.root().name, "base");
    // Movable joints first, in URDF order; the fixed one last.
    let names: Vec<&str> = m.joints().iter().map(|j| j.name.as_str()).collect();
    assert_eq!(names, ["shoulder", "elbow", "slide", "tool_fixed"]);
    assert_eq!(m.joint(2).kind, JointKind::Prismatic);
    assert_eq!(m.joint(3).kind, JointKind::Fixed);
    assert_eq!(m.joint(0).damping, 0.5);
    assert_eq!(m.joint(0).effort, 10.0);
    // Rule without a loop file: motors are movable joints with effort > 0.
    assert_eq!(m.joint_names(m.motors()), ["shoulder", "elbow"]);
    assert_eq!(m.joint_names(m.passive_joints()), ["slide"]);
    assert!(m.loops().is_empty());
    assert!(m.end_effectors().is_empty());
    assert!(close(m.total_mass(), 4.5, 1e-12));
    // Parents before children.
    for l in m.links() {
        if let Some(j) = l.parent_joint {
            assert!(m.joint(j).parent_link < l.index);
        }
    }
    assert_eq!(m.link_by_name("upper").unwrap().collisions.len(), 1);
}

#[test]
fn hand_computed_poses() {
    let m = arm();
    let tool = m.link_index("tool").unwrap();
    let lower = m.link_index("lower").unwrap();
    let mut s = m.zero_state();
    // Straight arm along x: tool at (0.9, 0, 0.1), rolled 90° about x.
    let p = m.link_pose(&s, tool);
    assert!((p.translation.vector - Vector3::new(0.9, 0.0, 0.1)).norm() < 1e-12);
    let tool_y = p.rotation * Vector3::y();
    assert!(
        (tool_y - Vector3::z()).norm() < 1e-9,
        "rpy roll of the fixed joint applied: {tool_y}"
    );

    // Shoulder +90°, elbow −90°: elbow at (0, 0.5), tool at (0.4, 0.5).
    s.set_position(&m, "shoulder", FRAC_PI_2).unwrap();
    s.set_position(&m, "elbow", -FRAC_PI_2).unwrap();
    let p = m.link_pose(&s, tool);
    assert!(
        (p.translation.vector - Vector3::new(0.4, 0.5, 0.1)).norm() < 1e-12,
        "{p}"
    );
    let pl = m.link_pose(&s, lower);
    assert!((pl.translation.vector - Vector3::new(0.0, 0.5, 0.1)).norm() < 1e-12);

    // Moving the root: translate (1, 2, 3) and yaw 180°: tool at (1 − 0.4, 2 − 0.5, 3.1).
    s.root_pose = Isometry3::from_parts(
        Translation3::new(1.0, 2.0, 3.0),
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI),
    );
    let p = m.link_pose(&s, tool);
    assert!(
        (p.translation.vector - Vector3::new(0.6, 1.5, 3.1)).norm() < 1e-12,
        "{p}"
    );

    // Prismatic joint: slides the slider along x.
    let mut s = m.zero_state();
    s.set_position(&m, "slide", 0.07).unwrap();
    let p = m.link_pose(&s, m.link_index("slider").unwrap());
    assert!((p.translation.vector - Vector3::new(0.07, 0.0, -0.2)).norm() < 1e-12);
}

#[test]
fn hand_computed_jacobian_and_com() {
    let m = arm();
    let tool = m.link_index("tool").unwrap();
    let s = m.zero_state();
    let j = m.frame_jacobian(&s, tool);
    assert_eq!(j.shape(), (6, 9));
    // d tool / d shoulder = z × (0.9, 0, 0) = (0, 0.9, 0); elbow: (0, 0.4, 0).
    assert!(close(j[(1, 6)], 0.9, 1e-12) && close(j[(0, 6)], 0.0, 1e-12));
    assert!(close(j[(1, 7)], 0.4, 1e-12));
    assert!(close(j[(5, 6)], 1.0, 1e-12) && close(j[(5, 7)], 1.0, 1e-12));
    // The slider is not on the tool's path.
    assert!(j.column(8).norm() == 0.0);
    // Root angular velocity about z moves the tool by ω × (0.9, 0, 0.1).
    assert!(close(j[(1, 5)], 0.9, 1e-12) && close(j[(0, 4)], 0.1, 1e-12));

    // COM: base (0,0,0.05)·1, upper (0.25,0,0.1)·2, lower (0.7,0,0.1)·1, slider (0,0,−0.2)·0.5.
    let c = m.center_of_mass(&s);
    let expect: Vector3<f64> = (Vector3::new(0.0, 0.0, 0.05)
        + 2.0 * Vector3::new(0.25, 0.0, 0.1)
        + Vector3::new(0.7, 0.0, 0.1)
        + 0.5 * Vector3::new(0.0, 0.0, -0.2))
        / 4.5;
    assert!((c.coords - expect).norm() < 1e-12, "{c} vs {expect}");
    let cj = m.com_jacobian(&s);
    // d com / d shoulder (y) = (2·0.25 + 1·0.7) / 4.5.
    assert!(close(cj[(1, 6)], 1.2 / 4.5, 1e-12));
    let _ = Point3::<f64>::origin();
}

#[test]
fn observation_of_a_plain_urdf() {
    let m = arm();
    let s = m.zero_state();
    // 13 root numbers, 2 motors × (q, qd), no end effectors.
    assert_eq!(observe(&m, &s).len(), 17);
    let m = m.with_end_effectors(&["tool"]).unwrap();
    let o = observe(&m, &s);
    assert_eq!(o.len(), 20);
    assert!(close(o[17], 0.9, 1e-12) && close(o[19], 0.1, 1e-12));
}

/// Under a tilted gravity the robot senses its tilt against gravity, as an IMU does: an
/// upright root under gravity turned 3° about x observes its normal turned −3° about x,
/// and the same state tilted with gravity observes level; nominal gravity changes nothing.
#[test]
fn the_observation_is_level_with_the_gravity_the_robot_feels() {
    use robot_model::observation::{gravity_level, observe_from_poses};
    let m = arm().with_end_effectors(&["tool"]).unwrap();
    let mut s = m.zero_state();
    s.root_linear_velocity = Vector3::new(0.3, 0.0, 0.0);
    let tilt = 3f64.to_radians();
    let turn = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), tilt);
    let level = gravity_level(&(turn * Vector3::new(0.0, 0.0, -9.81)));
    let sensed = |s: &robot_model::KinematicState, level: &UnitQuaternion<f64>| {
        let mut o = vec![0.0; observe(&m, s).len()];
        observe_from_poses(&m, s, &m.forward_kinematics(s), level, &mut o);
        o
    };
    let o = sensed(&s, &level);
    assert!(close(o[5], tilt.sin(), 1e-12) && close(o[6], tilt.cos(), 1e-12));
    assert!(
        close(o[0], s.root_pose.translation.z, 1e-15),
        "the height stays above the ground"
    );
    s.root_pose.rotation = turn;
    let o = sensed(&s, &level);
    assert!(close(o[4], 0.0, 1e-12) && close(o[5], 0.0, 1e-12));
    let nominal = gravity_level(&Vector3::new(0.0, 0.0, -9.81));
    assert_eq!(nominal, UnitQuaternion::identity());
    assert_eq!(sensed(&s, &nominal), observe(&m, &s));
}

#[test]
fn errors_name_the_problem() {
    let m = arm();
    match m.joint_index("wrist") {
        Err(ModelError::UnknownJoint(n)) => assert_eq!(n, "wrist"),
        other => panic!("expected UnknownJoint, got {other:?}"),
    }
    let mut s = m.zero_state();
    let e = s.set_position(&m, "wrist", 0.0).unwrap_err();
    assert_eq!(e.to_string(), "unknown joint `wrist`");
    assert!(matches!(
        m.link_index("hand"),
        Err(ModelError::UnknownLink(_))
    ));
    assert!(matches!(
        m.clone().with_end_effectors(&["hand"]),
        Err(ModelError::UnknownLink(_))
    ));

    assert!(matches!(
        RobotModel::from_urdf_str("<robot name=\"x\"><link"),
        Err(ModelError::MalformedUrdf(_))
    ));
    let two_roots = r#"<robot name="x"><link name="a"/><link name="b"/></robot>"#;
    let e = RobotModel::from_urdf_str(two_roots).unwrap_err();
    assert!(e.to_string().contains("one root link"), "{e}");
    let bad_parent = r#"<robot name="x"><link name="a"/><link name="b"/>
        <joint name="j" type="fixed"><parent link="a"/><child link="c"/></joint></robot>"#;
    let e = RobotModel::from_urdf_str(bad_parent).unwrap_err();
    assert!(e.to_string().contains("unknown link `c`"), "{e}");
    assert!(matches!(
        RobotModel::from_urdf_file("/nonexistent/robot.urdf"),
        Err(ModelError::Io { .. })
    ));

    // Loop files: wrong version, unknown link, unknown field, bad length.
    let e = arm()
        .with_loops_str(r#"{"schema_version": 2}"#)
        .unwrap_err();
    assert!(
        matches!(e, ModelError::BadLoopFile(_)) && e.to_string().contains("schema_version 2"),
        "{e}"
    );
    let rod = |body: &str, len: f64| {
        format!(
            r#"{{"schema_version": 1, "loops": [{{"name": "r", "body_a": "{body}", "point_a": [0,0,0],
               "body_b": "base", "point_b": [0,0,0], "length": {len}, "mass": 0.1}}]}}"#
        )
    };
    let e = arm().with_loops_str(&rod("nope", 0.5)).unwrap_err();
    assert!(e.to_string().contains("unknown link `nope`"), "{e}");
    let e = arm().with_loops_str(&rod("lower", -1.0)).unwrap_err();
    assert!(e.to_string().contains("length"), "{e}");
    let e = arm()
        .with_loops_str(r#"{"schema_version": 1, "lops": []}"#)
        .unwrap_err();
    assert!(e.to_string().contains("lops"), "{e}");
    let e = arm()
        .with_loops_str(r#"{"schema_version": 1, "motors": ["tool_fixed"]}"#)
        .unwrap_err();
    assert!(e.to_string().contains("fixed joint"), "{e}");
}

#[test]
fn a_loop_on_the_small_arm_closes() {
    // A rod from the base to the tool; the elbow is declared solved and must follow.
    let file = r#"{"schema_version": 1,
        "loops": [{"name": "rod", "body_a": "base", "point_a": [0, 0, 0.1],
                   "body_b": "tool", "point_b": [0, 0, 0], "length": 0.7, "mass": 0.2}],
        "solved_joints": ["elbow"]}"#;
    let m = arm().with_loops_str(file).unwrap();
    assert!(close(m.total_mass(), 4.7, 1e-12));
    let mut s = m.zero_state();
    s.set_position(&m, "shoulder", 0.3).unwrap();
    s.set_position(&m, "elbow", 1.0).unwrap();
    let err = m.close_loops(&mut s).unwrap();
    assert!(err < 1e-9);
    // Law of cosines: 0.7² = 0.5² + 0.4² + 2·0.5·0.4·cos(elbow).
    let cos_e: f64 = (0.49 - 0.25 - 0.16) / 0.4;
    assert!(close(s.position(&m, "elbow").unwrap(), cos_e.acos(), 1e-8));
    assert!(
        close(s.position(&m, "shoulder").unwrap(), 0.3, 0.0),
        "unsolved joints stay"
    );
}
