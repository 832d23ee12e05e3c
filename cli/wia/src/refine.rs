//! `wia refine`: language-guided refinement of the current motion prompt (refine_chat).
//! Without `--dry-run` it continues the conversation on disk (current prompt + turns, the
//! skill library as history) and trains the refined prompt as `wia learn` does (with
//! `wia learn`'s defaults; `--json` then prints the learn summary, which has the three
//! refinement fields). `--dry-run` only answers; `--history FILE` takes the current prompt
//! and history from a JSON file instead (implies `--dry-run`); `--eval` reports the
//! accuracies on the shipped dialogue set.

use std::path::PathBuf;
use std::time::Duration;

use anyhow::Context;
use clap::{Args, ValueEnum};
use refine_chat::eval::{Split, evaluate, shipped, split, tune_threshold};
use refine_chat::library::{self, HistoryEntry};
use refine_chat::session::turn;
use refine_chat::{ChatConfig, ChatRefiner, EmbeddedRefiner, Refinement, Refiner};

/// Refinement backend.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// Offline rules + MiniLM similarity.
    Embedded,
    /// An OpenAI-compatible chat server ($WIA_LLM_BASE_URL, $WIA_LLM_MODEL,
    /// $WIA_LLM_API_KEY / $OPENAI_API_KEY), falling back to embedded.
    Openai,
}

/// `wia refine` arguments.
#[derive(Args)]
pub struct RefineArgs {
    /// The command, e.g. "walk forward", then "slow down".
    #[arg(required_unless_present = "eval")]
    pub command: Option<String>,
    /// Only answer: do not update the conversation and do not train.
    #[arg(long)]
    pub dry_run: bool,
    /// Take `{"current_prompt": str|null, "motion_history": [str]}` from this file
    /// instead of the conversation and the skill library (implies --dry-run).
    #[arg(long, value_name = "FILE")]
    pub history: Option<PathBuf>,
    /// Print the answer as JSON: prompt, closest_prompt_in_history, motion_history
    /// (plus backend and init_checkpoint).
    #[arg(long)]
    pub json: bool,
    /// Backend.
    #[arg(long, value_enum, default_value = "embedded")]
    pub backend: Backend,
    /// Chat server base URL (openai backend; default $WIA_LLM_BASE_URL or OpenAI).
    #[arg(long)]
    pub base_url: Option<String>,
    /// Chat model (openai backend; default $WIA_LLM_MODEL or gpt-4o-mini).
    #[arg(long)]
    pub model: Option<String>,
    /// Seconds per chat request.
    #[arg(long, default_value_t = 30.0)]
    pub timeout_s: f64,
    /// Evaluate the backend on the shipped dialogue set (dev and test splits) instead.
    #[arg(long)]
    pub eval: bool,
}

/// Reads `{"current_prompt": str|null, "motion_history": [str]}`.
fn read_history(path: &std::path::Path) -> anyhow::Result<(Option<String>, Vec<String>)> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let bad = || {
        anyhow::anyhow!(
            "{}: expected {{\"current_prompt\": str|null, \"motion_history\": [str]}}",
            path.display()
        )
    };
    let v: serde_json::Value =
        serde_json::from_str(&text).with_context(|| format!("{} is not JSON", path.display()))?;
    let current = match v.get("current_prompt") {
        None | Some(serde_json::Value::Null) => None,
        Some(serde_json::Value::String(s)) => Some(s.clone()),
        Some(_) => return Err(bad()),
    };
    let history = v
        .get("motion_history")
        .and_then(|h| h.as_array())
        .ok_or_else(bad)?
        .iter()
        .map(|x| x.as_str().map(str::to_string).ok_or_else(bad))
        .collect::<anyhow::Result<Vec<_>>>()?;
    Ok((current, history))
}

fn refiner(a: &RefineArgs) -> anyhow::Result<Box<dyn Refiner>> {
    let embedded = EmbeddedRefiner::load_default()?;
    Ok(match a.backend {
        Backend::Embedded => Box::new(embedded),
        Backend::Openai => {
            let mut c = ChatConfig::new(a.base_url.as_deref(), a.model.as_deref());
            c.timeout = Duration::from_secs_f64(a.timeout_s);
            Box::new(ChatRefiner::new(c, Some(embedded)))
        }
    })
}

/// Runs `wia refine`.
pub fn run(a: RefineArgs) -> anyhow::Result<()> {
    if a.eval {
        return run_eval(&a);
    }
    let command = a.command.clone().unwrap_or_default();
    let mut r = refiner(&a)?;
    if !a.dry_run && a.history.is_none() {
        return crate::learn::run_with(
            crate::learn::LearnArgs::for_command(&command, a.json),
            r.as_mut(),
        );
    }
    let roots = crate::skills::roots();
    let (refinement, closest): (Refinement, Option<HistoryEntry>) = match &a.history {
        Some(path) => {
            let (current, history) = read_history(path)?;
            let out = r.refine(current.as_deref(), &command, &history)?;
            let entries = library::load(&roots);
            let closest = out
                .closest_prompt_in_history
                .as_deref()
                .and_then(|p| library::checkpoint_for(&entries, p))
                .cloned();
            (out, closest)
        }
        None => {
            let conv = refine_chat::conversation::default_path();
            let o = turn(r.as_mut(), &command, &conv, &roots, false)?;
            (o.refinement, o.closest)
        }
    };
    let init = closest.as_ref().map(|e| e.checkpoint.display().to_string());
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "prompt": refinement.prompt,
                "closest_prompt_in_history": refinement.closest_prompt_in_history,
                "motion_history": refinement.motion_history,
                "backend": refinement.backend,
                "init_checkpoint": init,
            }))?
        );
        return Ok(());
    }
    println!("prompt:   {}", refinement.prompt);
    match (&refinement.closest_prompt_in_history, &closest) {
        (Some(p), Some(e)) => println!(
            "closest:  {p}  (skill {}, {})",
            e.name,
            e.checkpoint.display()
        ),
        (Some(p), None) => println!("closest:  {p}  (no trained skill has this prompt)"),
        (None, _) => println!("closest:  none (train from scratch)"),
    }
    println!("backend:  {}", refinement.backend);
    println!("(dry run: the conversation was not changed)");
    Ok(())
}

fn run_eval(a: &RefineArgs) -> anyhow::Result<()> {
    let all = shipped();
    let (dev, test) = (split(&all, Split::Dev), split(&all, Split::Test));
    let mut embedded = EmbeddedRefiner::load_default()?;
    let t = tune_threshold(&mut embedded, &dev)?;
    let mut r: Box<dyn Refiner> = match a.backend {
        Backend::Embedded => Box::new(embedded),
        Backend::Openai => refiner(a)?,
    };
    let dev_r = evaluate(r.as_mut(), &dev);
    let test_r = evaluate(r.as_mut(), &test);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({
                "backend": r.name(),
                "threshold": refine_chat::DEFAULT_THRESHOLD,
                "tuning": t,
                "dev": dev_r,
                "test": test_r,
            }))?
        );
        return Ok(());
    }
    println!(
        "backend {}; similarity threshold {:.2} (tuned on dev: best range {:.2}..{:.2}, closest accuracy {:.3})",
        r.name(),
        refine_chat::DEFAULT_THRESHOLD,
        t.range.0,
        t.range.1,
        t.accuracy
    );
    for (name, rep) in [("dev", &dev_r), ("test", &test_r)] {
        println!(
            "{name:4} {:3} turns: prompt accuracy {:.3}, closest-prompt accuracy {:.3}, both {:.3}",
            rep.count, rep.prompt_accuracy, rep.closest_accuracy, rep.both_accuracy
        );
        for c in rep.cases.iter().filter(|c| !(c.prompt_ok && c.closest_ok)) {
            println!(
                "  miss {}: {:?} -> {:?}, closest {:?} (expected {:?}){}",
                c.id,
                c.command,
                c.prompt,
                c.closest,
                c.expected_closest,
                c.prompt_problem
                    .as_deref()
                    .map(|p| format!("; prompt {p}"))
                    .unwrap_or_default()
            );
        }
    }
    Ok(())
}
