//! Crank linkages solved in joint coordinates ([`crate::RodModel::Coupled`]).
//!
//! Digit's toe motors turn cranks on the tarsus; two rods from the cranks to the foot set toe
//! pitch and roll. Instead of simulating the cranks and rods as bodies, the coupled model
//! drives the passive joints they move (toe pitch, toe roll) directly and solves the loop
//! equations `|crank anchor(a) − foot anchor(p)| = rod length` here, in the frame of the link
//! both chains start from (the tarsus): motor targets `a*` become passive-joint targets `p*`
//! ([`CrankLinkage::passive_from_motors`]), and the simulated passive joints are read back
//! as motor angles ([`CrankLinkage::motors_from_passive`]), so the motor interface and the
//! observation are the same as with rod bodies.

use nalgebra::{DMatrix, DVector, Isometry3, Point3, Unit, Vector3};

/// One crank of a linkage: a motor joint on the base link and the rod from its crank to the
/// output link.
#[derive(Clone, Debug)]
pub struct CrankRod {
    /// Motor index (action order).
    pub motor: usize,
    /// Kinematic-state slot of the motor joint.
    pub motor_slot: usize,
    /// Motor joint frame in the base link (the URDF origin).
    pub origin: Isometry3<f64>,
    /// Motor axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Motor position limits (rad).
    pub limits: (f64, f64),
    /// Rod end on the crank link, in its frame.
    pub anchor_crank: Point3<f64>,
    /// Rod end on the output link, in its frame.
    pub anchor_output: Point3<f64>,
    /// Rod length (m).
    pub length: f64,
    /// Motor torque limit (N·m).
    pub effort: f64,
    /// Motor joint damping (N·m·s/rad).
    pub damping: f64,
}

/// One passive joint on the chain from the base link to the output link.
#[derive(Clone, Debug)]
pub struct LinkagePassive {
    /// Index into `Mechanism::joints` (kept up to date when joints are removed).
    pub joint: usize,
    /// Kinematic-state slot.
    pub slot: usize,
    /// Joint frame in its parent link.
    pub origin: Isometry3<f64>,
    /// Axis in the joint frame.
    pub axis: Unit<Vector3<f64>>,
    /// Position limits (rad).
    pub limits: (f64, f64),
}

/// Cranks on one base link whose rods all end on one output link, moving the chain of
/// passive joints between the two (as many cranks as passive joints).
#[derive(Clone, Debug)]
pub struct CrankLinkage {
    /// Name (the output link's).
    pub name: String,
    /// The link carrying the motor joints and the first passive joint.
    pub base: usize,
    /// The link the rods end on.
    pub output: usize,
    /// The cranks.
    pub rods: Vec<CrankRod>,
    /// The passive joints, from the base outwards.
    pub passive: Vec<LinkagePassive>,
    /// Passive joint angles at the standing pose (the first warm start).
    pub rest_passive: Vec<f64>,
}

/// Newton iterations before a solve gives up (it converges in 2–4 from a warm start).
const MAX_ITERATIONS: usize = 30;
/// Loop residual (m) at which a solve has converged.
const TOLERANCE: f64 = 1e-10;
/// Finite-difference step for the Jacobians (rad).
const EPS: f64 = 1e-7;

impl CrankLinkage {
    /// Number of cranks (= passive joints).
    pub fn len(&self) -> usize {
        self.rods.len()
    }

    /// Whether the linkage has no cranks.
    pub fn is_empty(&self) -> bool {
        self.rods.is_empty()
    }

    fn output_pose(&self, p: &[f64]) -> Isometry3<f64> {
        self.passive
            .iter()
            .zip(p)
            .fold(Isometry3::identity(), |pose, (j, &q)| {
                pose * j.origin * Isometry3::rotation(j.axis.into_inner() * q)
            })
    }

    fn residual(&self, i: usize, a: f64, output: &Isometry3<f64>) -> f64 {
        let r = &self.rods[i];
        let crank = r.origin * Isometry3::rotation(r.axis.into_inner() * a) * r.anchor_crank;
        let far = output * r.anchor_output;
        (crank - far).norm() - r.length
    }

    /// Loop residuals (m), one per rod, for motor angles `a` and passive angles `p`.
    pub fn residuals(&self, a: &[f64], p: &[f64]) -> DVector<f64> {
        let out = self.output_pose(p);
        DVector::from_fn(self.len(), |i, _| self.residual(i, a[i], &out))
    }

    /// ∂residuals/∂p (rods × passive joints), by central differences.
    fn passive_jacobian(&self, a: &[f64], p: &[f64]) -> DMatrix<f64> {
        let mut jac = DMatrix::zeros(self.len(), self.len());
        let mut pp = p.to_vec();
        for k in 0..self.len() {
            pp[k] = p[k] + EPS;
            let hi = self.residuals(a, &pp);
            pp[k] = p[k] - EPS;
            let lo = self.residuals(a, &pp);
            pp[k] = p[k];
            jac.set_column(k, &((hi - lo) / (2.0 * EPS)));
        }
        jac
    }

    /// Diagonal of ∂residuals/∂a (each residual depends on its own crank only).
    fn motor_derivatives(&self, a: &[f64], p: &[f64]) -> Vec<f64> {
        let out = self.output_pose(p);
        (0..self.len())
            .map(|i| {
                (self.residual(i, a[i] + EPS, &out) - self.residual(i, a[i] - EPS, &out))
                    / (2.0 * EPS)
            })
            .collect()
    }

    /// Passive joint angles that close the loops for motor angles `a`; `p` holds the warm
    /// start (e.g. the last solution) and receives the result. Returns the largest residual
    /// left (m); the caller decides whether that is acceptable.
    pub fn passive_from_motors(&self, a: &[f64], p: &mut [f64]) -> f64 {
        let mut err = f64::INFINITY;
        for _ in 0..MAX_ITERATIONS {
            let r = self.residuals(a, p);
            err = r.amax();
            if err < TOLERANCE {
                break;
            }
            let Some(step) = self.passive_jacobian(a, p).lu().solve(&r) else {
                break;
            };
            for (q, s) in p.iter_mut().zip(step.iter()) {
                // A bounded step keeps Newton on the branch of the warm start.
                *q -= s.clamp(-0.2, 0.2);
            }
        }
        err
    }

    /// Motor angles that close the loops for passive angles `p` (each crank on its own,
    /// 1-D Newton); `a` holds the warm start and receives the result. Returns the largest
    /// residual left (m).
    pub fn motors_from_passive(&self, p: &[f64], a: &mut [f64]) -> f64 {
        let out = self.output_pose(p);
        let mut err: f64 = 0.0;
        for (i, ai) in a.iter_mut().enumerate() {
            let mut r = self.residual(i, *ai, &out);
            for _ in 0..MAX_ITERATIONS {
                if r.abs() < TOLERANCE {
                    break;
                }
                let d = (self.residual(i, *ai + EPS, &out) - self.residual(i, *ai - EPS, &out))
                    / (2.0 * EPS);
                if d.abs() < 1e-9 {
                    break;
                }
                *ai -= (r / d).clamp(-0.2, 0.2);
                r = self.residual(i, *ai, &out);
            }
            err = err.max(r.abs());
        }
        err
    }

    /// ∂a/∂p (cranks × passive joints) at a closed configuration: motor velocities are
    /// `G ṗ`, and a motor-space stiffness `K` acts on the passive joints as `Gᵀ K G`.
    pub fn motor_jacobian(&self, a: &[f64], p: &[f64]) -> DMatrix<f64> {
        let jp = self.passive_jacobian(a, p);
        let da = self.motor_derivatives(a, p);
        // Along the loops dr = Ja da + Jp dp = 0, with Ja diagonal.
        DMatrix::from_fn(self.len(), self.len(), |i, k| {
            if da[i].abs() < 1e-12 {
                0.0
            } else {
                -jp[(i, k)] / da[i]
            }
        })
    }
}
