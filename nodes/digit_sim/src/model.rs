//! Building the rapier world from a [`Mechanism`]: maximal coordinates (one rigid body per
//! link welded group, one per rod), impulse joints, feet-only colliders, a half-space ground.

use nalgebra::{Isometry3, Matrix3, Point3, Translation3, UnitQuaternion, Vector3};
use rapier3d::prelude::*;

use crate::config::{PdMode, RodModel, SimConfig, SpringModel};
use crate::error::SimError;
use crate::linkage::CrankLinkage;
use crate::mechanism::{JointDrive, LinkCollider, Mechanism};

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

fn to_mat(m: &Matrix3<f64>) -> Matrix {
    // glam matrices are column-major, like nalgebra's storage.
    let c = |j: usize| Vector::new(m[(0, j)] as f32, m[(1, j)] as f32, m[(2, j)] as f32);
    Matrix::from_cols(c(0), c(1), c(2))
}

/// A rotation taking the x axis onto `axis` (the joint frame convention of rapier).
fn x_to(axis: &Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&Vector3::x(), axis).unwrap_or_else(|| {
        // Antiparallel: half a turn about any perpendicular axis.
        UnitQuaternion::from_axis_angle(&Vector3::z_axis(), std::f64::consts::PI)
    })
}

/// One tree joint as built in rapier.
#[derive(Clone, Debug)]
pub struct SimJoint {
    /// rapier handle.
    pub handle: ImpulseJointHandle,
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

/// Joint torques computed outside the solver, once per physics step.
#[derive(Clone, Debug, Default)]
pub struct ExplicitPd {
    /// Tree-joint index of each driven joint.
    pub joints: Vec<usize>,
    /// Position gain (N·m/rad); 0 for damping-only joints.
    pub kp: Vec<f64>,
    /// Velocity gain including joint damping (N·m·s/rad).
    pub kd: Vec<f64>,
    /// Torque limit (N·m).
    pub effort: Vec<f64>,
    /// Position target (rad).
    pub target: Vec<f64>,
    /// For each motor (motor order), its slot in these vectors.
    pub slot_of_motor: Vec<usize>,
}

impl DigitWorld {
    /// Builds the world with every link at the given world pose (e.g. from forward kinematics
    /// of the standing pose); velocities are zero.
    pub fn build(
        mech: &Mechanism,
        link_poses: &[Isometry3<f64>],
        cfg: &SimConfig,
    ) -> Result<Self, SimError> {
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

        let link_body_raw = mech.body_of_links();
        // Dense body numbering for link groups.
        let mut group_of_link = vec![usize::MAX; mech.links.len()];
        let mut body_link = Vec::new();
        for (i, (carrier, _)) in link_body_raw.iter().enumerate() {
            if *carrier == i {
                group_of_link[i] = body_link.len();
                body_link.push(Some(i));
            }
        }
        let link_body: Vec<(usize, Isometry3<f64>)> = link_body_raw
            .iter()
            .map(|(c, p)| (group_of_link[*c], *p))
            .collect();
        let n_groups = body_link.len();

        // Extra inertia per body: armature substitute on each joint's child.
        let mut extra_inertia = vec![Matrix3::<f64>::zeros(); n_groups];
        for j in &mech.joints {
            let (b, pose) = link_body[j.child];
            let axis_body = pose.rotation
                * (j.origin.rotation.inverse() * j.origin.rotation)
                * j.axis.into_inner();
            let iso = Matrix3::identity() * cfg.armature_inertia;
            let along = axis_body * axis_body.transpose() * j.armature;
            extra_inertia[b] += if cfg.use_model_armature && j.armature > cfg.armature_inertia {
                along
            } else {
                iso
            };
        }

        // Mass properties per group: sum of its links, in the body frame.
        let mut bodies = Vec::new();
        let mut body_mass = Vec::new();
        for g in 0..n_groups {
            let mut m = 0.0;
            let mut c = Vector3::zeros();
            for (li, l) in mech.links.iter().enumerate() {
                if link_body[li].0 == g {
                    m += l.mass;
                    c += l.mass * (link_body[li].1 * l.com).coords;
                }
            }
            let com = if m > 0.0 { c / m } else { Vector3::zeros() };
            let mut inertia = extra_inertia[g];
            for (li, l) in mech.links.iter().enumerate() {
                if link_body[li].0 == g {
                    let pose = link_body[li].1;
                    let r = pose.rotation.to_rotation_matrix();
                    let d = (pose * l.com).coords - com;
                    // Parallel-axis theorem about the group's centre of mass.
                    inertia += r * l.inertia * r.transpose()
                        + l.mass * (Matrix3::identity() * d.dot(&d) - d * d.transpose());
                }
            }
            if m <= 0.0 {
                return Err(SimError::Model(format!(
                    "link {} has no mass",
                    mech.links[body_link[g].unwrap_or(0)].name
                )));
            }
            // Ballast for solver conditioning: a very light body between two heavy ones (a
            // universal joint's cross) lets its joints drift apart under PGS.
            if m < cfg.min_body_mass {
                tracing::debug!(
                    body = %mech.links[body_link[g].unwrap_or(0)].name,
                    from_kg = m,
                    to_kg = cfg.min_body_mass,
                    "ballasting a light body"
                );
                m = cfg.min_body_mass;
            }
            let mprops =
                MassProperties::with_inertia_matrix(to_vec(&com), m as f32, to_mat(&inertia));
            let link = body_link[g].expect("group bodies carry a link");
            let rb = RigidBodyBuilder::dynamic()
                .pose(to_pose(&link_poses[link]))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                .build();
            bodies.push(physics.insert_body(rb));
            body_mass.push(mprops);
        }

        // Rods: body frame at end A, x along the rod; or a stiff distance spring.
        let mut rods = Vec::new();
        for rod in &mech.rods {
            let (ba, pa) = link_body[rod.link_a];
            let (bb, pb) = link_body[rod.link_b];
            let anchor_a = pa * rod.anchor_a;
            let anchor_b = pb * rod.anchor_b;
            let l = rod.length;
            if let RodModel::DistanceSpring { stiffness, damping } = cfg.rods {
                // One coupled linear row between the two anchors, driven to the rod length by
                // an implicit spring (the "stiff virtual spring" of the paper's IsaacGym
                // model); the rod's mass is left out (0.08–0.18 kg).
                let j = GenericJointBuilder::new(JointAxesMask::empty())
                    .coupled_axes(JointAxesMask::LIN_AXES)
                    .local_anchor1(to_vec(&anchor_a.coords))
                    .local_anchor2(to_vec(&anchor_b.coords))
                    .motor_model(JointAxis::LinX, MotorModel::ForceBased)
                    .set_motor(
                        JointAxis::LinX,
                        l as f32,
                        0.0,
                        stiffness as f32,
                        damping as f32,
                    )
                    .contacts_enabled(false)
                    .build();
                physics.insert_impulse_joint(bodies[ba], bodies[bb], j);
                rods.push(SimRod {
                    body: None,
                    length: l,
                    end_a: (ba, anchor_a),
                    end_b: (bb, anchor_b),
                });
                continue;
            }
            let a = link_poses[rod.link_a] * rod.anchor_a;
            let b = link_poses[rod.link_b] * rod.anchor_b;
            let pose = rod_pose(&a, &b);
            let perp = rod.mass * l * l / 12.0 + cfg.rod_inertia;
            let axial = cfg.rod_inertia.max(1e-5);
            let mprops = MassProperties::new(
                Vector::new((l / 2.0) as f32, 0.0, 0.0),
                rod.mass as f32,
                Vector::new(axial as f32, perp as f32, perp as f32),
            );
            let rb = RigidBodyBuilder::dynamic()
                .pose(to_pose(&pose))
                .additional_mass_properties(mprops)
                .can_sleep(false)
                // The spin about the rod axis is free: damp it so it cannot wind up.
                .angular_damping(0.5)
                .build();
            let body = bodies.len();
            bodies.push(physics.insert_body(rb));
            body_mass.push(mprops);
            let ja = SphericalJointBuilder::new()
                .local_anchor1(to_vec(&anchor_a.coords))
                .local_anchor2(Vector::ZERO)
                .contacts_enabled(false);
            let jb = SphericalJointBuilder::new()
                .local_anchor1(to_vec(&anchor_b.coords))
                .local_anchor2(Vector::new(l as f32, 0.0, 0.0))
                .contacts_enabled(false);
            physics.insert_impulse_joint(bodies[ba], bodies[body], ja);
            physics.insert_impulse_joint(bodies[bb], bodies[body], jb);
            rods.push(SimRod {
                body: Some(body),
                length: l,
                end_a: (ba, anchor_a),
                end_b: (bb, anchor_b),
            });
        }

        // Parallelogram rods as a lock on the relative rotation of their end bodies about the
        // parallelogram axis, at the relative rotation of the build pose.
        for lock in &mech.angle_locks {
            let (ba, pa) = link_body[lock.link_a];
            let (bb, pb) = link_body[lock.link_b];
            let body_pose = |b: usize| {
                let link = body_link[b].expect("group bodies carry a link");
                link_poses[link]
            };
            let frame1 = Isometry3::from_parts(
                Translation3::from((pa * lock.anchor_a).coords),
                x_to(&(pa.rotation * lock.axis.into_inner())),
            );
            let frame2 = body_pose(bb).inverse() * body_pose(ba) * frame1;
            let j = GenericJointBuilder::new(JointAxesMask::ANG_X)
                .local_frame1(to_pose(&frame1))
                .local_frame2(to_pose(&frame2))
                .contacts_enabled(false)
                .build();
            physics.insert_impulse_joint(bodies[ba], bodies[bb], j);
            rods.push(SimRod {
                body: None,
                length: lock.length,
                end_a: (ba, pa * lock.anchor_a),
                end_b: (bb, pb * lock.anchor_b),
            });
        }

        // Tree joints.
        let mut joints = Vec::new();
        for j in &mech.joints {
            let (b1, p1) = link_body[j.parent];
            let (b2, p2) = link_body[j.child];
            let align = Isometry3::from_parts(Translation3::identity(), x_to(&j.axis));
            let frame1 = p1 * j.origin * align;
            let frame2 = p2 * align;
            let mut locked = JointAxesMask::LOCKED_REVOLUTE_AXES;
            let mut builder = GenericJointBuilder::new(locked)
                .local_frame1(to_pose(&frame1))
                .local_frame2(to_pose(&frame2))
                .contacts_enabled(false);
            let explicit = cfg.pd_mode == PdMode::ExplicitTorque;
            match j.drive {
                JointDrive::Motor(_) if explicit => {}
                JointDrive::Passive if explicit => {}
                JointDrive::Motor(m) => {
                    let gains = cfg.pd.gains_for(&mech.motor_names[m]);
                    builder = builder
                        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                        .set_motor(
                            JointAxis::AngX,
                            0.0,
                            0.0,
                            gains.kp as f32,
                            (gains.kd + j.damping) as f32,
                        )
                        .motor_max_force(JointAxis::AngX, j.effort.min(1e9) as f32);
                }
                JointDrive::Spring { stiffness, rest } => match cfg.springs {
                    SpringModel::Pd => {
                        builder = builder
                            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                            .set_motor(
                                JointAxis::AngX,
                                rest as f32,
                                0.0,
                                stiffness as f32,
                                j.damping.max(1.0) as f32,
                            );
                    }
                    SpringModel::Locked => {
                        locked = JointAxesMask::LOCKED_FIXED_AXES;
                        builder = GenericJointBuilder::new(locked)
                            .local_frame1(to_pose(&frame1))
                            .local_frame2(to_pose(&frame2))
                            .contacts_enabled(false);
                    }
                },
                JointDrive::Linkage { kp, kd, .. } => {
                    builder = builder
                        .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                        .set_motor(JointAxis::AngX, 0.0, 0.0, kp as f32, kd as f32)
                        .motor_max_force(JointAxis::AngX, j.effort.min(1e9) as f32);
                }
                JointDrive::Passive => {
                    if j.damping > 0.0 {
                        builder = builder
                            .motor_model(JointAxis::AngX, MotorModel::ForceBased)
                            .set_motor(JointAxis::AngX, 0.0, 0.0, 0.0, j.damping as f32);
                    }
                }
            }
            let want_limits = match j.drive {
                JointDrive::Motor(_) | JointDrive::Linkage { .. } => cfg.motor_joint_limits,
                _ => cfg.passive_joint_limits,
            };
            if let (Some((lo, hi)), false, true) = (
                j.limits,
                locked == JointAxesMask::LOCKED_FIXED_AXES,
                want_limits,
            ) {
                builder = builder.limits(JointAxis::AngX, [lo as f32, hi as f32]);
            }
            let handle = physics.insert_impulse_joint(bodies[b1], bodies[b2], builder.build());
            joints.push(SimJoint {
                handle,
                body1: b1,
                body2: b2,
                frame1,
                frame2,
            });
        }

        // Colliders: feet only (or the configured links), and a half-space ground.
        let wanted: Vec<usize> = if cfg.collider_links.is_empty() {
            let foot_bodies: Vec<usize> = mech.foot_links.iter().map(|&l| link_body[l].0).collect();
            (0..mech.links.len())
                .filter(|&l| foot_bodies.contains(&link_body[l].0))
                .collect()
        } else {
            cfg.collider_links
                .iter()
                .filter_map(|n| mech.link_index(n))
                .collect()
        };
        let mut foot_colliders = Vec::new();
        for (li, l) in mech.links.iter().enumerate() {
            if !wanted.contains(&li) {
                continue;
            }
            let (b, pose) = link_body[li];
            for c in &l.colliders {
                let builder = match c {
                    LinkCollider::Cuboid {
                        half_extents: h,
                        origin,
                    } => ColliderBuilder::cuboid(h.x as f32, h.y as f32, h.z as f32)
                        .position(to_pose(&(pose * origin))),
                    LinkCollider::Ball { radius, center } => ColliderBuilder::ball(*radius as f32)
                        .position(to_pose(&Isometry3::from_parts(
                            (pose * center).coords.into(),
                            UnitQuaternion::identity(),
                        ))),
                    LinkCollider::Capsule {
                        half_height,
                        radius,
                        origin,
                    } => ColliderBuilder::capsule_z(*half_height as f32, *radius as f32)
                        .position(to_pose(&(pose * origin))),
                    LinkCollider::Cylinder {
                        half_height,
                        radius,
                        origin,
                    } => {
                        // rapier's cylinder runs along y; URDF's along z.
                        let y_to_z =
                            Isometry3::rotation(Vector3::x() * std::f64::consts::FRAC_PI_2);
                        ColliderBuilder::cylinder(*half_height as f32, *radius as f32)
                            .position(to_pose(&(pose * origin * y_to_z)))
                    }
                };
                let col = builder.density(0.0).friction(cfg.friction as f32).build();
                let h = physics
                    .colliders
                    .insert_with_parent(col, bodies[b], &mut physics.bodies);
                foot_colliders.push(h);
            }
        }
        let ground = physics.insert_body(RigidBodyBuilder::fixed());
        let gcol = ColliderBuilder::halfspace(nalgebra::Unit::new_unchecked(Vector::Z))
            .friction(cfg.friction as f32)
            .build();
        let ground_collider =
            physics
                .colliders
                .insert_with_parent(gcol, ground, &mut physics.bodies);

        let root_body = link_body[mech.root].0;
        let explicit_pd = (cfg.pd_mode == PdMode::ExplicitTorque).then(|| {
            let mut e = ExplicitPd {
                slot_of_motor: vec![0; mech.motor_names.len()],
                ..Default::default()
            };
            for (ji, j) in mech.joints.iter().enumerate() {
                let (kp, kd, effort) = match j.drive {
                    JointDrive::Motor(m) => {
                        let g = cfg.pd.gains_for(&mech.motor_names[m]);
                        e.slot_of_motor[m] = e.joints.len();
                        (g.kp, g.kd + j.damping, j.effort)
                    }
                    JointDrive::Passive if j.damping > 0.0 => (0.0, j.damping, f64::INFINITY),
                    _ => continue,
                };
                e.joints.push(ji);
                e.kp.push(kp);
                e.kd.push(kd);
                e.effort.push(effort);
                e.target.push(0.0);
            }
            e
        });
        Ok(Self {
            linkage_targets: mech
                .linkages
                .iter()
                .map(|l| l.rest_passive.clone())
                .collect(),
            linkages: mech.linkages.clone(),
            explicit_pd,
            physics,
            bodies,
            body_mass,
            link_body,
            body_link,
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

    /// Sets this step's explicit PD torques on the bodies (replacing last step's torques).
    fn apply_explicit_pd(&mut self) {
        let Some(pd) = &self.explicit_pd else { return };
        for &h in &self.bodies {
            self.physics.bodies[h].reset_torques(false);
        }
        for (k, &ji) in pd.joints.iter().enumerate() {
            let j = &self.joints[ji];
            let b1 = &self.physics.bodies[self.bodies[j.body1]];
            let b2 = &self.physics.bodies[self.bodies[j.body2]];
            let p1 = from_pose(b1.position());
            let p2 = from_pose(b2.position());
            let axis = (p1 * j.frame1).rotation * Vector3::x();
            let qd = (from_vec(b2.angvel()) - from_vec(b1.angvel())).dot(&axis);
            let q = crate::state::joint_angle(&p1, &j.frame1, &p2, &j.frame2);
            let tau =
                (pd.kp[k] * (pd.target[k] - q) - pd.kd[k] * qd).clamp(-pd.effort[k], pd.effort[k]);
            let t = to_vec(&(axis * tau));
            self.physics.bodies[self.bodies[j.body2]].add_torque(t, false);
            self.physics.bodies[self.bodies[j.body1]].add_torque(-t, false);
        }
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

/// Pose of a rod body: origin at `a`, x axis towards `b`.
pub fn rod_pose(a: &Point3<f64>, b: &Point3<f64>) -> Isometry3<f64> {
    let d = b - a;
    Isometry3::from_parts(a.coords.into(), x_to(&d))
}
