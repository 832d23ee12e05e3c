//! The mechanism the simulation builds: rigid links, tree joints and loop-closing rods.
//!
//! This is the simulation's view of a robot description, filled in from a
//! [`robot_model::RobotModel`] by [`Mechanism::from_robot_model`]. It holds only what the
//! physics needs (masses, inertias, joint frames, drive roles, rods); kinematics (forward
//! kinematics, the observation) stay in `robot_model`.

use nalgebra::{Isometry3, Matrix3, Point3, Unit, Vector3};
use robot_model::{Geometry, Joint, JointKind, KinematicState, Link, RobotModel};

use crate::config::PdConfig;
use crate::error::SimError;
use crate::linkage::{CrankLinkage, CrankRod, LinkagePassive};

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
    /// A passive joint driven through a crank linkage solved in joint coordinates
    /// ([`crate::RodModel::Coupled`]): PD toward the target the linkage's motor targets map
    /// to, with the motor gains mapped through the linkage (`Gᵀ K G`, diagonal).
    Linkage {
        /// Position gain on this joint (N·m/rad).
        kp: f64,
        /// Velocity gain on this joint, joint damping included (N·m·s/rad).
        kd: f64,
    },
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

/// A rod of a parallelogram, replaced by a lock on the relative rotation of its two end links
/// about the parallelogram's axis ([`crate::RodModel::Coupled`]): one constraint row instead of
/// a rod body and two ball joints.
#[derive(Clone, Debug)]
pub struct MechAngleLock {
    /// Name of the loop / rod.
    pub name: String,
    /// Link at the rod's first end (an ancestor of `link_b`).
    pub link_a: usize,
    /// Link at the rod's second end.
    pub link_b: usize,
    /// Parallelogram axis in `link_a`'s frame.
    pub axis: Unit<Vector3<f64>>,
    /// Rod end on `link_a`, in its frame (for the loop error).
    pub anchor_a: Point3<f64>,
    /// Rod end on `link_b`, in its frame.
    pub anchor_b: Point3<f64>,
    /// Rod length (m).
    pub length: f64,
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
    /// Loop-closing rods simulated as rod bodies (or distance springs).
    pub rods: Vec<MechRod>,
    /// Parallelogram rods replaced by rotation locks ([`Mechanism::couple_rods`]).
    pub angle_locks: Vec<MechAngleLock>,
    /// Crank linkages solved in joint coordinates ([`Mechanism::couple_rods`]).
    pub linkages: Vec<CrankLinkage>,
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
        let mut links: Vec<MechLink> = model.links().iter().map(mech_link).collect();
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
                    let child = &mut links[j.child_link];
                    if child.mass <= 0.0 {
                        child.mass = MIN_LINK_MASS;
                        child.inertia = Matrix3::identity() * MIN_LINK_INERTIA;
                    }
                    joints.push(mech_joint(model, j));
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
            angle_locks: Vec::new(),
            linkages: Vec::new(),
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

/// A link of the model with its collision shapes (meshes left out: Digit has none).
fn mech_link(l: &Link) -> MechLink {
    MechLink {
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
                Geometry::Mesh { .. } => None,
            })
            .collect(),
    }
}

/// A revolute joint of the model with its drive: motor, spring, or passive.
fn mech_joint(model: &RobotModel, j: &Joint) -> MechJoint {
    let drive = if let Some(m) = model.motors().iter().position(|&m| m == j.index) {
        JointDrive::Motor(m)
    } else if j.spring_stiffness > 0.0 {
        JointDrive::Spring {
            stiffness: j.spring_stiffness,
            rest: j.spring_rest,
        }
    } else {
        JointDrive::Passive
    };
    let limits = (j.lower.is_finite() && j.upper.is_finite()).then_some((j.lower, j.upper));
    MechJoint {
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
    }
}

/// Cranks found on one base link with rods ending on one output link:
/// `(base link, output link, [(rod, crank motor joint index)])`.
type CrankGroup = (usize, usize, Vec<(MechRod, usize)>);

/// Largest change (rad) of a parallelogram's relative end rotation over the test swing for
/// its rod to be replaced by a rotation lock.
const PARALLELOGRAM_TOLERANCE: f64 = 2e-3;

impl Mechanism {
    /// The link's parent: the tree joint (index) or fixed attachment it hangs from.
    fn parent_of(&self, link: usize) -> Option<(usize, Option<usize>)> {
        if let Some(ji) = self.joints.iter().position(|j| j.child == link) {
            return Some((self.joints[ji].parent, Some(ji)));
        }
        self.fixed
            .iter()
            .find(|f| f.child == link)
            .map(|f| (f.parent, None))
    }

    /// Path from `ancestor` down to `link`: the tree joints on it (indices, from the ancestor
    /// outwards) and whether fixed attachments lie on it; `None` if `ancestor` is not one.
    fn path_from(&self, ancestor: usize, link: usize) -> Option<(Vec<usize>, bool)> {
        let mut joints = Vec::new();
        let mut welded = false;
        let mut l = link;
        while l != ancestor {
            let (parent, joint) = self.parent_of(l)?;
            match joint {
                Some(j) => joints.push(j),
                None => welded = true,
            }
            l = parent;
        }
        joints.reverse();
        Some((joints, welded))
    }

    /// Adds a point mass (kg) at `p` (link frame) to a link, keeping its inertia about the new
    /// centre of mass consistent.
    fn add_point_mass(&mut self, link: usize, p: Point3<f64>, m: f64) {
        let l = &mut self.links[link];
        let total = l.mass + m;
        let com = Point3::from((l.com.coords * l.mass + p.coords * m) / total);
        let shift = |d: Vector3<f64>| Matrix3::identity() * d.dot(&d) - d * d.transpose();
        l.inertia += l.mass * shift(l.com - com) + m * shift(p - com);
        l.mass = total;
        l.com = com;
    }

    /// Replaces the rods by joint-space couplings ([`crate::RodModel::Coupled`]):
    /// - a rod from a *crank* (the child link of a motor joint, carrying nothing else) to an
    ///   output link becomes part of a [`CrankLinkage`]: the crank is welded to its parent, and
    ///   the motor drives the passive joints between the crank's parent and the output link
    ///   through the solved loop equations (Digit's toe rods);
    /// - a rod whose ends form a parallelogram with the tree (the end links keep their relative
    ///   orientation as the joints between them move, checked with the model's loop solver)
    ///   becomes a [`MechAngleLock`] (Digit's achilles rods).
    ///
    /// Rod masses are lumped half at each end. Any other rod is an error: use rod bodies.
    pub fn couple_rods(&mut self, model: &RobotModel, pd: &PdConfig) -> Result<(), SimError> {
        let standing = model.standing_state();
        let groups = self.lock_parallelograms(model, &standing)?;
        let mut welded_joints = Vec::new();
        for (base, output, cranks) in groups {
            let linkage = self.crank_linkage(base, output, &cranks, &standing)?;
            self.drive_through(&linkage, &standing, pd)?;
            for (i, (_, ji)) in cranks.iter().enumerate() {
                let j = &self.joints[*ji];
                let rest = standing.q[linkage.rods[i].motor_slot];
                self.fixed.push(MechFixed {
                    parent: j.parent,
                    child: j.child,
                    origin: j.origin * Isometry3::rotation(j.axis.into_inner() * rest),
                });
                welded_joints.push(*ji);
            }
            self.linkages.push(linkage);
        }
        self.remove_joints(&welded_joints);
        Ok(())
    }

    /// Takes the rods out, lumping each one's mass half at each end: parallelogram rods
    /// become angle locks (in rod order); crank rods are returned grouped by crank base and
    /// output link.
    fn lock_parallelograms(
        &mut self,
        model: &RobotModel,
        standing: &KinematicState,
    ) -> Result<Vec<CrankGroup>, SimError> {
        let rods = std::mem::take(&mut self.rods);
        let mut groups: Vec<CrankGroup> = Vec::new();
        for rod in rods {
            self.add_point_mass(rod.link_a, rod.anchor_a, rod.mass / 2.0);
            self.add_point_mass(rod.link_b, rod.anchor_b, rod.mass / 2.0);
            let carries_nothing = !self.joints.iter().any(|j| j.parent == rod.link_a)
                && !self.fixed.iter().any(|f| f.parent == rod.link_a);
            let crank = self
                .joints
                .iter()
                .position(|j| j.child == rod.link_a && matches!(j.drive, JointDrive::Motor(_)))
                .filter(|_| carries_nothing);
            if let Some(ji) = crank {
                let base = self.joints[ji].parent;
                match groups
                    .iter_mut()
                    .find(|(b, o, _)| *b == base && *o == rod.link_b)
                {
                    Some(g) => g.2.push((rod, ji)),
                    None => groups.push((base, rod.link_b, vec![(rod, ji)])),
                }
            } else {
                let lock = self.parallelogram_lock(model, standing, &rod)?;
                self.angle_locks.push(lock);
            }
        }
        Ok(groups)
    }

    /// The linkage of one crank group: its cranks must drive as many passive joints, between
    /// the cranks' link and the output link, with no weld on the way.
    fn crank_linkage(
        &self,
        base: usize,
        output: usize,
        cranks: &[(MechRod, usize)],
        standing: &KinematicState,
    ) -> Result<CrankLinkage, SimError> {
        let name = &self.links[output].name;
        let (chain, welded) = self.path_from(base, output).ok_or_else(|| {
            SimError::Model(format!(
                "linkage `{name}`: the output link does not hang from the cranks' link"
            ))
        })?;
        if welded
            || chain.len() != cranks.len()
            || chain
                .iter()
                .any(|&j| self.joints[j].drive != JointDrive::Passive)
        {
            return Err(SimError::Model(format!(
                "linkage `{name}`: {} cranks must drive as many passive joints between them and the output link, found {:?}",
                cranks.len(),
                chain
                    .iter()
                    .map(|&j| &self.joints[j].name)
                    .collect::<Vec<_>>()
            )));
        }
        Ok(CrankLinkage {
            name: name.clone(),
            base,
            output,
            rods: cranks
                .iter()
                .map(|(rod, ji)| self.crank_rod(rod, *ji))
                .collect(),
            passive: chain
                .iter()
                .map(|&ji| {
                    let j = &self.joints[ji];
                    LinkagePassive {
                        joint: ji,
                        slot: j.state_index,
                        origin: j.origin,
                        axis: j.axis,
                        limits: j.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)),
                    }
                })
                .collect(),
            rest_passive: chain
                .iter()
                .map(|&ji| standing.q[self.joints[ji].state_index])
                .collect(),
        })
    }

    /// One crank of a linkage: its motor joint `ji` and its rod.
    fn crank_rod(&self, rod: &MechRod, ji: usize) -> CrankRod {
        let j = &self.joints[ji];
        let JointDrive::Motor(motor) = j.drive else {
            unreachable!("cranks are motor joints")
        };
        CrankRod {
            motor,
            motor_slot: j.state_index,
            origin: j.origin,
            axis: j.axis,
            limits: j.limits.unwrap_or((f64::NEG_INFINITY, f64::INFINITY)),
            effort: j.effort,
            damping: j.damping,
            anchor_crank: rod.anchor_a,
            anchor_output: rod.anchor_b,
            length: rod.length,
        }
    }

    /// Drives a linkage's passive joints with its motors' gains and efforts mapped through
    /// it; fails when the standing pose does not close its loops.
    fn drive_through(
        &mut self,
        linkage: &CrankLinkage,
        standing: &KinematicState,
        pd: &PdConfig,
    ) -> Result<(), SimError> {
        // Motor gains act on the passive joints through G = ∂a/∂p at the standing pose:
        // stiffness Gᵀ K G, of which the diagonal is kept (the off-diagonal terms vanish for
        // a symmetric pair of cranks with equal gains).
        let a0: Vec<f64> = linkage
            .rods
            .iter()
            .map(|r| standing.q[r.motor_slot])
            .collect();
        let residual = linkage.residuals(&a0, &linkage.rest_passive).amax();
        if residual > 1e-6 {
            return Err(SimError::Model(format!(
                "linkage `{}`: the standing pose does not close its loops ({residual:.2e} m)",
                linkage.name
            )));
        }
        let g = linkage.motor_jacobian(&a0, &linkage.rest_passive);
        for (k, p) in linkage.passive.iter().enumerate() {
            let (mut kp, mut kd, mut effort) = (0.0, self.joints[p.joint].damping, 0.0);
            for (i, r) in linkage.rods.iter().enumerate() {
                let gains = pd.gains_for(&self.motor_names[r.motor]);
                let gik = g[(i, k)];
                kp += gik * gik * gains.kp;
                kd += gik * gik * (gains.kd + r.damping);
                effort += gik.abs() * r.effort;
            }
            let j = &mut self.joints[p.joint];
            j.drive = JointDrive::Linkage { kp, kd };
            j.effort = effort;
        }
        Ok(())
    }

    /// Removes the given tree joints (now welded), renumbering the linkages' passive joints.
    fn remove_joints(&mut self, welded_joints: &[usize]) {
        let mut kept = Vec::with_capacity(self.joints.len());
        let mut new_index = vec![usize::MAX; self.joints.len()];
        for (i, j) in self.joints.drain(..).enumerate() {
            if !welded_joints.contains(&i) {
                new_index[i] = kept.len();
                kept.push(j);
            }
        }
        self.joints = kept;
        for l in &mut self.linkages {
            for p in &mut l.passive {
                p.joint = new_index[p.joint];
            }
        }
    }

    /// Checks that a rod forms a parallelogram with the tree joints between its end links and
    /// returns the rotation lock that replaces it.
    fn parallelogram_lock(
        &self,
        model: &RobotModel,
        standing: &KinematicState,
        rod: &MechRod,
    ) -> Result<MechAngleLock, SimError> {
        let not_coupled = |why: String| {
            SimError::Model(format!(
                "rod `{}` cannot be coupled ({why}); simulate it as a rod body",
                rod.name
            ))
        };
        let (chain, _) = self
            .path_from(rod.link_a, rod.link_b)
            .ok_or_else(|| not_coupled("its first end is not an ancestor of its second".into()))?;
        let first = *chain
            .first()
            .ok_or_else(|| not_coupled("no joint between its ends".into()))?;
        let j = &self.joints[first];
        let relative = |state: &KinematicState| {
            let poses = model.forward_kinematics(state);
            (poses[rod.link_a].inverse() * poses[rod.link_b]).rotation
        };
        let rest = relative(standing);
        for swing in [-0.3, 0.3] {
            let mut s = standing.clone();
            s.q[j.state_index] += swing;
            model
                .close_loops(&mut s)
                .map_err(|e| not_coupled(format!("its loop does not close: {e}")))?;
            let change = rest.angle_to(&relative(&s));
            if change > PARALLELOGRAM_TOLERANCE {
                return Err(not_coupled(format!(
                    "not a parallelogram: moving `{}` by {swing} rad turns its ends by {change:.4} rad",
                    j.name
                )));
            }
        }
        Ok(MechAngleLock {
            name: rod.name.clone(),
            link_a: rod.link_a,
            link_b: rod.link_b,
            axis: Unit::new_normalize(j.origin.rotation * j.axis.into_inner()),
            anchor_a: rod.anchor_a,
            anchor_b: rod.anchor_b,
            length: rod.length,
        })
    }
}
