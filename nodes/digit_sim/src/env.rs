//! One simulated Digit: reset to any kinematic state, PD-controlled steps, the observation,
//! domain randomisation, fall and blow-up detection.

use std::sync::Arc;

use nalgebra::{Isometry3, Point3, UnitQuaternion, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use robot_model::observation::{gravity_level, observe_from_poses};
use robot_model::{KinematicState, RobotModel, observation_dim};

use crate::config::{RodModel, SimConfig, SpringModel};
use crate::control::MotorTable;
use crate::error::SimError;
use crate::frames::from_pose;
use crate::mechanism::Mechanism;
use crate::model::DigitWorld;
use crate::randomization::{DomainRandomization, EpisodePhysics, add_noise};
use crate::state::LinkTwist;

/// What one control step ended in.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepOutcome {
    /// The robot fell (pelvis too low or tilted too far).
    pub fell: bool,
    /// The simulation blew up (NaN, absurd velocities, or joints torn open).
    pub blew_up: bool,
    /// The episode reached its length limit.
    pub truncated: bool,
}

impl StepOutcome {
    /// Whether the episode is over for any reason.
    pub fn done(&self) -> bool {
        self.fell || self.blew_up || self.truncated
    }
}

/// Counts kept over an environment's life.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EnvCounters {
    /// Episodes started (resets).
    pub episodes: u64,
    /// Episodes ended by a fall.
    pub falls: u64,
    /// Episodes ended by a blow-up.
    pub blow_ups: u64,
    /// Physics steps taken.
    pub physics_steps: u64,
}

/// What is shared, read-only, by all environments of one robot and configuration.
#[derive(Debug)]
pub struct SimShared {
    /// The robot description (kinematics and the observation).
    pub model: RobotModel,
    /// The physical mechanism built from it.
    pub mechanism: Mechanism,
    /// Simulation settings.
    pub config: SimConfig,
    /// Motor gains and limits.
    pub motors: MotorTable,
    /// The standing state (reset default).
    pub standing: KinematicState,
}

impl SimShared {
    /// Prepares a robot model for simulation.
    pub fn new(model: RobotModel, config: SimConfig) -> Result<Arc<Self>, SimError> {
        let mut mechanism = Mechanism::from_robot_model(&model)?;
        if config.springs == SpringModel::Locked {
            mechanism.lock_springs();
        }
        if config.rods == RodModel::Coupled {
            mechanism.couple_rods(&model, &config.pd)?;
        }
        let motors = MotorTable::new(&mechanism, &config);
        let standing = model.standing_state();
        Ok(Arc::new(Self {
            model,
            mechanism,
            config,
            motors,
            standing,
        }))
    }

    /// Motor positions of a kinematic state, in motor order (e.g. the standing targets).
    pub fn motor_positions(&self, state: &KinematicState) -> Vec<f64> {
        self.motors
            .state_index
            .iter()
            .map(|&s| state.q[s])
            .collect()
    }

    /// Observation length.
    pub fn observation_dim(&self) -> usize {
        observation_dim(&self.model)
    }

    /// Action length (number of motors).
    pub fn action_dim(&self) -> usize {
        self.motors.len()
    }
}

/// One simulated robot.
pub struct DigitEnv {
    shared: Arc<SimShared>,
    world: DigitWorld,
    rng: ChaCha8Rng,
    /// A separate stream for observation noise, so observing never changes the dynamics.
    obs_rng: ChaCha8Rng,
    state: KinematicState,
    poses: Vec<Isometry3<f64>>,
    targets: Vec<f64>,
    noisy_targets: Vec<f64>,
    /// Motor target velocities of the next steps (feed-forward; zero unless set).
    target_velocities: Vec<f64>,
    physics: EpisodePhysics,
    /// The randomisation in force (the configuration's unless set, e.g. by a curriculum).
    randomization: DomainRandomization,
    /// Whether the world's masses are scaled (restored when randomisation is turned off).
    masses_scaled: bool,
    episode_steps: usize,
    counters: EnvCounters,
}

impl DigitEnv {
    /// Builds an environment standing in the standing pose; `seed` fixes every random draw.
    pub fn new(shared: Arc<SimShared>, seed: u64) -> Result<Self, SimError> {
        let poses = shared.model.forward_kinematics(&shared.standing);
        let world = DigitWorld::build(&shared.mechanism, &poses, &shared.config)?;
        let n_bodies = world.bodies.len();
        let targets = shared.motor_positions(&shared.standing);
        let mut env = Self {
            state: shared.standing.clone(),
            poses,
            noisy_targets: targets.clone(),
            target_velocities: vec![0.0; targets.len()],
            targets,
            physics: EpisodePhysics {
                gravity: [0.0, 0.0, -shared.config.gravity],
                friction: shared.config.friction,
                mass_scales: vec![1.0; n_bodies],
            },
            randomization: shared.config.randomization.clone(),
            masses_scaled: false,
            world,
            rng: ChaCha8Rng::seed_from_u64(seed),
            obs_rng: {
                let mut r = ChaCha8Rng::seed_from_u64(seed);
                r.set_stream(1);
                r
            },
            episode_steps: 0,
            counters: EnvCounters::default(),
            shared,
        };
        let standing = env.shared.standing.clone();
        env.reset_to(&standing)?;
        Ok(env)
    }

    /// The shared model and settings.
    pub fn shared(&self) -> &Arc<SimShared> {
        &self.shared
    }

    /// The rapier world (read access, e.g. for loop errors or custom forces).
    pub fn world(&self) -> &DigitWorld {
        &self.world
    }

    /// Mutable access to the rapier world (for external forces).
    pub fn world_mut(&mut self) -> &mut DigitWorld {
        &mut self.world
    }

    /// The kinematic state read back after the last step or reset.
    pub fn state(&self) -> &KinematicState {
        &self.state
    }

    /// World poses of all links for [`DigitEnv::state`] (from `robot_model`'s kinematics).
    pub fn link_poses(&self) -> &[Isometry3<f64>] {
        &self.poses
    }

    /// The motor targets currently applied (before action noise).
    pub fn targets(&self) -> &[f64] {
        &self.targets
    }

    /// Counters of episodes, falls and blow-ups.
    pub fn counters(&self) -> EnvCounters {
        self.counters
    }

    /// Control steps taken in this episode.
    pub fn episode_steps(&self) -> usize {
        self.episode_steps
    }

    /// This episode's randomised physics.
    pub fn episode_physics(&self) -> &EpisodePhysics {
        &self.physics
    }

    /// The domain randomisation in force.
    pub fn randomization(&self) -> &DomainRandomization {
        &self.randomization
    }

    /// Sets the domain randomisation from the next step on (noise) and the next episode on
    /// (per-episode physics).
    pub fn set_randomization(&mut self, dr: DomainRandomization) {
        self.randomization = dr;
    }

    /// Sets this episode's gravity (m/s², world axes) in the simulation and in what the
    /// robot senses as level ([`DigitEnv::gravity_level`]); the next reset draws it anew.
    pub fn set_gravity(&mut self, g: [f64; 3]) {
        self.physics.gravity = g;
        self.world.set_gravity(g);
    }

    /// The environment's random generator (for reset-state sampling by the trainer).
    pub fn rng(&mut self) -> &mut ChaCha8Rng {
        &mut self.rng
    }

    /// Starts a new episode from the standing pose.
    pub fn reset(&mut self) -> Result<(), SimError> {
        let standing = self.shared.standing.clone();
        self.reset_to(&standing)
    }

    /// Starts a new episode from any kinematic state (pose and velocities), e.g. a reference
    /// motion frame; draws this episode's randomised physics. Motor targets are set to the
    /// state's motor positions.
    pub fn reset_to(&mut self, state: &KinematicState) -> Result<(), SimError> {
        let model = &self.shared.model;
        if state.q.len() != model.dof() || state.qd.len() != model.dof() {
            return Err(SimError::Dimension {
                what: "kinematic state joints",
                expected: model.dof(),
                got: state.q.len(),
            });
        }
        let cfg = &self.shared.config;
        self.physics = EpisodePhysics::sample(
            &self.randomization,
            cfg.gravity,
            cfg.friction,
            self.world.bodies.len(),
            &mut self.rng,
        );
        self.world.set_gravity(self.physics.gravity);
        self.world.set_friction(self.physics.friction);
        let scaled = self.randomization.mass_scale_range.is_some();
        if scaled || self.masses_scaled || self.counters.episodes == 0 {
            self.world.set_mass_scales(&self.physics.mass_scales);
            self.masses_scaled = scaled;
        }
        let poses = model.forward_kinematics(state);
        let twists = link_twists(model, state, &poses);
        self.world
            .set_link_states(&self.shared.mechanism, &poses, &twists);
        self.targets = self.shared.motor_positions(state);
        self.world
            .set_motor_targets(&self.shared.motors, &self.targets)?;
        self.target_velocities.fill(0.0);
        self.world
            .set_motor_velocities(&self.shared.motors, &self.target_velocities);
        self.world.clear_forces();
        self.state = state.clone();
        self.poses = poses;
        self.episode_steps = 0;
        self.counters.episodes += 1;
        Ok(())
    }

    /// Motor target velocities (rad/s, motor order) for the following control steps, the PD
    /// law's feed-forward (reset to zero at every episode start).
    pub fn set_target_velocities(&mut self, velocities: &[f64]) -> Result<(), SimError> {
        if velocities.len() != self.target_velocities.len() {
            return Err(SimError::Dimension {
                what: "motor target velocities",
                expected: self.target_velocities.len(),
                got: velocities.len(),
            });
        }
        self.target_velocities.copy_from_slice(velocities);
        self.world
            .set_motor_velocities(&self.shared.motors, &self.target_velocities);
        Ok(())
    }

    /// Replaces the external wrench on the pelvis (world force in N at its centre of mass,
    /// torque in N·m); it acts until replaced or the episode is reset.
    pub fn set_root_wrench(&mut self, force: Vector3<f64>, torque: Vector3<f64>) {
        let root = self.shared.mechanism.root;
        self.world.clear_forces();
        self.world.add_force(root, force);
        self.world.add_torque(root, torque);
    }

    /// One physics step (dt) with the current motor targets; returns false if the
    /// simulation is no longer sane (non-finite or absurd velocities).
    pub fn step_physics(&mut self) -> bool {
        self.world.step();
        self.counters.physics_steps += 1;
        let t = &self.shared.config.termination;
        self.world
            .bodies_sane(t.max_linear_speed, t.max_angular_speed)
    }

    /// One control step: sets the motor targets (with action noise when configured), runs
    /// `control_decimation` physics steps, reads the state back and checks for a fall or a
    /// blow-up. The caller resets the episode when the outcome is done.
    pub fn step(&mut self, targets: &[f64]) -> Result<StepOutcome, SimError> {
        if targets.len() != self.targets.len() {
            return Err(SimError::Dimension {
                what: "action",
                expected: self.targets.len(),
                got: targets.len(),
            });
        }
        self.targets.copy_from_slice(targets);
        self.noisy_targets.copy_from_slice(targets);
        add_noise(
            &mut self.noisy_targets,
            self.randomization.action_noise,
            &mut self.rng,
        );
        self.world
            .set_motor_targets(&self.shared.motors, &self.noisy_targets)?;
        let mut sane = true;
        for _ in 0..self.shared.config.control_decimation {
            if !self.step_physics() {
                sane = false;
                break;
            }
        }
        self.episode_steps += 1;
        let mut out = StepOutcome::default();
        if sane {
            self.read_state();
            let t = &self.shared.config.termination;
            sane = self.world.max_loop_error() <= t.max_joint_error
                && self
                    .state
                    .q
                    .iter()
                    .chain(&self.state.qd)
                    .all(|v| v.is_finite());
            if sane {
                out.fell = self.has_fallen();
            }
        }
        out.blew_up = !sane;
        let max_steps = self.shared.config.termination.max_episode_steps;
        out.truncated =
            !out.fell && !out.blew_up && max_steps > 0 && self.episode_steps >= max_steps;
        if out.fell {
            self.counters.falls += 1;
        }
        if out.blew_up {
            self.counters.blow_ups += 1;
        }
        Ok(out)
    }

    /// Reads the kinematic state back from the bodies (root from the base body, joint angles
    /// from relative body poses) and refreshes the link poses.
    pub fn read_state(&mut self) {
        let mech = &self.shared.mechanism;
        let root = mech.root;
        self.state.root_pose = self.world.link_pose(root);
        let tw = self.world.link_twist(root);
        self.state.root_linear_velocity = tw.linear;
        self.state.root_angular_velocity = tw.angular;
        self.world
            .read_joints(mech, &mut self.state.q, &mut self.state.qd);
        self.poses = self.shared.model.forward_kinematics(&self.state);
    }

    /// Whether the pelvis is below the height limit or tilted beyond the tilt limit.
    pub fn has_fallen(&self) -> bool {
        let t = &self.shared.config.termination;
        let root = &self.state.root_pose;
        let up = root.rotation * Vector3::z();
        root.translation.z < t.min_pelvis_height || up.z < t.max_tilt.cos()
    }

    /// The observation of the current state (`robot_model`'s function), with observation
    /// noise when configured.
    pub fn observe_into(&mut self, out: &mut [f64]) {
        let level = self.gravity_level();
        observe_from_poses(&self.shared.model, &self.state, &self.poses, &level, out);
        add_noise(out, self.randomization.observation_noise, &mut self.obs_rng);
    }

    /// The rotation from the world into the frame of this episode's gravity (identity unless
    /// gravity is randomised): what the robot's IMU senses as level.
    pub fn gravity_level(&self) -> UnitQuaternion<f64> {
        let g = self.physics.gravity;
        gravity_level(&Vector3::new(g[0], g[1], g[2]))
    }

    /// Pelvis (root) height (m).
    pub fn pelvis_height(&self) -> f64 {
        self.state.root_pose.translation.z
    }

    /// The world pose of the root body straight from rapier (no readback needed).
    pub fn root_body_pose(&self) -> Isometry3<f64> {
        from_pose(self.world.physics.bodies[self.world.bodies[self.world.root_body]].position())
    }
}

/// Twist of every link for a state, through `robot_model`'s frame Jacobians.
pub fn link_twists(
    model: &RobotModel,
    state: &KinematicState,
    poses: &[Isometry3<f64>],
) -> Vec<LinkTwist> {
    let v = state.generalized_velocity();
    (0..model.links().len())
        .map(|l| {
            let p = Point3::from(poses[l].translation.vector);
            let tw = model.point_jacobian_from_poses(poses, l, &p) * &v;
            LinkTwist {
                linear: Vector3::new(tw[0], tw[1], tw[2]),
                angular: Vector3::new(tw[3], tw[4], tw[5]),
            }
        })
        .collect()
}
