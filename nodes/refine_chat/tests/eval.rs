//! The embedded refiner on the shipped dialogue set: the threshold tuned on the dev
//! split agrees with the default, and the test split meets the accuracy floors
//! (measured: prompt 1.000, closest 1.000 on 49 test turns). Needs the text encoder
//! (scripts/setup-test-env.sh).

use refine_chat::eval::{Split, evaluate, shipped, split, tune_threshold};
use refine_chat::{DEFAULT_THRESHOLD, EmbeddedRefiner};

/// Floors below the measured accuracies, so a regression of a few turns fails.
const PROMPT_FLOOR: f64 = 0.9;
const CLOSEST_FLOOR: f64 = 0.9;

#[test]
fn tuned_threshold_and_test_accuracy() {
    let all = shipped();
    let dev = split(&all, Split::Dev);
    let test = split(&all, Split::Test);
    let mut r =
        EmbeddedRefiner::load_default().expect("text encoder (scripts/fetch-text-encoder.sh)");
    let t = tune_threshold(&mut r, &dev).unwrap();
    assert!(
        t.range.0 <= DEFAULT_THRESHOLD && DEFAULT_THRESHOLD <= t.range.1,
        "DEFAULT_THRESHOLD {DEFAULT_THRESHOLD} is outside the dev-tuned range {:?}",
        t.range
    );
    assert!(
        t.accuracy >= CLOSEST_FLOOR,
        "dev closest accuracy {}",
        t.accuracy
    );
    let rep = evaluate(&mut r, &test);
    let failures: Vec<String> = rep
        .cases
        .iter()
        .filter(|c| !(c.prompt_ok && c.closest_ok))
        .map(|c| {
            format!(
                "{}: {:?} -> {:?} closest {:?} (want {:?}) {:?}",
                c.id, c.command, c.prompt, c.closest, c.expected_closest, c.prompt_problem
            )
        })
        .collect();
    eprintln!(
        "test: {} turns, prompt {:.3}, closest {:.3}, both {:.3}",
        rep.count, rep.prompt_accuracy, rep.closest_accuracy, rep.both_accuracy
    );
    assert!(
        rep.prompt_accuracy >= PROMPT_FLOOR,
        "prompt accuracy {}: {failures:#?}",
        rep.prompt_accuracy
    );
    assert!(
        rep.closest_accuracy >= CLOSEST_FLOOR,
        "closest accuracy {}: {failures:#?}",
        rep.closest_accuracy
    );
}

/// The paper's refinements, end to end with the real encoder.
#[test]
fn paper_refinements() {
    use refine_chat::Refiner;
    let mut r = EmbeddedRefiner::load_default().unwrap();
    let shipped = vec!["stand still and raise your right hand".to_string()];
    let a = r.refine(None, "wave to a friend", &shipped).unwrap();
    assert_eq!(a.prompt, "a person waves to a friend with the right hand");
    assert_eq!(
        a.closest_prompt_in_history.as_deref(),
        Some(shipped[0].as_str())
    );
    assert_eq!(a.motion_history, vec![shipped[0].clone(), a.prompt.clone()]);
    assert_eq!(a.backend, "embedded");
    let h = vec!["walk forward".to_string()];
    let b = r.refine(None, "jump", &h).unwrap();
    assert_eq!(
        b.closest_prompt_in_history, None,
        "jumping is very different from walking"
    );
    let c = r.refine(Some("walk forward"), "slow down", &h).unwrap();
    assert_eq!(c.prompt, "a person walks forward slowly");
    assert_eq!(c.closest_prompt_in_history.as_deref(), Some("walk forward"));
    let json = serde_json::to_value(&c).unwrap();
    assert!(json.get("prompt").is_some() && json.get("motion_history").is_some());
    assert!(json.get("closest_prompt_in_history").is_some());
    let none = serde_json::to_value(&b).unwrap();
    assert!(none["closest_prompt_in_history"].is_null());
}

#[test]
fn missing_encoder_names_file_and_script() {
    let dir = tempfile::tempdir().unwrap();
    let e = EmbeddedRefiner::load(Some(dir.path()))
        .unwrap_err()
        .to_string();
    assert!(e.contains("model.safetensors"), "{e}");
    assert!(e.contains("scripts/fetch-text-encoder.sh"), "{e}");
}
