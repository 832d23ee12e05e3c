//! Shapes and invariants of the model parts (no trained weights needed).

use burn::tensor::Device;
use rand::SeedableRng;
use text_to_motion::config::{GptConfig, VqConfig};
use text_to_motion::eval::{diversity, fid, r_precision};
use text_to_motion::gpt::{Gpt, SampleOptions, sample_logits};
use text_to_motion::util::{int_tensor, tensor, to_ivec};
use text_to_motion::vqvae::VqVae;

fn small_vq() -> VqConfig {
    VqConfig {
        width: 16,
        code_dim: 8,
        codes: 12,
        depth: 2,
        ..Default::default()
    }
}

/// A tiny transformer over 12 codes, up to 8 codes long, without dropout.
fn small_gpt(layers: usize, d: &Device) -> Gpt {
    let c = GptConfig {
        width: 16,
        layers,
        heads: 2,
        dropout: 0.0,
        block: 9,
        ..Default::default()
    };
    Gpt::new(&c, 12, d)
}

#[test]
fn vqvae_downsamples_by_four_and_decodes_back() {
    let d = Device::flex();
    let vq = VqVae::new(&small_vq(), &d);
    let x = tensor(vec![0.1; 2 * 24 * 263], [2, 24, 263], &d);
    let codes = vq.encode(x.clone());
    assert_eq!(codes.dims(), [2, 6]);
    assert!(to_ivec(codes.clone()).iter().all(|c| (0..12).contains(c)));
    assert_eq!(vq.decode(codes).dims(), [2, 24, 263]);
    let f = vq.forward_train(x);
    assert_eq!(f.recon.dims(), [2, 24, 263]);
    assert_eq!(f.latents.dims(), [12, 8]);
}

#[test]
fn gpt_is_causal_and_samples_the_asked_length() {
    let d = Device::flex();
    let g = small_gpt(1, &d);
    let text = tensor(vec![0.05; 384], [1, 384], &d);
    let a = g.forward(text.clone(), int_tensor(vec![1, 2, 3], [1, 3], &d));
    let b = g.forward(text, int_tensor(vec![1, 2, 7], [1, 3], &d));
    assert_eq!(a.dims(), [1, 4, 13]);
    // Changing the last input code changes only the last position's logits.
    let (a, b) = (
        text_to_motion::util::to_vec(a),
        text_to_motion::util::to_vec(b),
    );
    assert!(
        a[..3 * 13]
            .iter()
            .zip(&b[..3 * 13])
            .all(|(x, y)| (x - y).abs() < 1e-5)
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let s = g.sample(
        &[0.05; 384],
        SampleOptions {
            codes: Some(5),
            ..Default::default()
        },
        &mut rng,
    );
    assert_eq!(s.len(), 5);
    assert!(s.iter().all(|&c| c < 12));
}

#[test]
fn cached_sampling_gives_the_full_forward_logits() {
    let d = Device::flex();
    let g = small_gpt(2, &d);
    let text: Vec<f32> = (0..384).map(|i| (i as f32 * 0.37).sin() * 0.1).collect();
    let codes = [4usize, 0, 11, 7, 7, 2];
    let mut stepper = g.stepper(&text);
    for l in 0..=codes.len() {
        let cached = stepper.next_logits(&codes[..l]);
        let full = text_to_motion::util::to_vec(
            g.forward(
                tensor(text.clone(), [1, 384], &d),
                int_tensor(codes[..l].iter().map(|&c| c as i64).collect(), [1, l], &d),
            )
            .narrow(1, l, 1),
        );
        assert_eq!(cached.len(), 13);
        let worst = cached
            .iter()
            .zip(&full)
            .map(|(a, b)| (a - b).abs())
            .fold(0f32, f32::max);
        assert!(worst < 1e-4, "prefix {l}: cached logits differ by {worst}");
    }
}

#[test]
fn top_k_one_is_argmax() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    for _ in 0..20 {
        let mut l = vec![0.0, 3.0, 1.0, 2.9];
        assert_eq!(sample_logits(&mut l, 1.0, 1, &mut rng), 1);
    }
}

#[test]
fn metrics_behave_on_known_sets() {
    let a: Vec<Vec<f32>> = (0..64)
        .map(|i| (0..4).map(|j| ((i * 7 + j * 3) % 11) as f32).collect())
        .collect();
    assert!(fid(&a, &a).abs() < 1e-6);
    let shifted: Vec<Vec<f32>> = a
        .iter()
        .map(|v| v.iter().map(|x| x + 2.0).collect())
        .collect();
    assert!(
        (fid(&a, &shifted) - 16.0).abs() < 1e-3,
        "mean shift of 2 in 4 dims"
    );
    let r = r_precision(&a, &a);
    assert!(r[2] >= r[0]);
    assert!(diversity(&a, 100, 1) > 0.0);
}

#[test]
fn decoder_finetuning_changes_only_the_decoder_and_lowers_its_loss() {
    use text_to_motion::T2mConfig;
    use text_to_motion::data::{Data, Source};
    use text_to_motion::human_motion::FEATURE_DIM;
    use text_to_motion::model::{load_weights, save_weights};
    use text_to_motion::train::{DecoderFinetune, finetune_decoder};
    use text_to_motion::util::{to_vec, write_json};

    let d = Device::flex();
    let dir = tempfile::tempdir().unwrap();
    let config = T2mConfig {
        vqvae: VqConfig {
            batch: 4,
            window: 32,
            ..small_vq()
        },
        ..Default::default()
    };
    write_json(&dir.path().join("config.json"), &config).unwrap();
    let before = VqVae::new(&config.vqvae, &d);
    let wpath = dir.path().join("vqvae.safetensors");
    save_weights(&before, &wpath).unwrap();
    let data = Data::load(&Source::Corpus { seed: 3, count: 24 }, None).unwrap();
    let run = |steps| {
        finetune_decoder(
            &data,
            &DecoderFinetune {
                model_dir: dir.path().to_path_buf(),
                steps,
                lr: Some(3e-3),
                vel_weight: None,
                checkpoint_every: 10,
                seed: 0,
            },
        )
        .unwrap()
    };
    let (first, _) = run(1);
    let (last, _) = run(60);
    assert!(last < first, "reconstruction loss {first} -> {last}");
    let mut after = VqVae::new(&config.vqvae, &d);
    load_weights(&mut after, &wpath).unwrap();
    // Encoder and codebook untouched (the transformer's codes keep their meaning) …
    let x = tensor(vec![0.3; 32 * FEATURE_DIM], [1, 32, FEATURE_DIM], &d);
    assert_eq!(
        to_ivec(before.encode(x.clone())),
        to_ivec(after.encode(x.clone()))
    );
    assert_eq!(
        to_vec(before.quantizer.codebook.val()),
        to_vec(after.quantizer.codebook.val())
    );
    // … the decoder moved.
    let codes = before.encode(x);
    assert_ne!(
        to_vec(before.decode(codes.clone())),
        to_vec(after.decode(codes))
    );
}
