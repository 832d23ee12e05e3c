//! Evaluates the embedded refiner on the shipped dialogue set: tunes the similarity
//! threshold on the dev split and reports accuracies on both splits.
//!
//! `cargo run --release -p refine_chat --example eval [-- --verbose]`

use refine_chat::EmbeddedRefiner;
use refine_chat::eval::{Split, evaluate, shipped, split, tune_threshold};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let verbose = std::env::args().any(|a| a == "--verbose");
    let all = shipped();
    let (dev, test) = (split(&all, Split::Dev), split(&all, Split::Test));
    let mut r = EmbeddedRefiner::load_default()?;
    let t = tune_threshold(&mut r, &dev)?;
    println!(
        "tuned on dev ({} turns): threshold {:.2} (best range {:.2}..{:.2}, dev closest accuracy {:.3}); default {:.2}",
        dev.len(),
        t.threshold,
        t.range.0,
        t.range.1,
        t.accuracy,
        refine_chat::DEFAULT_THRESHOLD
    );
    let mut r = r.with_threshold(refine_chat::DEFAULT_THRESHOLD);
    for (name, set) in [("dev", &dev), ("test", &test)] {
        let rep = evaluate(&mut r, set);
        println!(
            "{name:4} {:3} turns: prompt {:.3}  closest {:.3}  both {:.3}",
            rep.count, rep.prompt_accuracy, rep.closest_accuracy, rep.both_accuracy
        );
        for c in &rep.cases {
            if verbose || !c.prompt_ok || !c.closest_ok {
                println!(
                    "  {} {:24} {:38} -> {:60} closest {:?} (want {:?}) {}",
                    if c.prompt_ok && c.closest_ok {
                        "ok  "
                    } else {
                        "FAIL"
                    },
                    c.id,
                    format!("{:?}", c.command),
                    c.prompt,
                    c.closest,
                    c.expected_closest,
                    c.prompt_problem.as_deref().unwrap_or("")
                );
            }
        }
    }
    Ok(())
}
