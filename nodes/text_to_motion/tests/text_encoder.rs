//! Our MiniLM embeddings against reference embeddings computed once with the
//! sentence-transformers Python package (tests/fixtures/minilm_reference.json).
//! Needs the model directory: `scripts/fetch-text-encoder.sh` (run by
//! scripts/setup-test-env.sh) puts it in the cache.

use burn::tensor::Device;
use text_to_motion::text::{TextEncoder, cosine, default_dir};

#[derive(serde::Deserialize)]
struct Reference {
    texts: Vec<String>,
    embeddings: Vec<Vec<f32>>,
}

#[test]
fn embeddings_match_sentence_transformers() {
    let dir = default_dir();
    let enc = match TextEncoder::load(&dir, &Device::flex()) {
        Ok(e) => e,
        Err(e) => {
            panic!("{e}\n(run scripts/setup-test-env.sh or scripts/fetch-text-encoder.sh first)")
        }
    };
    let r: Reference = serde_json::from_str(include_str!("fixtures/minilm_reference.json"))
        .expect("fixture parses");
    let texts: Vec<&str> = r.texts.iter().map(String::as_str).collect();
    // As a batch (exercises padding masks) and one by one.
    let batch = enc.encode(&texts).unwrap();
    for (i, (t, want)) in r.texts.iter().zip(&r.embeddings).enumerate() {
        let one = enc.encode_one(t).unwrap();
        let c1 = cosine(&one, want);
        let c2 = cosine(&batch[i], want);
        assert!(
            c1 >= 0.999 && c2 >= 0.999,
            "{t:?}: cosine {c1} (single), {c2} (batch)"
        );
        let norm: f32 = one.iter().map(|x| x * x).sum::<f32>().sqrt();
        assert!((norm - 1.0).abs() < 1e-4, "not unit length: {norm}");
    }
}

#[test]
fn missing_directory_says_how_to_fetch() {
    let e = TextEncoder::load(std::path::Path::new("/nonexistent/minilm"), &Device::flex())
        .unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("fetch-text-encoder.sh") && msg.contains("WIA_TEXT_ENCODER_DIR"),
        "{msg}"
    );
}
