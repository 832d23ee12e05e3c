//! Building the rapier world from a [`Mechanism`]: maximal coordinates (one rigid body per
//! link welded group, one per rod), impulse joints, feet-only colliders, a half-space ground.
//!
//! [`DigitWorld::build`] inserts in a fixed order — link-group bodies (`bodies`), rods and
//! rotation locks (`rods`), tree joints (`joints`), contact colliders and the ground
//! (`colliders`). rapier's handles, and with them the solver's constraint order, follow that
//! order, so keeping it keeps trajectories bit for bit.

mod bodies;
mod colliders;
mod explicit_pd;
mod joints;
mod rods;

use nalgebra::{Isometry3, Point3};
use rapier3d::prelude::*;

pub use explicit_pd::ExplicitPd;

#[cfg(doc)]
use crate::config::RodModel;
use crate::config::{PdMode, SimConfig};
use crate::error::SimError;
use crate::frames::from_pose;
use crate::linkage::CrankLinkage;
use crate::mechanism::Mechanism;

/// A tree joint's rapier handle: an impulse joint or a link of the multibody
/// ([`crate::config::Articulation`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum JointHandle {
    /// Maximal coordinates.
    Impulse(ImpulseJointHandle),
    /// Reduced coordinates.
    Multibody(MultibodyJointHandle),
}

/// One tree joint as built in rapier.
#[derive(Clone, Debug)]
pub struct SimJoint {
    /// rapier handle.
    pub handle: JointHandle,
    /// Body index of the parent side.
    pub body1: usize,
    /// Body index of the child side.
    pub body2: usize,
    /// Joint frame in body 1 (x is the axis).
    pub frame1: Isometry3<f64>,
    /// Joint frame in body 2 (x is the axis).
    pub frame2: Isometry3<f64>,
}

/// One loop-closing rod as built in rapier.
#[derive(Clone, Debug)]
pub struct SimRod {
    /// Body index of the rod (`None` when the rod is a distance spring between its ends).
    pub body: Option<usize>,
    /// Rod length (m).
    pub length: f64,
    /// Body index carrying the first end, and the ball centre in that body.
    pub end_a: (usize, Point3<f64>),
    /// Body index carrying the second end, and the ball centre in that body.
    pub end_b: (usize, Point3<f64>),
}

/// The rapier world of one robot plus the maps between links, bodies and joints.
pub struct DigitWorld {
    /// rapier's state: bodies, colliders, joints, pipeline.
    pub physics: PhysicsWorld,
    /// Rigid bodies: first one per link group (see `link_body`), then one per rod.
    pub bodies: Vec<RigidBodyHandle>,
    /// Nominal mass properties of each body, for mass randomisation.
    pub body_mass: Vec<MassProperties>,
    /// For each link: the body carrying it and the link's pose in that body's frame.
    pub link_body: Vec<(usize, Isometry3<f64>)>,
    /// For each body that carries links: the link whose frame is the body frame.
    pub body_link: Vec<Option<usize>>,
    /// Tree joints, in the mechanism's joint order.
    pub joints: Vec<SimJoint>,
    /// Rods, in the mechanism's order.
    pub rods: Vec<SimRod>,
    /// Colliders touching the ground (foot plates), for friction randomisation.
    pub foot_colliders: Vec<ColliderHandle>,
    /// The ground collider.
    pub ground_collider: ColliderHandle,
    /// Body index of the floating base.
    pub root_body: usize,
    /// Explicit PD and damping torques (with [`PdMode::ExplicitTorque`]).
    pub explicit_pd: Option<ExplicitPd>,
    /// Crank linkages solved in joint coordinates (with [`RodModel::Coupled`]).
    pub linkages: Vec<CrankLinkage>,
    /// The passive-joint targets last solved for each linkage (the next solve's warm start).
    pub linkage_targets: Vec<Vec<f64>>,
}

/// What the build steps share: the inputs, the world being filled and the link ↔ body maps.
struct Build<'a> {
    mech: &'a Mechanism,
    cfg: &'a SimConfig,
    link_poses: &'a [Isometry3<f64>],
    physics: PhysicsWorld,
    bodies: Vec<RigidBodyHandle>,
    body_mass: Vec<MassProperties>,
    link_body: Vec<(usize, Isometry3<f64>)>,
    body_link: Vec<Option<usize>>,
}

impl DigitWorld {
    /// Builds the world with every link at the given world pose (e.g. from forward kinematics
    /// of the standing pose); velocities are zero.
    pub fn build(
        mech: &Mechanism,
        link_poses: &[Isometry3<f64>],
        cfg: &SimConfig,
    ) -> Result<Self, SimError> {
        check_build_inputs(mech, link_poses, cfg)?;
        let (link_body, body_link) = bodies::link_groups(mech);
        let mut b = Build {
            mech,
            cfg,
            link_poses,
            physics: new_physics(cfg),
            bodies: Vec::new(),
            body_mass: Vec::new(),
            link_body,
            body_link,
        };
        b.insert_group_bodies()?;
        let mut rods = b.insert_rods();
        rods.extend(b.insert_angle_locks());
        let joints = b.insert_tree_joints();
        let foot_colliders = b.insert_colliders();
        let ground_collider = b.insert_ground();
        let root_body = b.link_body[mech.root].0;
        let explicit_pd =
            (cfg.pd_mode == PdMode::ExplicitTorque).then(|| ExplicitPd::for_mechanism(mech, cfg));
        Ok(Self {
            linkage_targets: mech
                .linkages
                .iter()
                .map(|l| l.rest_passive.clone())
                .collect(),
            linkages: mech.linkages.clone(),
            explicit_pd,
            physics: b.physics,
            bodies: b.bodies,
            body_mass: b.body_mass,
            link_body: b.link_body,
            body_link: b.body_link,
            joints,
            rods,
            foot_colliders,
            ground_collider,
            root_body,
        })
    }

    /// The world pose of a body.
    pub fn body_pose(&self, b: usize) -> Isometry3<f64> {
        from_pose(self.physics.bodies[self.bodies[b]].position())
    }

    /// Advances the physics by one time step (applying explicit PD torques first if used).
    pub fn step(&mut self) {
        if self.explicit_pd.is_some() {
            self.apply_explicit_pd();
        }
        self.physics.step();
    }

    /// Largest distance between the two ends of any rod ball joint, or largest deviation of
    /// a spring rod or rotation-locked rod from its length (m): the loop-closure error. (The
    /// loops of coupled crank linkages are closed exactly by their solve and not listed.)
    pub fn max_loop_error(&self) -> f64 {
        let mut e: f64 = 0.0;
        for r in &self.rods {
            let a = self.body_pose(r.end_a.0) * r.end_a.1;
            let b = self.body_pose(r.end_b.0) * r.end_b.1;
            match r.body {
                Some(body) => {
                    let rod = self.body_pose(body);
                    e = e.max((rod * Point3::origin() - a).norm());
                    e = e.max((rod * Point3::new(r.length, 0.0, 0.0) - b).norm());
                }
                None => e = e.max(((b - a).norm() - r.length).abs()),
            }
        }
        e
    }

    /// Largest separation of any tree (hinge) joint's anchor points (m): joint drift.
    pub fn max_joint_error(&self) -> f64 {
        self.joints
            .iter()
            .map(|j| {
                let a = self.body_pose(j.body1) * j.frame1;
                let b = self.body_pose(j.body2) * j.frame2;
                (a.translation.vector - b.translation.vector).norm()
            })
            .fold(0.0, f64::max)
    }

    /// Sets the gravity vector (m/s², world axes).
    pub fn set_gravity(&mut self, g: [f64; 3]) {
        self.physics.gravity = Vector::new(g[0] as f32, g[1] as f32, g[2] as f32);
    }

    /// Sets the ground friction coefficient (feet and ground).
    pub fn set_friction(&mut self, mu: f64) {
        for &h in self
            .foot_colliders
            .iter()
            .chain(std::iter::once(&self.ground_collider))
        {
            if let Some(c) = self.physics.colliders.get_mut(h) {
                c.set_friction(mu as f32);
            }
        }
    }

    /// Scales each body's mass and inertia by the given factors (1: nominal).
    pub fn set_mass_scales(&mut self, scales: &[f64]) {
        for (b, (&h, mp)) in self.bodies.iter().zip(&self.body_mass).enumerate() {
            let s = scales.get(b).copied().unwrap_or(1.0) as f32;
            let mut m = *mp;
            m.set_mass(mp.mass() * s, true);
            if let Some(rb) = self.physics.bodies.get_mut(h) {
                rb.set_additional_mass_properties(m, false);
            }
        }
    }
}

/// Rejects link poses that do not match the mechanism and unusable step settings.
fn check_build_inputs(
    mech: &Mechanism,
    link_poses: &[Isometry3<f64>],
    cfg: &SimConfig,
) -> Result<(), SimError> {
    if link_poses.len() != mech.links.len() {
        return Err(SimError::Dimension {
            what: "link poses",
            expected: mech.links.len(),
            got: link_poses.len(),
        });
    }
    if cfg.dt.is_nan() || cfg.dt <= 0.0 || cfg.control_decimation == 0 {
        return Err(SimError::Config(
            "dt and control_decimation must be positive".into(),
        ));
    }
    if cfg.pd_mode == PdMode::ExplicitTorque && !mech.linkages.is_empty() {
        return Err(SimError::Config(
            "explicit-torque PD does not drive coupled linkages; use implicit motors".into(),
        ));
    }
    Ok(())
}

/// An empty rapier world with the configured gravity, time step and solver settings.
fn new_physics(cfg: &SimConfig) -> PhysicsWorld {
    let mut physics = PhysicsWorld::new();
    physics.gravity = Vector::new(0.0, 0.0, -cfg.gravity as f32);
    let ip = &mut physics.integration_parameters;
    ip.dt = cfg.dt as f32;
    ip.num_solver_iterations = cfg.solver.num_solver_iterations.max(1);
    ip.num_internal_pgs_iterations = cfg.solver.num_internal_pgs_iterations.max(1);
    ip.num_internal_stabilization_iterations = cfg.solver.num_internal_stabilization_iterations;
    ip.warmstart_joints = cfg.solver.warmstart_joints;
    // Nothing here is fast or thin enough to tunnel through a half-space.
    ip.max_ccd_substeps = 0;
    physics
}
