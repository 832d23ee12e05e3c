//! The coupled rod model (`RodModel::Coupled`, the default): the toe linkage solved in joint
//! coordinates agrees with the robot model's loop solver, toe motor targets reach the motors
//! through it, the achilles rotation lock holds the loop, and rods that are not parallelograms
//! are refused. Also checks that the rod-body model it replaced still stands.

use std::sync::Arc;

use digit_sim::scenarios::{StandOptions, stand};
use digit_sim::{DigitEnv, RodModel, SimConfig, SimShared, SolverConfig};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robot_model::RobotModel;

fn coupled() -> Arc<SimShared> {
    SimShared::new(RobotModel::digit(), SimConfig::default()).expect("digit simulates")
}

#[test]
fn the_toe_linkage_agrees_with_the_model_loop_solver() {
    let sh = coupled();
    let model = &sh.model;
    assert_eq!(sh.mechanism.linkages.len(), 2, "one toe linkage per foot");
    assert_eq!(
        sh.mechanism.angle_locks.len(),
        2,
        "one achilles lock per leg"
    );
    assert!(sh.mechanism.rods.is_empty(), "no rod bodies left");
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for _ in 0..20 {
        let mut s = sh.standing.clone();
        for l in &sh.mechanism.linkages {
            for r in &l.rods {
                s.q[r.motor_slot] = rng.random_range(-0.4..0.4);
            }
        }
        model.close_loops(&mut s).expect("loops close");
        for l in &sh.mechanism.linkages {
            let a: Vec<f64> = l.rods.iter().map(|r| s.q[r.motor_slot]).collect();
            // Motors → passive joints, from the standing warm start.
            let mut p = l.rest_passive.clone();
            let err = l.passive_from_motors(&a, &mut p);
            assert!(err < 1e-9, "{}: residual {err}", l.name);
            for (j, pj) in l.passive.iter().zip(&p) {
                assert!(
                    (s.q[j.slot] - pj).abs() < 1e-7,
                    "{}: {} vs the model's {}",
                    model.joint(j.slot).name,
                    pj,
                    s.q[j.slot]
                );
            }
            // And back: passive joints → motors.
            let mut back = vec![0.0; a.len()];
            l.motors_from_passive(&p, &mut back);
            for (x, y) in a.iter().zip(&back) {
                assert!((x - y).abs() < 1e-7, "motor {x} read back as {y}");
            }
        }
    }
}

#[test]
fn toe_motor_targets_reach_the_motors_through_the_linkage() {
    let sh = coupled();
    let mut env = DigitEnv::new(sh.clone(), 0).unwrap();
    let names = &sh.mechanism.motor_names;
    let slot = |n: &str| names.iter().position(|m| m == n).unwrap();
    let (a, b) = (slot("left_toe_a"), slot("left_toe_b"));
    let mut targets = env.targets().to_vec();
    // Pitch the left toe a little (both motors the same way) and roll it (opposite ways).
    targets[a] += 0.10;
    targets[b] += 0.04;
    for _ in 0..50 {
        env.step(&targets).unwrap();
    }
    assert!(!env.has_fallen(), "stays up");
    let q = &env.state().q;
    let read = |m: usize| q[sh.motors.state_index[m]];
    // Stiff PD under the foot's load: within 0.02 rad of the targets after 1 s.
    for m in [a, b] {
        assert!(
            (read(m) - targets[m]).abs() < 0.02,
            "{}: target {} read back {}",
            names[m],
            targets[m],
            read(m)
        );
    }
    // The read-back motors and the simulated toe joints close the model's toe loops exactly;
    // the achilles loops are held by the solver's rotation lock.
    let residuals = sh.model.loop_residuals(env.state());
    for (l, r) in sh.model.loops().iter().zip(&residuals) {
        let tol = if l.name.contains("toe") { 1e-7 } else { 1e-3 };
        assert!(r.abs() < tol, "{}: {r} m", l.name);
    }
}

#[test]
fn a_rod_that_is_not_a_parallelogram_is_refused() {
    // Move the achilles rod's thigh end 3 cm up the thigh: still a loop, no longer a
    // parallelogram (the tarsus no longer keeps the thigh's orientation).
    let mut loops: serde_json::Value = serde_json::from_str(robot_model::DIGIT_LOOPS_JSON).unwrap();
    let rod = &mut loops["loops"][0];
    assert_eq!(rod["name"], "left_achilles_rod");
    let x = rod["point_a"][0].as_f64().unwrap();
    rod["point_a"][0] = (x - 0.03).into();
    let model = RobotModel::from_urdf_str(robot_model::DIGIT_URDF)
        .and_then(|m| m.with_loops_str(&loops.to_string()))
        .unwrap();
    let err = SimShared::new(model.clone(), SimConfig::default()).unwrap_err();
    let msg = err.to_string();
    assert!(
        msg.contains("left_achilles_rod") && msg.contains("not a parallelogram"),
        "{msg}"
    );
    // As rod bodies it still simulates.
    let bodies = SimConfig {
        rods: RodModel::Bodies,
        ..SimConfig::default()
    };
    assert!(SimShared::new(model, bodies).is_ok());
}

#[test]
fn stands_with_rod_bodies() {
    // The rod-body model (the default until the coupled model was measured) at the solver
    // settings it needs.
    let cfg = SimConfig {
        rods: RodModel::Bodies,
        solver: SolverConfig {
            num_solver_iterations: 3,
            num_internal_pgs_iterations: 4,
            ..SolverConfig::default()
        },
        ..SimConfig::default()
    };
    let r = stand(
        SimShared::new(RobotModel::digit(), cfg).unwrap(),
        &StandOptions {
            seconds: 10.0,
            push_newtons: 100.0,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(!r.fell && !r.nan, "{r:?}");
    assert!(r.pelvis_drop_m < 0.05 && r.max_loop_error_m < 2e-3, "{r:?}");
}
