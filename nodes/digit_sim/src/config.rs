//! Simulation settings: time step, solver, physical model choices, PD gains, termination.

use serde::{Deserialize, Serialize};

use crate::randomization::DomainRandomization;

/// Constraint-solver settings for rapier (see `rapier3d::dynamics::IntegrationParameters`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SolverConfig {
    /// Solver iterations per step; rapier treats them as substeps (cost is per substep).
    pub num_solver_iterations: usize,
    /// Projected Gauss–Seidel iterations inside each substep.
    pub num_internal_pgs_iterations: usize,
    /// Stabilisation (position-bias) iterations inside each substep.
    pub num_internal_stabilization_iterations: usize,
    /// Re-apply last step's joint impulses as the initial guess (helps stiff chains).
    pub warmstart_joints: bool,
}

impl Default for SolverConfig {
    fn default() -> Self {
        // Chosen by measurement, see the crate README.
        Self {
            num_solver_iterations: 2,
            num_internal_pgs_iterations: 4,
            num_internal_stabilization_iterations: 0,
            warmstart_joints: false,
        }
    }
}

/// PD gains of one motor group.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Gains {
    /// Position gain (N·m/rad).
    pub kp: f64,
    /// Velocity gain (N·m·s/rad).
    pub kd: f64,
}

/// PD gains by motor, chosen by the first matching name fragment.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct PdConfig {
    /// `(name fragment, gains)`: the first fragment found in a motor's name gives its gains.
    pub by_name: Vec<(String, Gains)>,
    /// Gains of motors that match no fragment.
    pub default: Gains,
}

impl Default for PdConfig {
    fn default() -> Self {
        let g = |kp: f64, kd: f64| Gains { kp, kd };
        Self {
            by_name: vec![
                ("hip_roll".into(), g(1000.0, 30.0)),
                ("hip_yaw".into(), g(600.0, 20.0)),
                ("hip_pitch".into(), g(2000.0, 60.0)),
                // The knee also carries the tarsus through the achilles rod (1:1), so it
                // needs a stiffer servo than the other leg joints: with rod bodies at 3
                // substeps, kp 4000 doubled the standing sag after a push and kp 2000 fell.
                ("knee".into(), g(8000.0, 300.0)),
                ("toe".into(), g(2000.0, 20.0)),
                ("shoulder".into(), g(150.0, 8.0)),
                ("elbow".into(), g(150.0, 8.0)),
            ],
            default: g(300.0, 10.0),
        }
    }
}

impl PdConfig {
    /// Gains for a motor by name.
    pub fn gains_for(&self, motor: &str) -> Gains {
        self.by_name
            .iter()
            .find(|(frag, _)| motor.contains(frag.as_str()))
            .map(|(_, g)| *g)
            .unwrap_or(self.default)
    }
}

/// Where the PD law is evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PdMode {
    /// Inside rapier's solver as implicit force-based joint motors (every substep, stable at
    /// any gain, but motor joints take rapier's scalar constraint path).
    ImplicitMotor,
    /// As explicit joint torques computed once per physics step from the body states (the
    /// joints keep only locked axes and limits, which rapier solves four at a time with SIMD).
    ExplicitTorque,
}

/// How the passive springs (shin, heel spring) are modelled.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpringModel {
    /// A stiff implicit PD around zero deflection with the URDF stiffness.
    Pd,
    /// Locked at zero deflection (a rigid joint).
    Locked,
}

/// How the loop-closing rods (achilles, toe rods) are modelled.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RodModel {
    /// A rigid body with a ball joint at each end (six constraint rows and a body per rod).
    Bodies,
    /// A stiff implicit spring on the distance between the two anchors (one row, no body):
    /// the paper's IsaacGym model of the linkages as stiff virtual springs.
    DistanceSpring {
        /// N/m.
        stiffness: f64,
        /// N·s/m.
        damping: f64,
    },
    /// No rod bodies: each achilles rod (a parallelogram with the thigh and shin) becomes a
    /// lock on the relative rotation of the thigh and the tarsus (one row), and the toe cranks
    /// and rods become a linkage solved in joint coordinates that maps the toe motors onto
    /// the toe pitch and roll joints ([`crate::linkage`]). Ten fewer bodies and about a third
    /// fewer constraint rows than [`RodModel::Bodies`].
    Coupled,
}

/// How the tree joints are solved.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Articulation {
    /// Maximal coordinates: one rigid body per link group and an impulse joint per hinge
    /// (five locked rows and a motor row, solved every substep; hinges can drift).
    #[default]
    ImpulseJoints,
    /// Reduced coordinates: the tree as one rapier multibody whose coordinates are the
    /// floating base and the joint angles (hinges cannot drift); the loop-closing rows (the
    /// achilles angle locks) stay impulse joints between its links.
    Multibody,
}

/// When an episode ends.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct TerminationConfig {
    /// The robot has fallen when the pelvis is below this height (m).
    pub min_pelvis_height: f64,
    /// The robot has fallen when the pelvis z axis tilts more than this from vertical (rad).
    pub max_tilt: f64,
    /// The simulation has blown up when a body moves faster than this (m/s).
    pub max_linear_speed: f64,
    /// The simulation has blown up when a body spins faster than this (rad/s).
    pub max_angular_speed: f64,
    /// The simulation has blown up when a loop or joint opens wider than this (m).
    pub max_joint_error: f64,
    /// Episode length in control steps (0: no limit).
    pub max_episode_steps: usize,
}

impl Default for TerminationConfig {
    fn default() -> Self {
        Self {
            min_pelvis_height: 0.6,
            max_tilt: std::f64::consts::FRAC_PI_4,
            max_linear_speed: 50.0,
            max_angular_speed: 200.0,
            max_joint_error: 0.05,
            max_episode_steps: 500,
        }
    }
}

/// Everything that defines a simulated Digit besides the robot description.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimConfig {
    /// Physics time step (s).
    pub dt: f64,
    /// Physics steps per control step (policy action); 10 × 2 ms gives 50 Hz.
    pub control_decimation: usize,
    /// Solver settings.
    pub solver: SolverConfig,
    /// Motor PD gains.
    pub pd: PdConfig,
    /// Where the PD law is evaluated.
    pub pd_mode: PdMode,
    /// Enforce the URDF position limits of motor joints in the solver (one more constraint
    /// row per joint and substep; motor targets are clamped to the limits either way).
    pub motor_joint_limits: bool,
    /// Enforce the position limits of passive joints (tarsus, toe pitch and roll).
    pub passive_joint_limits: bool,
    /// Maximal or reduced coordinates for the tree joints.
    pub articulation: Articulation,
    /// Passive spring model.
    pub springs: SpringModel,
    /// Loop-closing rod model.
    pub rods: RodModel,
    /// Extra isotropic rotational inertia (kg·m²) added to the child body of every driven
    /// joint: impulse joints have no armature, and this stands in for the reflected rotor
    /// inertia while improving the solver's mass ratios.
    pub armature_inertia: f64,
    /// Use each motor's own armature (from the model) along its axis instead, when larger.
    pub use_model_armature: bool,
    /// Bodies lighter than this (kg) are simulated at this mass, for the solver's mass
    /// ratios: on Digit only the toe-pitch crosses (0.04 kg between the tarsus and the foot,
    /// whose toe-roll hinge drifted 1.4 mm at 2 substeps; 0.26 mm ballasted), +0.52 kg in all.
    pub min_body_mass: f64,
    /// Extra rotational inertia on rod bodies (kg·m²), for the same mass-ratio reason.
    pub rod_inertia: f64,
    /// Ground friction coefficient (before randomisation).
    pub friction: f64,
    /// Names of the links that get colliders (empty: the model's foot end-effectors).
    pub collider_links: Vec<String>,
    /// Gravity (m/s²) along −z before randomisation.
    pub gravity: f64,
    /// Termination thresholds.
    pub termination: TerminationConfig,
    /// Domain randomisation (off by default).
    pub randomization: DomainRandomization,
}

impl SimConfig {
    /// The simulation training runs on: larger physics steps than the driver's fine model
    /// ([`SimConfig::default`]), chosen by measurement against it (the crate README's sweep).
    pub fn training() -> Self {
        // 10 ms steps of 5 solver substeps at 50 Hz control: 2.4× the fine model's speed with
        // hinges within 1.3 mm, 5/5 pushes and the walk's playback within 1.4 cm of it.
        Self {
            dt: 0.01,
            control_decimation: 2,
            solver: SolverConfig {
                num_solver_iterations: 5,
                ..SolverConfig::default()
            },
            ..Self::default()
        }
    }
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt: 0.002,
            control_decimation: 10,
            solver: SolverConfig::default(),
            pd: PdConfig::default(),
            pd_mode: PdMode::ImplicitMotor,
            motor_joint_limits: false,
            passive_joint_limits: true,
            articulation: Articulation::default(),
            springs: SpringModel::Locked,
            rods: RodModel::Coupled,
            armature_inertia: 0.1,
            use_model_armature: false,
            min_body_mass: 0.3,
            rod_inertia: 0.002,
            friction: 1.0,
            collider_links: Vec::new(),
            gravity: 9.81,
            termination: TerminationConfig::default(),
            randomization: DomainRandomization::default(),
        }
    }
}
