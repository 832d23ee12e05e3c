//! The mechanism the simulation builds: rigid links, tree joints and loop-closing rods.
//!
//! This is the simulation's view of a robot description, filled in from a
//! [`robot_model::RobotModel`] by [`Mechanism::from_robot_model`]. It holds only what the
//! physics needs (masses, inertias, joint frames, drive roles, rods); kinematics (forward
//! kinematics, the observation) stay in `robot_model`.

use nalgebra::{Isometry3, Matrix3, Point3, Unit, Vector3};
use robot_model::{Geometry, JointKind, RobotModel};

use crate::error::SimError;

/// A collision shape attached to a link, in the link frame.
#[derive(Clone, Debug)]
pub enum LinkCollider {
    /// A box given by its half extents, placed at `origin` in the link frame.
    Cuboid {
        /// Half extents along the box axes (m).
        half_extents: Vector3<f64>,
        /// Pose of the box centre in the link frame.
        origin: Isometry3<f64>,
    },
    /// A sphere of `radius` centred at `center` in the link frame.
    Ball {
        /// Radius (m).
        radius: f64,
        /// Centre in the link frame.
        center: Point3<f64>,
    },
    /// A capsule along the local z axis of `origin`.
    Capsule {
        /// Half length of the cylindrical part (m).
        half_height: f64,
        /// Radius (m).
        radius: f64,
        /// Pose of the capsule frame in the link frame.
        origin: Isometry3<f64>,
    },
    /// A cylinder along the local z axis of `origin`.
    Cylinder {
        /// Half length (m).
        half_height: f64,
        /// Radius (m).
        radius: f64,
        /// Pose of the cylinder frame in the link frame.
        origin: Isometry3<f64>,
    },
}

/// One rigid link of the robot.
#[derive(Clone, Debug)]
pub struct MechLink {
    /// Link name (as in the URDF).
    pub name: String,
    /// Mass (kg).
    pub mass: f64,
    /// Centre of mass in the link frame.
    pub com: Point3<f64>,
    /// Rotational inertia about the centre of mass, in the link frame's axes (kg·m²).
    pub inertia: Matrix3<f64>,
    /// Collision shapes (only those the configuration keeps are built).
    pub colliders: Vec<LinkCollider>,
}

/// How a joint is driven.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointDrive {
    /// One of the robot's motors: PD position control, index into the motor list.
    Motor(usize),
    /// A passive spring.
    Spring {
        /// Stiffness (N·m/rad).
        stiffness: f64,
        /// Rest position (rad).
        rest: f64,
    },
    /// A passive, undriven joint (moved by the closed loops).
    Passive,
}

/// A revolute joint of the kinematic tree.
#[derive(Clone, Debug)]
pub struct MechJoint {
    /// Joint name (as in the URDF).
    pub name: String,
    /// Index of the parent link.
    pub parent: usize,
    /// Index of the child link.
    pub child: usize,
    /// Pose of the joint frame in the parent link frame (the URDF `origin`); at zero angle the
    /// child link frame coincides with it.
    pub origin: Isometry3<f64>,
    /// Rotation axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Position limits (rad), if any.
    pub limits: Option<(f64, f64)>,
    /// Torque limit (N·m); infinite where the URDF gives none.
    pub effort: f64,
    /// Viscous joint damping (N·m·s/rad).
    pub damping: f64,
    /// Reflected rotor inertia about the axis (kg·m²).
    pub armature: f64,
    /// How the joint is driven.
    pub drive: JointDrive,
    /// Index of this joint in the kinematic state's joint vectors.
    pub state_index: usize,
}

/// A rod closing a kinematic loop: a rigid body with a ball joint at each end.
#[derive(Clone, Debug)]
pub struct MechRod {
    /// Name of the loop / rod.
    pub name: String,
    /// Rod mass (kg).
    pub mass: f64,
    /// Distance between the two ball centres (m).
    pub length: f64,
    /// Link holding the first ball joint.
    pub link_a: usize,
    /// Ball centre on `link_a`, in its frame.
    pub anchor_a: Point3<f64>,
    /// Link holding the second ball joint.
    pub link_b: usize,
    /// Ball centre on `link_b`, in its frame.
    pub anchor_b: Point3<f64>,
}

/// A link rigidly attached to another one (URDF fixed joint): merged into its parent body.
#[derive(Clone, Debug)]
pub struct MechFixed {
    /// Parent link.
    pub parent: usize,
    /// Child link, merged into the parent's rigid body.
    pub child: usize,
    /// Pose of the child link frame in the parent link frame.
    pub origin: Isometry3<f64>,
}

/// The whole mechanism: links, revolute tree joints, fixed attachments and rods.
#[derive(Clone, Debug)]
pub struct Mechanism {
    /// All links, in the robot model's order.
    pub links: Vec<MechLink>,
    /// Index of the floating base link.
    pub root: usize,
    /// Revolute joints of the tree.
    pub joints: Vec<MechJoint>,
    /// Fixed joints (their child links are merged into their parents).
    pub fixed: Vec<MechFixed>,
    /// Loop-closing rods.
    pub rods: Vec<MechRod>,
    /// Names of the motors, in action order.
    pub motor_names: Vec<String>,
    /// Number of joint coordinates in a kinematic state.
    pub num_state_joints: usize,
    /// Foot links (end effectors touching the ground): their bodies get colliders.
    pub foot_links: Vec<usize>,
    /// Joints welded at a fixed position (state slot, position): read back as that position.
    pub locked: Vec<(usize, f64)>,
}

impl Mechanism {
    /// Index of a link by name.
    pub fn link_index(&self, name: &str) -> Option<usize> {
        self.links.iter().position(|l| l.name == name)
    }

    /// Index of a tree joint by name.
    pub fn joint_index(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Total mass of links and rods (kg).
    pub fn total_mass(&self) -> f64 {
        self.links.iter().map(|l| l.mass).sum::<f64>()
            + self.rods.iter().map(|r| r.mass).sum::<f64>()
    }

    /// Welds every spring joint at its rest position: the child link becomes part of the
    /// parent's rigid body, which removes a body and a joint from the solver.
    pub fn lock_springs(&mut self) {
        let mut kept = Vec::with_capacity(self.joints.len());
        for j in self.joints.drain(..) {
            if let JointDrive::Spring { rest, .. } = j.drive {
                let motion = Isometry3::rotation(j.axis.into_inner() * rest);
                self.fixed.push(MechFixed {
                    parent: j.parent,
                    child: j.child,
                    origin: j.origin * motion,
                });
                self.locked.push((j.state_index, rest));
            } else {
                kept.push(j);
            }
        }
        self.joints = kept;
    }

    /// For each link, the link whose rigid body carries it (itself, or the ancestor it is
    /// welded to through fixed joints) and its pose in that body's frame.
    pub fn body_of_links(&self) -> Vec<(usize, Isometry3<f64>)> {
        let mut out: Vec<(usize, Isometry3<f64>)> = (0..self.links.len())
            .map(|i| (i, Isometry3::identity()))
            .collect();
        // Fixed chains are short; iterate until every welded link points at a non-welded one.
        for _ in 0..self.fixed.len() + 1 {
            let mut changed = false;
            for f in &self.fixed {
                let (pb, ppose) = out[f.parent];
                let new = (pb, ppose * f.origin);
                if out[f.child].0 != new.0 || out[f.child].1 != new.1 {
                    out[f.child] = new;
                    changed = true;
                }
            }
            if !changed {
                break;
            }
        }
        out
    }
}

/// Links without mass cannot be rigid bodies in maximal coordinates; such a link on a movable
/// joint gets this small mass (kg) and inertia (kg·m²) instead.
const MIN_LINK_MASS: f64 = 0.01;
const MIN_LINK_INERTIA: f64 = 1e-5;

impl Mechanism {
    /// The adapter from `robot_model`: links, revolute joints with their drive roles
    /// (motors, springs, passive), fixed attachments, and the loop file's rods.
    pub fn from_robot_model(model: &RobotModel) -> Result<Self, SimError> {
        let mut links: Vec<MechLink> = model
            .links()
            .iter()
            .map(|l| MechLink {
                name: l.name.clone(),
                mass: l.mass,
                com: Point3::from(l.com),
                inertia: l.inertia,
                colliders: l
                    .collisions
                    .iter()
                    .filter_map(|c| match &c.geometry {
                        Geometry::Box { size } => Some(LinkCollider::Cuboid {
                            half_extents: size / 2.0,
                            origin: c.origin,
                        }),
                        Geometry::Sphere { radius } => Some(LinkCollider::Ball {
                            radius: *radius,
                            center: Point3::from(c.origin.translation.vector),
                        }),
                        Geometry::Capsule { radius, length } => Some(LinkCollider::Capsule {
                            half_height: length / 2.0,
                            radius: *radius,
                            origin: c.origin,
                        }),
                        Geometry::Cylinder { radius, length } => Some(LinkCollider::Cylinder {
                            half_height: length / 2.0,
                            radius: *radius,
                            origin: c.origin,
                        }),
                        // Meshes are not simulated (Digit has none).
                        Geometry::Mesh { .. } => None,
                    })
                    .collect(),
            })
            .collect();
        let motor_of = |j: usize| model.motors().iter().position(|&m| m == j);
        let mut joints = Vec::new();
        let mut fixed = Vec::new();
        for j in model.joints() {
            match j.kind {
                JointKind::Fixed => fixed.push(MechFixed {
                    parent: j.parent_link,
                    child: j.child_link,
                    origin: j.origin,
                }),
                JointKind::Prismatic => {
                    return Err(SimError::Model(format!(
                        "prismatic joint `{}` is not supported",
                        j.name
                    )));
                }
                JointKind::Revolute => {
                    let drive = if let Some(m) = motor_of(j.index) {
                        JointDrive::Motor(m)
                    } else if j.spring_stiffness > 0.0 {
                        JointDrive::Spring {
                            stiffness: j.spring_stiffness,
                            rest: j.spring_rest,
                        }
                    } else {
                        JointDrive::Passive
                    };
                    let limits =
                        (j.lower.is_finite() && j.upper.is_finite()).then_some((j.lower, j.upper));
                    let child = &mut links[j.child_link];
                    if child.mass <= 0.0 {
                        child.mass = MIN_LINK_MASS;
                        child.inertia = Matrix3::identity() * MIN_LINK_INERTIA;
                    }
                    joints.push(MechJoint {
                        name: j.name.clone(),
                        parent: j.parent_link,
                        child: j.child_link,
                        origin: j.origin,
                        axis: j.axis,
                        limits,
                        effort: if j.effort > 0.0 {
                            j.effort
                        } else {
                            f64::INFINITY
                        },
                        damping: j.damping,
                        armature: j.armature,
                        drive,
                        state_index: j.index,
                    });
                }
            }
        }
        let rods = model
            .loops()
            .iter()
            .map(|l| MechRod {
                name: l.name.clone(),
                mass: l.mass,
                length: l.length,
                link_a: l.body_a,
                anchor_a: Point3::from(l.point_a),
                link_b: l.body_b,
                anchor_b: Point3::from(l.point_b),
            })
            .collect();
        Ok(Self {
            links,
            root: 0,
            joints,
            fixed,
            rods,
            motor_names: model.joint_names(model.motors()),
            num_state_joints: model.dof(),
            locked: Vec::new(),
            foot_links: model
                .end_effectors()
                .iter()
                .copied()
                .filter(|&l| model.link(l).name.contains("foot"))
                .collect(),
        })
    }
}
