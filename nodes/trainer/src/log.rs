//! Training logs: a per-iteration CSV, the reward-curve PNG and the progress bar.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::Path;

use figures::plotters::style::RGBColor;
use figures::{Curve, LineChart};
use indicatif::{ProgressBar, ProgressStyle};

use crate::error::{Result, TrainError, io_err};
use crate::metrics::IterationMetrics;

/// CSV columns, in order.
pub const CSV_HEADER: &str = "iteration,steps,wall_s,collect_steps_per_s,learn_samples_per_s,collect_s,learn_s,disc_s,episodes,mean_episode_len_s,fall_frac,style_reward,task_reward,d_ref,d_pol,disc_loss,grad_penalty,value_loss,surrogate,kl,lr,action_std,steps_per_s,assist_scale,fail_frac";

/// One curve of the reward plot: its label, colour, whether it is a statistic of finished
/// episodes (drawn only where an iteration finished some), and its value for an iteration
/// given the episode length (s).
type CurveOf = (
    &'static str,
    RGBColor,
    bool,
    fn(&IterationMetrics, f64) -> f64,
);

/// Appends one row (writes the header first when the file is new).
pub fn append_csv(path: &Path, m: &IterationMetrics) -> Result<()> {
    let new = !path.exists();
    let mut f = OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .map_err(io_err(path))?;
    if new {
        writeln!(f, "{CSV_HEADER}").map_err(io_err(path))?;
    }
    writeln!(
        f,
        "{},{},{:.2},{:.1},{:.1},{:.3},{:.3},{:.3},{},{:.3},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.5},{:.5},{:.5},{:.2e},{:.4},{:.1},{:.3},{:.4}",
        m.iteration, m.steps, m.wall_s, m.collect_steps_per_s, m.learn_samples_per_s, m.collect_s, m.learn_s, m.disc_s,
        m.episodes, m.mean_episode_len_s, m.fall_frac, m.style_reward, m.task_reward, m.d_ref, m.d_pol, m.disc_loss,
        m.grad_penalty, m.value_loss, m.surrogate, m.kl, m.lr, m.action_std, m.steps_per_s, m.assist_scale, m.fail_frac
    )
    .map_err(io_err(path))
}

/// Draws the reward curve of the run `name`: x environment steps; y in [0, 1]: mean task
/// and style reward per step, and over the episodes that finished in an iteration their
/// mean length over the episode limit and 1 − their fall fraction (left out, legend and
/// all, while no episode has finished). Nothing is written before the second iteration.
pub fn plot(path: &Path, name: &str, history: &[IterationMetrics], episode_s: f64) -> Result<()> {
    if history.len() < 2 {
        return Ok(());
    }
    let [blue, red, green, black, ..] = figures::SERIES_COLORS;
    let series: [CurveOf; 4] = [
        ("task reward", red, false, |m, _| m.task_reward),
        ("style reward", blue, false, |m, _| m.style_reward),
        ("episode length / limit", green, true, |m, ep| {
            m.mean_episode_len_s / ep
        }),
        ("1 − fall fraction", black, true, |m, _| 1.0 - m.fall_frac),
    ];
    let chart = LineChart {
        title: format!(
            "{name}: training ({} steps, episode limit {episode_s:.1} s)",
            figures::compact_number(history.last().map_or(0.0, |m| m.steps as f64))
        ),
        x_label: "environment steps".into(),
        y_label: "mean per iteration (0–1)".into(),
        y_range: Some(0.0..1.05),
        log_y: false,
        curves: series
            .iter()
            .map(|&(label, color, of_episodes, f)| Curve {
                label: label.into(),
                color,
                points: history
                    .iter()
                    .filter(|m| !of_episodes || m.episodes > 0)
                    .map(|m| (m.steps as f64, f(m, episode_s).clamp(0.0, 1.05)))
                    .collect(),
            })
            .filter(|c| !c.points.is_empty())
            .collect(),
    };
    chart.save(path).map_err(|e| TrainError::Io {
        path: path.display().to_string(),
        why: e.why,
    })
}

/// A progress bar over environment steps with rate and ETA (hidden when `hidden`).
pub fn progress_bar(total: u64, done: u64, hidden: bool) -> ProgressBar {
    if hidden {
        return ProgressBar::hidden();
    }
    let pb = ProgressBar::new(total);
    pb.set_style(
        ProgressStyle::with_template(
            "{elapsed_precise} [{bar:30}] {pos}/{len} steps {per_sec} ETA {eta} {msg}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    pb.set_position(done);
    pb
}
