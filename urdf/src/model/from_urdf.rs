//! Building the kinematic tree from a parsed URDF: links renumbered parents first, joints
//! movable first, default joint roles.

use std::collections::HashMap;

use nalgebra::{Isometry3, Matrix3, Translation3, Unit, UnitQuaternion, Vector3};

use super::{CollisionShape, DEFAULT_END_EFFECTORS, Geometry, Joint, JointKind, Link, RobotModel};
use crate::error::ModelError;

fn iso_from_pose(pose: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = pose.xyz.0;
    let [r, p, yaw] = pose.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, p, yaw),
    )
}

fn geometry_from_urdf(g: &urdf_rs::Geometry) -> Geometry {
    match g {
        urdf_rs::Geometry::Box { size } => Geometry::Box {
            size: Vector3::from(size.0),
        },
        urdf_rs::Geometry::Cylinder { radius, length } => Geometry::Cylinder {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Capsule { radius, length } => Geometry::Capsule {
            radius: *radius,
            length: *length,
        },
        urdf_rs::Geometry::Sphere { radius } => Geometry::Sphere { radius: *radius },
        urdf_rs::Geometry::Mesh { filename, scale } => Geometry::Mesh {
            filename: filename.clone(),
            scale: scale.map_or(Vector3::repeat(1.0), |s| Vector3::from(s.0)),
        },
    }
}

/// The URDF's link tree, in URDF indices.
struct UrdfTree<'r> {
    /// URDF link index by name.
    link_by_name: HashMap<&'r str, usize>,
    /// URDF joint indices whose parent is each URDF link.
    children: Vec<Vec<usize>>,
    /// URDF link indices breadth first from the root, so that parents precede children.
    link_order: Vec<usize>,
}

/// URDF link index by name; fails on a name defined twice.
fn link_names(robot: &urdf_rs::Robot) -> Result<HashMap<&str, usize>, ModelError> {
    let mut urdf_link_by_name = HashMap::new();
    for (i, l) in robot.links.iter().enumerate() {
        if urdf_link_by_name.insert(l.name.as_str(), i).is_some() {
            return Err(ModelError::MalformedUrdf(format!(
                "link `{}` is defined twice",
                l.name
            )));
        }
    }
    Ok(urdf_link_by_name)
}

/// Children of each URDF link and the one root; fails on duplicate joints, unknown links, a
/// link with two parents or other than one root.
fn children_and_root(
    robot: &urdf_rs::Robot,
    urdf_link_by_name: &HashMap<&str, usize>,
) -> Result<(Vec<Vec<usize>>, usize), ModelError> {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); robot.links.len()];
    let mut has_parent = vec![false; robot.links.len()];
    let mut seen_joint = HashMap::new();
    for (j, joint) in robot.joints.iter().enumerate() {
        if seen_joint.insert(joint.name.as_str(), j).is_some() {
            return Err(ModelError::MalformedUrdf(format!(
                "joint `{}` is defined twice",
                joint.name
            )));
        }
        let lookup = |name: &str| {
            urdf_link_by_name.get(name).copied().ok_or_else(|| {
                ModelError::MalformedUrdf(format!(
                    "joint `{}` names unknown link `{name}`",
                    joint.name
                ))
            })
        };
        let p = lookup(&joint.parent.link)?;
        let c = lookup(&joint.child.link)?;
        if has_parent[c] {
            return Err(ModelError::MalformedUrdf(format!(
                "link `{}` is the child of more than one joint",
                joint.child.link
            )));
        }
        has_parent[c] = true;
        children[p].push(j);
    }
    let roots: Vec<usize> = (0..robot.links.len()).filter(|&i| !has_parent[i]).collect();
    if roots.len() != 1 {
        let names: Vec<&str> = roots
            .iter()
            .map(|&i| robot.links[i].name.as_str())
            .collect();
        return Err(ModelError::MalformedUrdf(format!(
            "expected exactly one root link, found {}: {names:?}",
            roots.len()
        )));
    }
    Ok((children, roots[0]))
}

/// Reads the link tree; fails unless the links form one tree.
fn urdf_tree(robot: &urdf_rs::Robot) -> Result<UrdfTree<'_>, ModelError> {
    let link_by_name = link_names(robot)?;
    let (children, root) = children_and_root(robot, &link_by_name)?;
    let mut link_order = vec![root];
    let mut k = 0;
    while k < link_order.len() {
        let l = link_order[k];
        for &j in &children[l] {
            link_order.push(link_by_name[robot.joints[j].child.link.as_str()]);
        }
        k += 1;
    }
    if link_order.len() != robot.links.len() {
        return Err(ModelError::MalformedUrdf(
            "the links do not form one tree (a cycle?)".into(),
        ));
    }
    Ok(UrdfTree {
        link_by_name,
        children,
        link_order,
    })
}

fn joint_kind(j: &urdf_rs::Joint) -> Result<JointKind, ModelError> {
    match j.joint_type {
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => Ok(JointKind::Revolute),
        urdf_rs::JointType::Prismatic => Ok(JointKind::Prismatic),
        urdf_rs::JointType::Fixed => Ok(JointKind::Fixed),
        ref other => Err(ModelError::MalformedUrdf(format!(
            "joint `{}` has unsupported type {other:?} (only the root may float)",
            j.name
        ))),
    }
}

/// URDF joint indices, movable first (URDF order), then fixed, so state slots equal joint
/// indices.
fn joint_order(robot: &urdf_rs::Robot) -> Result<Vec<usize>, ModelError> {
    let mut joint_order: Vec<usize> = Vec::with_capacity(robot.joints.len());
    for fixed_pass in [false, true] {
        for (j, joint) in robot.joints.iter().enumerate() {
            if (joint_kind(joint)? == JointKind::Fixed) == fixed_pass {
                joint_order.push(j);
            }
        }
    }
    Ok(joint_order)
}

/// One joint as the model holds it, at `index`, between links numbered by `link_index`.
fn joint_from_urdf(
    j: &urdf_rs::Joint,
    index: usize,
    link_index: impl Fn(&str) -> usize,
) -> Result<Joint, ModelError> {
    let kind = joint_kind(j)?;
    let axis_v = Vector3::from(j.axis.xyz.0);
    let axis = if kind == JointKind::Fixed {
        Unit::new_normalize(if axis_v.norm() > 0.0 {
            axis_v
        } else {
            Vector3::x()
        })
    } else {
        Unit::try_new(axis_v, 1e-9).ok_or_else(|| {
            ModelError::MalformedUrdf(format!("joint `{}` has a zero axis", j.name))
        })?
    };
    let (lower, upper) = match j.joint_type {
        urdf_rs::JointType::Continuous => (f64::NEG_INFINITY, f64::INFINITY),
        urdf_rs::JointType::Fixed => (0.0, 0.0),
        _ => (j.limit.lower, j.limit.upper),
    };
    let (damping, friction) = j
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.damping, d.friction));
    Ok(Joint {
        name: j.name.clone(),
        index,
        kind,
        axis,
        origin: iso_from_pose(&j.origin),
        lower,
        upper,
        effort: j.limit.effort,
        velocity: j.limit.velocity,
        damping,
        friction,
        armature: 0.0,
        spring_stiffness: 0.0,
        spring_rest: 0.0,
        // Default rule for URDFs without a loop file: movable and able to push.
        is_motor: kind != JointKind::Fixed && j.limit.effort > 0.0,
        parent_link: link_index(&j.parent.link),
        child_link: link_index(&j.child.link),
    })
}

/// One link as the model holds it, at `index`, not yet connected to its joints.
fn link_from_urdf(l: &urdf_rs::Link, index: usize) -> Link {
    let i = &l.inertial.inertia;
    let inertia_local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let frame = iso_from_pose(&l.inertial.origin);
    // URDF gives the inertia in the inertial frame; store it in link axes.
    let r = frame.rotation.to_rotation_matrix();
    Link {
        name: l.name.clone(),
        index,
        mass: l.inertial.mass.value,
        com: frame.translation.vector,
        inertia: r.matrix() * inertia_local * r.matrix().transpose(),
        collisions: l
            .collision
            .iter()
            .map(|c| CollisionShape {
                origin: iso_from_pose(&c.origin),
                geometry: geometry_from_urdf(&c.geometry),
            })
            .collect(),
        parent_joint: None,
        child_joints: Vec::new(),
    }
}

impl RobotModel {
    pub(super) fn from_urdf_robot(
        robot: &urdf_rs::Robot,
        urdf: String,
    ) -> Result<Self, ModelError> {
        if robot.links.is_empty() {
            return Err(ModelError::MalformedUrdf("the robot has no links".into()));
        }
        let tree = urdf_tree(robot)?;
        let mut new_link_index = vec![0; robot.links.len()];
        for (new, &old) in tree.link_order.iter().enumerate() {
            new_link_index[old] = new;
        }
        let joint_order = joint_order(robot)?;
        let link_index = |name: &str| new_link_index[tree.link_by_name[name]];
        let joints = joint_order
            .iter()
            .enumerate()
            .map(|(index, &old)| joint_from_urdf(&robot.joints[old], index, link_index))
            .collect::<Result<Vec<_>, _>>()?;
        let new_joint_index: HashMap<usize, usize> = joint_order
            .iter()
            .enumerate()
            .map(|(new, &old)| (old, new))
            .collect();
        let mut links: Vec<Link> = tree
            .link_order
            .iter()
            .enumerate()
            .map(|(index, &old)| link_from_urdf(&robot.links[old], index))
            .collect();
        for joint in &joints {
            links[joint.child_link].parent_joint = Some(joint.index);
        }
        for (new_l, &old_l) in tree.link_order.iter().enumerate() {
            links[new_l].child_joints = tree.children[old_l]
                .iter()
                .map(|j| new_joint_index[j])
                .collect();
        }
        Ok(Self::with_default_roles(
            robot.name.clone(),
            urdf,
            links,
            joints,
        ))
    }

    /// The model of a tree without a loop file: motors are the joints able to push, the
    /// observation is the motors, the end effectors are those of [`DEFAULT_END_EFFECTORS`]
    /// present.
    fn with_default_roles(
        name: String,
        urdf: String,
        links: Vec<Link>,
        joints: Vec<Joint>,
    ) -> Self {
        let dof = joints.iter().filter(|j| j.is_movable()).count();
        let link_by_name = links.iter().map(|l| (l.name.clone(), l.index)).collect();
        let joint_by_name = joints
            .iter()
            .map(|j| (j.name.clone(), j.index))
            .collect::<HashMap<_, _>>();
        let motors: Vec<usize> = joints
            .iter()
            .filter(|j| j.is_motor)
            .map(|j| j.index)
            .collect();
        let passive = joints
            .iter()
            .filter(|j| j.is_movable() && !j.is_motor)
            .map(|j| j.index)
            .collect();
        let mut model = RobotModel {
            name,
            urdf,
            links,
            joints,
            dof,
            link_by_name,
            joint_by_name,
            observed: motors.clone(),
            motors,
            passive,
            end_effectors: Vec::new(),
            loops: Vec::new(),
            solved_joints: Vec::new(),
            standing_pose: Vec::new(),
            loop_file: None,
        };
        model.end_effectors = DEFAULT_END_EFFECTORS
            .iter()
            .filter_map(|n| model.link_by_name.get(*n).copied())
            .collect();
        model
    }
}
