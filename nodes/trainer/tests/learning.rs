//! Learner-level tests: checkpoint resume gives the same next update, warm start copies
//! weights with a fresh optimiser, corrupt checkpoints are refused, and PPO learns an easy
//! task (so these tests can fail when the learner is broken).

use burn::module::Module;
use burn::tensor::Device;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use trainer::TrainConfig;
use trainer::amp::{Amp, AmpConfig};
use trainer::checkpoint::{self, Manifest, RngState, TrainState};
use trainer::networks::{tensor2, to_vec};
use trainer::normalizer::Normalizer;
use trainer::ppo::{Ppo, PpoConfig};
use trainer::runner::normal;
use trainer::storage::RolloutStorage;

const OBS: usize = 3;
const ACT: usize = 2;

fn small() -> PpoConfig {
    PpoConfig {
        hidden: vec![16, 16],
        init_std: 0.5,
        lr: 3e-3,
        desired_kl: None,
        epochs: 4,
        minibatches: 4,
        ..Default::default()
    }
}

/// Easy task: one-step episodes, reward −‖a − (o₀, −o₁)‖².
fn target(o: &[f32]) -> [f32; 2] {
    [o[0], -o[1]]
}

fn rollout(ppo: &Ppo, rng: &mut ChaCha8Rng, n: usize) -> (RolloutStorage, f32) {
    let mut st = RolloutStorage::new(n, OBS, ACT);
    let dev = ppo.device.clone().inner();
    let m = ppo.model.valid();
    let std = m.std();
    let obs: Vec<f32> = (0..n * OBS).map(|_| normal(rng).clamp(-2.0, 2.0)).collect();
    let mu = to_vec(m.mean(tensor2(&obs, n, OBS, &dev)));
    let mut mean_r = 0.0;
    for e in 0..n {
        let t = target(&obs[e * OBS..]);
        let mut r = 0.0;
        let mut q = 0.0;
        for k in 0..ACT {
            let a = mu[e * ACT + k] + std[k] * normal(rng);
            st.actions.push(a);
            r -= (a - t[k]).powi(2);
            let z = (a - mu[e * ACT + k]) / std[k];
            q += -0.5 * z * z - std[k].ln() - 0.5 * (2.0 * std::f32::consts::PI).ln();
        }
        st.log_probs.push(q);
        st.rewards.push(r);
        st.dones.push(true);
        mean_r += r / n as f32;
    }
    st.obs = obs;
    st.means = mu;
    st.values = to_vec(m.value(tensor2(&st.obs, n, OBS, &dev)));
    st.compute_returns(&vec![0.0; n], 0.99, 0.95);
    (st, mean_r)
}

fn params(p: &Ppo) -> Vec<f32> {
    let mut v = to_vec(p.model.actor.layers[0].weight.val());
    v.extend(to_vec(p.model.critic.layers[1].weight.val()));
    v.extend(to_vec(p.model.log_std.val()));
    v
}

#[test]
fn ppo_learns_an_easy_task() {
    let dev = Device::flex().autodiff();
    dev.seed(7);
    let mut ppo = Ppo::new(OBS, ACT, small(), &dev);
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let (_, first) = rollout(&ppo, &mut rng, 256);
    let mut last = first;
    for _ in 0..60 {
        let (st, r) = rollout(&ppo, &mut rng, 256);
        ppo.update(&st, &mut rng);
        last = r;
    }
    // Initial mean reward is about −(‖target‖² + 2·0.25) ≈ −2.5; a learner must get most of it.
    assert!(last > 0.3 * first, "reward {first:.3} -> {last:.3}");
}

#[test]
fn the_action_std_never_falls_below_its_floor() {
    // The easy task rewards a σ → 0; the floor holds it at 0.3 (from 0.5).
    let dev = Device::flex().autodiff();
    dev.seed(7);
    let cfg = PpoConfig {
        min_std: 0.3,
        lr: 3e-2,
        ..small()
    };
    let mut ppo = Ppo::new(OBS, ACT, cfg, &dev);
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    for _ in 0..30 {
        let (st, _) = rollout(&ppo, &mut rng, 256);
        ppo.update(&st, &mut rng);
    }
    let std = ppo.model.std();
    assert!(std.iter().all(|&s| s >= 0.3 - 1e-6), "{std:?}");
    assert!(
        std.iter().any(|&s| s < 0.31),
        "σ should have reached the floor: {std:?}"
    );
}

fn manifest() -> Manifest {
    Manifest {
        name: "t".into(),
        prompt: None,
        robot: "digit".into(),
        reference: "r".into(),
        reference_sha256: "0".into(),
        steps: 1,
        iterations: 1,
        wall_s: 0.0,
        parent: None,
        history: vec![],
        eval: None,
        config: TrainConfig::default(),
    }
}

fn state(rng: &ChaCha8Rng, lr: f64) -> TrainState {
    TrainState {
        obs_norm: Normalizer::new(OBS),
        disc_norm: Normalizer::new(OBS),
        rng: RngState::capture(rng),
        lr,
        env_seed: 1,
        assist_scale: None,
    }
}

fn amp(dev: &Device) -> Amp {
    Amp::new(
        OBS,
        AmpConfig {
            hidden: vec![8],
            ..Default::default()
        },
        dev,
    )
}

#[test]
fn resume_gives_the_same_next_update_and_warm_start_resets_the_optimiser() {
    let dev = Device::flex().autodiff();
    dev.seed(11);
    let mut a = Ppo::new(OBS, ACT, small(), &dev);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (st, _) = rollout(&a, &mut rng, 64);
    a.update(&st, &mut rng);
    let amp_a = amp(&dev);
    let dir = tempfile::tempdir().unwrap();
    let ck = checkpoint::save(dir.path(), &manifest(), &state(&rng, a.lr), &a, &amp_a, 2).unwrap();
    // Resume into freshly initialised networks (other weights, other parameter ids).
    let mut b = Ppo::new(OBS, ACT, small(), &dev);
    let mut amp_b = amp(&dev);
    assert_ne!(params(&a), params(&b));
    let loaded = checkpoint::load(dir.path()).unwrap();
    assert_eq!(loaded.dir, ck);
    checkpoint::load_networks(&loaded.dir, &mut b, &mut amp_b, true).unwrap();
    let mut rng_b = loaded.state.rng.restore().unwrap();
    assert_eq!(params(&a), params(&b));
    // Warm start: same weights, fresh optimiser.
    let mut w = Ppo::new(OBS, ACT, small(), &dev);
    let mut amp_w = amp(&dev);
    checkpoint::load_networks(&loaded.dir, &mut w, &mut amp_w, false).unwrap();
    assert_eq!(params(&a), params(&w));
    let mut rng_w = rng_b.clone();
    // The same next update.
    let (st2, _) = rollout(&a, &mut rng, 64);
    let (st2b, _) = rollout(&b, &mut rng_b, 64);
    let (st2w, _) = rollout(&w, &mut rng_w, 64);
    assert_eq!(st2.actions, st2b.actions);
    a.update(&st2, &mut rng);
    b.update(&st2b, &mut rng_b);
    w.update(&st2w, &mut rng_w);
    let (pa, pb, pw) = (params(&a), params(&b), params(&w));
    let diff = pa
        .iter()
        .zip(&pb)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(diff < 1e-6, "resumed update differs by {diff}");
    // Adam's first step from fresh moments moves every weight by about lr; the resumed one
    // does not, so the warm-started update must differ.
    let diff_w = pa
        .iter()
        .zip(&pw)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0f32, f32::max);
    assert!(diff_w > 1e-5, "warm start kept the optimiser state");
}

#[test]
fn corrupt_checkpoints_are_refused_with_a_reason() {
    let dev = Device::flex().autodiff();
    let a = Ppo::new(OBS, ACT, small(), &dev);
    let amp_a = amp(&dev);
    let rng = ChaCha8Rng::seed_from_u64(5);
    let dir = tempfile::tempdir().unwrap();
    let ck = checkpoint::save(dir.path(), &manifest(), &state(&rng, 1e-3), &a, &amp_a, 2).unwrap();
    // Truncated weights.
    let p = ck.join(checkpoint::POLICY);
    let bytes = std::fs::read(&p).unwrap();
    std::fs::write(&p, &bytes[..bytes.len() / 2]).unwrap();
    let mut b = Ppo::new(OBS, ACT, small(), &dev);
    let mut amp_b = amp(&dev);
    let err = checkpoint::load_networks(&ck, &mut b, &mut amp_b, true)
        .unwrap_err()
        .to_string();
    assert!(err.contains("policy.bpk"), "{err}");
    // Networks of another size.
    std::fs::write(&p, &bytes).unwrap();
    let mut big = Ppo::new(
        OBS,
        ACT,
        PpoConfig {
            hidden: vec![32, 32],
            ..small()
        },
        &dev,
    );
    assert!(checkpoint::load_networks(&ck, &mut big, &mut amp_b, false).is_err());
    // Broken manifest.
    std::fs::write(ck.join(checkpoint::MANIFEST), "{\"name\": ").unwrap();
    let err = checkpoint::load(dir.path()).err().unwrap().to_string();
    assert!(err.contains("manifest.json"), "{err}");
    // Not a checkpoint at all.
    let empty = tempfile::tempdir().unwrap();
    assert!(checkpoint::load(empty.path()).is_err());
}

#[test]
fn warm_start_can_reset_the_actor_head_keeping_the_rest() {
    let skill = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../skills/raise_right_hand"
    ));
    let reference_path = skill.join("reference.ref.json");
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )
    .unwrap();
    let build = |reset: bool, dir: &std::path::Path| {
        let reference = trainer::reference::PreparedReference::load(
            &reference_path,
            &shared.model,
            &shared.motors.state_index,
        )
        .unwrap();
        let cfg = TrainConfig {
            envs: 2,
            threads: 1,
            warm_start_reset_actor_head: reset,
            ..TrainConfig::default()
        };
        trainer::Trainer::new(
            cfg,
            reference,
            &reference_path.display().to_string(),
            dir,
            Some(&skill),
            "t",
        )
        .unwrap()
    };
    let (a, b) = (tempfile::tempdir().unwrap(), tempfile::tempdir().unwrap());
    let keep = build(false, a.path());
    let reset = build(true, b.path());
    let layers = |t: &trainer::Trainer| {
        t.ppo
            .model
            .actor
            .layers
            .iter()
            .map(|l| to_vec(l.weight.val().flatten::<1>(0, 1)))
            .collect::<Vec<_>>()
    };
    // The learner continues at the parent's learning rate, within this run's bounds.
    let parent_lr = checkpoint::load(&skill).unwrap().state.lr;
    let bounds = TrainConfig::default().ppo;
    assert_eq!(
        keep.ppo.lr,
        parent_lr.clamp(bounds.min_lr, bounds.max_lr),
        "parent {parent_lr}"
    );
    let (lk, lr) = (layers(&keep), layers(&reset));
    let n = lk.len();
    // Hidden layers are the parent's in both; the output layer is fresh and small.
    for i in 0..n - 1 {
        assert_eq!(lk[i], lr[i], "hidden layer {i} differs");
    }
    assert_ne!(lk[n - 1], lr[n - 1]);
    let max = |v: &[f32]| v.iter().fold(0.0f32, |m, x| m.max(x.abs()));
    assert!(
        max(&lr[n - 1]) < 0.5 * max(&lk[n - 1]),
        "the fresh head is not small"
    );
}

#[test]
fn a_warm_start_keeps_the_parents_interface_and_task_unless_told_and_takes_the_new_randomisation() {
    let skill = std::path::PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../skills/raise_right_hand"
    ));
    let parent = checkpoint::load(&skill).unwrap().manifest.config;
    let reference_path = skill.join("reference.ref.json");
    let shared = digit_sim::SimShared::new(
        robot_model::RobotModel::digit(),
        digit_sim::SimConfig::default(),
    )
    .unwrap();
    let reference = trainer::reference::PreparedReference::load(
        &reference_path,
        &shared.model,
        &shared.motors.state_index,
    )
    .unwrap();
    let mut cfg = TrainConfig {
        envs: 2,
        rollout: 4,
        threads: 1,
        pipeline: false,
        ..TrainConfig::default()
    };
    cfg.sim.randomization = digit_sim::DomainRandomization::paper();
    let start = |cfg: &TrainConfig, dir: &std::path::Path| {
        trainer::Trainer::new(
            cfg.clone(),
            reference.clone(),
            &reference_path.display().to_string(),
            dir,
            Some(&skill),
            "t",
        )
        .unwrap()
    };
    // By default the parent's task is kept too.
    let kept = tempfile::tempdir().unwrap();
    let k = start(&cfg, kept.path());
    assert_eq!(k.cfg.imitation.hold_end_s, parent.imitation.hold_end_s);
    assert_eq!(k.cfg.imitation.reward, parent.imitation.reward);
    assert_eq!(k.cfg.imitation.episode_s, cfg.imitation.episode_s);
    assert_eq!(k.cfg.sim.randomization, cfg.sim.randomization);
    cfg.warm_start_keeps_task = false;
    let dir = tempfile::tempdir().unwrap();
    let mut t = start(&cfg, dir.path());
    // What the weights were trained against is the parent's...
    assert_eq!(t.cfg.imitation.observation, parent.imitation.observation);
    assert_eq!(
        t.cfg.imitation.feedforward_velocity,
        parent.imitation.feedforward_velocity
    );
    assert_eq!(t.cfg.sim.dt, parent.sim.dt);
    assert_ne!(
        t.cfg.sim.dt, cfg.sim.dt,
        "the test needs a parent on another model"
    );
    // ...the task (when told) and the randomisation are the new run's.
    assert_eq!(t.cfg.imitation.hold_end_s, cfg.imitation.hold_end_s);
    assert_ne!(t.cfg.imitation.hold_end_s, parent.imitation.hold_end_s);
    assert_eq!(t.cfg.imitation.reward, cfg.imitation.reward);
    assert_eq!(t.cfg.sim.randomization, cfg.sim.randomization);
    // The randomisation ramps in from none.
    let m = t.iterate().unwrap();
    assert_eq!(m.randomization_strength, 0.0);
    let ramp = t.cfg.randomization_ramp_steps;
    assert!(ramp > 0);
    let s = |steps| trainer::config::randomization_strength(&t.cfg, steps);
    assert!((s(ramp / 2) - 0.5).abs() < 1e-9);
    assert_eq!(s(2 * ramp), 1.0);
    t.iterate().unwrap();
    let dr = t.env.batch_randomization();
    assert!(dr.gravity_noise > 0.0 && dr.gravity_noise < 1e-3, "{dr:?}");
}

#[test]
fn a_run_with_a_broken_latest_resumes_from_its_newest_complete_checkpoint() {
    let dev = Device::flex().autodiff();
    let a = Ppo::new(OBS, ACT, small(), &dev);
    let amp_a = amp(&dev);
    let rng = ChaCha8Rng::seed_from_u64(5);
    let dir = tempfile::tempdir().unwrap();
    let mut m = manifest();
    checkpoint::save(dir.path(), &m, &state(&rng, 1e-3), &a, &amp_a, 3).unwrap();
    m.iterations += 1;
    let newest = checkpoint::save(dir.path(), &m, &state(&rng, 1e-3), &a, &amp_a, 3).unwrap();
    // Saving the same iteration again replaces it (rename-aside).
    let again = checkpoint::save(dir.path(), &m, &state(&rng, 1e-3), &a, &amp_a, 3).unwrap();
    assert_eq!(again, newest);
    // An incomplete newer directory (killed mid-write) is not taken.
    let partial = dir.path().join("checkpoints").join("99999999");
    std::fs::create_dir_all(&partial).unwrap();
    let latest = dir.path().join("latest");
    for broken in [Some("00000077"), Some(""), None] {
        match broken {
            Some(text) => std::fs::write(&latest, text).unwrap(),
            None => std::fs::remove_file(&latest).unwrap(),
        }
        assert_eq!(
            checkpoint::resolve(dir.path()).unwrap(),
            newest,
            "{broken:?}"
        );
        assert!(checkpoint::load(dir.path()).is_ok());
    }
    // With no complete checkpoint left, the error still names the problem.
    std::fs::write(&latest, "00000077").unwrap();
    for e in std::fs::read_dir(dir.path().join("checkpoints")).unwrap() {
        let p = e.unwrap().path();
        if p != partial {
            std::fs::remove_dir_all(p).unwrap();
        }
    }
    let err = checkpoint::resolve(dir.path()).unwrap_err().to_string();
    assert!(err.contains("no manifest"), "{err}");
}

#[test]
fn replacing_a_directory_keeps_the_old_one_when_the_new_one_cannot_move_in() {
    let dir = tempfile::tempdir().unwrap();
    let dest = dir.path().join("skill");
    std::fs::create_dir_all(&dest).unwrap();
    std::fs::write(dest.join("policy.bpk"), b"old").unwrap();
    let missing = dir.path().join("not-there");
    assert!(checkpoint::replace_dir(&missing, &dest).is_err());
    assert_eq!(std::fs::read(dest.join("policy.bpk")).unwrap(), b"old");
    let new = dir.path().join(".skill.part");
    std::fs::create_dir_all(&new).unwrap();
    std::fs::write(new.join("policy.bpk"), b"new").unwrap();
    checkpoint::replace_dir(&new, &dest).unwrap();
    assert_eq!(std::fs::read(dest.join("policy.bpk")).unwrap(), b"new");
    assert!(!new.exists() && !dir.path().join(".skill.old").exists());
}
