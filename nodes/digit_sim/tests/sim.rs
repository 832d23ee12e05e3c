//! Behaviour of the Digit simulation: standing, pushes, random actions, determinism, reset
//! and readback, loop closure, batching, randomisation, fall and blow-up handling.

use std::sync::Arc;

use digit_sim::scenarios::{StandOptions, stand};
use digit_sim::{
    Articulation, BatchEnv, DigitEnv, DomainRandomization, NoHooks, RodModel, SimConfig, SimShared,
    SolverConfig,
};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_model::{KinematicState, RobotModel};

fn shared(cfg: SimConfig) -> Arc<SimShared> {
    SimShared::new(RobotModel::digit(), cfg).expect("digit simulates")
}

#[test]
fn stands_ten_seconds() {
    let r = stand(
        shared(SimConfig::default()),
        &StandOptions {
            seconds: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!r.fell && !r.nan, "{r:?}");
    assert!(
        r.pelvis_drop_m < 0.05,
        "pelvis dropped {} m",
        r.pelvis_drop_m
    );
    assert!(
        r.max_loop_error_m < 1e-3,
        "loop error {} m",
        r.max_loop_error_m
    );
    assert!(
        r.max_joint_error_m < 2e-3,
        "hinge error {} m",
        r.max_joint_error_m
    );
}

#[test]
fn stands_with_the_rods_as_distance_springs() {
    // Springs need more solver work than the coupled default (measured: 3 × 5 holds pushes).
    let cfg = SimConfig {
        rods: RodModel::DistanceSpring {
            stiffness: 1e6,
            damping: 2e3,
        },
        solver: SolverConfig {
            num_solver_iterations: 3,
            num_internal_pgs_iterations: 5,
            ..SolverConfig::default()
        },
        ..SimConfig::default()
    };
    let s = shared(cfg);
    let r = stand(
        s.clone(),
        &StandOptions {
            seconds: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!r.fell && !r.nan, "{r:?}");
    assert!(r.pelvis_drop_m < 0.05, "{r:?}");
    // The spring stretches with the load: about a millimetre at 1e6 N/m.
    assert!(r.max_loop_error_m < 3e-3, "{r:?}");
    // And there are no rod bodies: one body per link group only.
    let env = DigitEnv::new(s, 0).unwrap();
    assert!(env.world().rods.iter().all(|r| r.body.is_none()));
}

#[test]
fn survives_a_100_newton_push() {
    let opts = StandOptions {
        seconds: 6.0,
        push_newtons: 100.0,
        ..Default::default()
    };
    let r = stand(shared(SimConfig::default()), &opts).unwrap();
    assert!(!r.fell && !r.nan, "{r:?}");
    assert!(r.pelvis_drop_m < 0.05, "{r:?}");
}

#[test]
fn a_hard_push_is_detected_as_a_fall() {
    let opts = StandOptions {
        seconds: 4.0,
        push_newtons: 2000.0,
        ..Default::default()
    };
    let r = stand(shared(SimConfig::default()), &opts).unwrap();
    assert!(r.fell, "{r:?}");
}

fn random_targets(sh: &SimShared, rng: &mut ChaCha8Rng, spread: f64) -> Vec<f64> {
    let stand = sh.motor_positions(&sh.standing);
    stand
        .iter()
        .map(|s| s + spread * rng.random_range(-1.0..1.0))
        .collect()
}

#[test]
fn random_actions_never_produce_nan() {
    let sh = shared(SimConfig::default());
    let mut env = DigitEnv::new(sh.clone(), 7).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut obs = vec![0.0; sh.observation_dim()];
    let mut control_steps = 0;
    while env.counters().physics_steps < 10_000 {
        // Full-range random targets: falls and blow-ups are expected and must be handled.
        let a = random_targets(&sh, &mut rng, 1.5);
        let out = env.step(&a).unwrap();
        control_steps += 1;
        if out.done() {
            env.reset().unwrap();
        }
        env.observe_into(&mut obs);
        assert!(
            obs.iter().all(|v| v.is_finite()),
            "non-finite observation after {control_steps} steps"
        );
        assert!(env.state().q.iter().all(|v| v.is_finite()));
    }
    let c = env.counters();
    eprintln!("random actions: {c:?}");
    assert!(c.episodes >= 1 && c.physics_steps >= 10_000, "{c:?}");
    // NaN targets are replaced, not passed to the solver.
    let mut a = sh.motor_positions(&sh.standing);
    a[0] = f64::NAN;
    env.step(&a).unwrap();
    assert!(env.state().q.iter().all(|v| v.is_finite()));
}

fn run_episode(seed: u64, dr: DomainRandomization) -> (Vec<KinematicState>, Vec<Vec<f64>>) {
    let cfg = SimConfig {
        randomization: dr,
        ..Default::default()
    };
    let sh = shared(cfg);
    let mut env = DigitEnv::new(sh.clone(), seed).unwrap();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut states = Vec::new();
    let mut observations = Vec::new();
    for _ in 0..60 {
        let a = random_targets(&sh, &mut rng, 0.1);
        if env.step(&a).unwrap().done() {
            env.reset().unwrap();
        }
        let mut o = vec![0.0; sh.observation_dim()];
        env.observe_into(&mut o);
        states.push(env.state().clone());
        observations.push(o);
    }
    (states, observations)
}

#[test]
fn same_seed_same_run_bit_for_bit() {
    let a = run_episode(42, DomainRandomization::paper());
    let b = run_episode(42, DomainRandomization::paper());
    for (x, y) in a.0.iter().zip(&b.0) {
        assert_eq!(x.root_pose, y.root_pose);
        assert_eq!(
            x.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            y.q.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
        assert_eq!(
            x.qd.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            y.qd.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    assert_eq!(a.1, b.1);
    let c = run_episode(43, DomainRandomization::paper());
    assert_ne!(a.1, c.1, "another seed gives another run");
}

#[test]
fn reset_to_a_state_reads_back_the_same_state() {
    reset_reads_back(SimConfig::default());
}

#[test]
fn the_multibody_digit_resets_and_reads_back_the_same_state() {
    reset_reads_back(SimConfig {
        articulation: Articulation::Multibody,
        ..SimConfig::default()
    });
}

/// A random state of the coupled Digit: motors off the standing pose, random velocities, the
/// loops closed, the root moving in the air.
fn random_state(sh: &SimShared) -> KinematicState {
    let model = &sh.model;
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut s = sh.standing.clone();
    for &m in model.motors() {
        s.q[m] += rng.random_range(-0.2..0.2);
    }
    for qd in &mut s.qd {
        *qd = rng.random_range(-1.0..1.0);
    }
    // Locked springs read back at rest; keep them there.
    for &(slot, rest) in &sh.mechanism.locked {
        s.q[slot] = rest;
        s.qd[slot] = 0.0;
    }
    model.close_loops(&mut s).expect("loops close");
    // The loop-solved joints move with the motors: their velocities from a small step of the
    // closed loops (the coupled linkages read the toe motors back from them).
    let h = 1e-6;
    let mut ahead = s.clone();
    for j in 0..model.dof() {
        ahead.q[j] += h * s.qd[j];
    }
    model.close_loops(&mut ahead).expect("loops close");
    for &j in model.solved_joints() {
        s.qd[j] = (ahead.q[j] - s.q[j]) / h;
    }
    s.root_pose =
        nalgebra::Isometry3::new(Vector3::new(0.3, -0.2, 1.1), Vector3::new(0.1, -0.05, 0.7));
    s.root_linear_velocity = Vector3::new(0.4, -0.3, 0.2);
    s.root_angular_velocity = Vector3::new(-0.5, 0.2, 0.8);
    s
}

/// `reset_to` a random state, then reading it back, gives that state.
fn reset_reads_back(cfg: SimConfig) {
    let sh = shared(cfg);
    let model = &sh.model;
    let s = random_state(&sh);
    let mut env = DigitEnv::new(sh.clone(), 0).unwrap();
    env.reset_to(&s).unwrap();
    env.read_state();
    let r = env.state();
    let tol = 2e-5; // rapier stores f32
    assert!((r.root_pose.translation.vector - s.root_pose.translation.vector).norm() < tol);
    assert!(r.root_pose.rotation.angle_to(&s.root_pose.rotation) < tol);
    assert!((r.root_linear_velocity - s.root_linear_velocity).norm() < 1e-4);
    assert!((r.root_angular_velocity - s.root_angular_velocity).norm() < 1e-4);
    for j in 0..model.dof() {
        assert!(
            (r.q[j] - s.q[j]).abs() < 1e-4,
            "{}: {} vs {}",
            model.joint(j).name,
            r.q[j],
            s.q[j]
        );
        assert!(
            (r.qd[j] - s.qd[j]).abs() < 1e-3,
            "{}: {} vs {}",
            model.joint(j).name,
            r.qd[j],
            s.qd[j]
        );
    }
    assert!(env.world().max_loop_error() < 1e-4);
}

#[test]
fn the_multibody_digit_stands_with_exact_hinges_and_moves_like_the_impulse_one() {
    let multibody = SimConfig {
        articulation: Articulation::Multibody,
        ..SimConfig::training()
    };
    let r = stand(
        shared(multibody.clone()),
        &StandOptions {
            seconds: 4.0,
            push_newtons: 100.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!r.fell && !r.nan, "{r:?}");
    // Reduced coordinates: the hinges cannot open (impulse joints: ~1 mm on this model).
    assert!(
        r.max_joint_error_m < 1e-4,
        "hinge error {} m",
        r.max_joint_error_m
    );
    // From the same moving state, a tenth of a second of both formulations: the multibody
    // carried the root's and the joints' velocities over from the reset (a lost root velocity
    // would put it 5 cm off; the two formulations' internal dynamics differ by about 1 cm).
    let root_after = |cfg: SimConfig| {
        let sh = shared(cfg);
        let s = random_state(&sh);
        let mut env = DigitEnv::new(sh.clone(), 0).unwrap();
        env.reset_to(&s).unwrap();
        let targets = sh.motor_positions(&s);
        for _ in 0..5 {
            env.step(&targets).unwrap();
        }
        (
            s.root_pose.translation.vector,
            env.state().root_pose.translation.vector,
        )
    };
    let (start, impulse) = root_after(SimConfig::training());
    let (_, reduced) = root_after(multibody);
    assert!(
        (impulse - start).norm() > 0.04,
        "the root moved {:?}",
        impulse - start
    );
    assert!(
        (reduced - impulse).norm() < 0.02,
        "multibody {reduced:?} vs impulse joints {impulse:?}"
    );
}

#[test]
fn batch_matches_single_environments_on_two_threads() {
    let sh = shared(SimConfig {
        randomization: DomainRandomization::paper(),
        ..Default::default()
    });
    let n = 3;
    let mut batch = BatchEnv::new(sh.clone(), n, 9, 2).unwrap();
    let mut singles: Vec<DigitEnv> = (0..n)
        .map(|i| DigitEnv::new(sh.clone(), digit_sim::batch::env_seed(9, i)).unwrap())
        .collect();
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let dim = sh.observation_dim();
    for (i, env) in singles.iter_mut().enumerate() {
        let mut o = vec![0.0; dim];
        env.observe_into(&mut o);
        assert_eq!(&batch.last().observations[i * dim..(i + 1) * dim], &o[..]);
    }
    for _ in 0..20 {
        let actions: Vec<Vec<f64>> = (0..n).map(|_| random_targets(&sh, &mut rng, 0.1)).collect();
        let flat: Vec<f64> = actions.concat();
        let out = batch.step(&flat, &NoHooks).unwrap().clone();
        assert_eq!(out.observations.len(), n * dim);
        for (i, env) in singles.iter_mut().enumerate() {
            let o = env.step(&actions[i]).unwrap();
            let mut term = vec![0.0; dim];
            env.observe_into(&mut term);
            assert_eq!(out.states[i], *env.state());
            assert_eq!(
                &out.terminal_observations[i * dim..(i + 1) * dim],
                &term[..]
            );
            assert_eq!(out.done[i], o.done());
            if o.done() {
                env.reset().unwrap();
                let mut fresh = vec![0.0; dim];
                env.observe_into(&mut fresh);
                assert_eq!(&out.observations[i * dim..(i + 1) * dim], &fresh[..]);
            }
        }
    }
    assert!(
        batch.step(&[0.0; 3], &NoHooks).is_err(),
        "wrong action length is an error"
    );
}

#[test]
fn randomisation_draws_gravity_friction_and_noise() {
    let cfg = SimConfig {
        randomization: DomainRandomization::paper(),
        ..Default::default()
    };
    let sh = shared(cfg);
    let mut env = DigitEnv::new(sh.clone(), 11).unwrap();
    let g0 = env.episode_physics().gravity;
    let f0 = env.episode_physics().friction;
    env.reset().unwrap();
    assert_ne!(g0, env.episode_physics().gravity);
    assert_ne!(f0, env.episode_physics().friction);
    let (lo, hi) = sh.config.randomization.friction_range.unwrap();
    assert!((lo..hi).contains(&env.episode_physics().friction));
    let mut a = vec![0.0; sh.observation_dim()];
    let mut b = vec![0.0; sh.observation_dim()];
    env.observe_into(&mut a);
    env.observe_into(&mut b);
    let diff: f64 = a.iter().zip(&b).map(|(x, y)| (x - y).powi(2)).sum::<f64>() / a.len() as f64;
    // Two noisy copies differ by sqrt(2)·σ per entry.
    assert!(
        (diff.sqrt() - 0.02 * 2f64.sqrt()).abs() < 0.01,
        "rms difference {}",
        diff.sqrt()
    );
    // Off by default: observations are exact.
    let sh0 = shared(SimConfig::default());
    let mut e0 = DigitEnv::new(sh0.clone(), 11).unwrap();
    e0.observe_into(&mut a);
    e0.observe_into(&mut b);
    assert_eq!(a, b);
    assert_eq!(a, robot_model::observe(&sh0.model, e0.state()));
}

#[test]
fn a_blow_up_is_counted_and_reset() {
    let sh = shared(SimConfig::default());
    let mut env = DigitEnv::new(sh.clone(), 0).unwrap();
    let mut s = sh.standing.clone();
    s.root_linear_velocity = Vector3::new(500.0, 0.0, 0.0);
    env.reset_to(&s).unwrap();
    let out = env.step(&sh.motor_positions(&sh.standing)).unwrap();
    assert!(out.blew_up && out.done(), "{out:?}");
    assert_eq!(env.counters().blow_ups, 1);
    env.reset().unwrap();
    let out = env.step(&sh.motor_positions(&sh.standing)).unwrap();
    assert!(!out.done(), "{out:?}");
}

#[test]
fn randomisation_scales_down_and_turns_off_per_environment() {
    let paper = DomainRandomization::paper();
    assert_eq!(paper.scaled(1.0), paper);
    let half = paper.scaled(0.5);
    assert_eq!(half.gravity_noise, 0.2);
    assert_eq!(half.friction_range, Some((0.85, 1.15)));
    let none = paper.scaled(0.0);
    assert_eq!(none.gravity_noise, 0.0);
    assert_eq!(none.friction_range, Some((1.0, 1.0)));
    let cfg = SimConfig {
        randomization: paper,
        ..Default::default()
    };
    let sh = shared(cfg);
    let mut env = DigitEnv::new(sh.clone(), 3).unwrap();
    env.reset().unwrap();
    assert!(env.episode_physics().mass_scales.iter().any(|&m| m != 1.0));
    env.set_randomization(DomainRandomization::off());
    env.reset().unwrap();
    let p = env.episode_physics();
    assert_eq!(p.gravity, [0.0, 0.0, -sh.config.gravity]);
    assert!(p.mass_scales.iter().all(|&m| m == 1.0));
    let mut a = vec![0.0; sh.observation_dim()];
    env.observe_into(&mut a);
    assert_eq!(a, robot_model::observe(&sh.model, env.state()));
}

#[test]
fn the_fixed_standing_pose_holds_a_gentle_sideways_slope_and_not_a_steep_one() {
    // The randomised gravity of the paper (σ 0.4 m/s² per axis) tilts it by 2.3° (1σ)
    // sideways: a policy has to lean into the larger tilts, the standing targets alone do not.
    let on_slope = |deg: f64| {
        stand(
            shared(SimConfig::training()),
            &StandOptions {
                seconds: 5.0,
                lateral_tilt_deg: deg,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let gentle = on_slope(2.0);
    assert!(!gentle.fell, "{gentle:?}");
    let steep = on_slope(6.0);
    assert!(steep.fell && steep.fell_at_s.is_some(), "{steep:?}");
}
