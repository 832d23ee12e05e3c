//! Training logs: a per-iteration CSV, the reward-curve PNG and the progress bar.

use std::fs::OpenOptions;
use std::io::Write;
use std::path::Path;

use indicatif::{ProgressBar, ProgressStyle};
use plotters::prelude::*;

use crate::error::{Result, TrainError, io_err};
use crate::runner::IterationMetrics;

/// CSV columns, in order.
pub const CSV_HEADER: &str = "iteration,steps,wall_s,collect_steps_per_s,learn_samples_per_s,collect_s,learn_s,disc_s,episodes,mean_episode_len_s,fall_frac,style_reward,task_reward,d_ref,d_pol,disc_loss,grad_penalty,value_loss,surrogate,kl,lr,action_std,steps_per_s,assist_scale,fail_frac";

/// One curve of the reward plot: a metric of an iteration, given the episode length (s).
type CurveOf = fn(&IterationMetrics, f64) -> f64;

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

/// Draws the reward curve (no text: the bitmap backend has no fonts). x: environment steps;
/// y in [0, 1]: blue = mean style reward, red = mean task reward, green = mean episode
/// length / episode length, black = 1 − fall fraction of finished episodes.
pub fn plot(path: &Path, history: &[IterationMetrics], episode_s: f64) -> Result<()> {
    if history.len() < 2 {
        return Ok(());
    }
    let err = |e: String| TrainError::Io {
        path: path.display().to_string(),
        why: e,
    };
    let root = BitMapBackend::new(path, (800, 400)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(e.to_string()))?;
    let xmax = history
        .last()
        .map(|m| m.steps as f64)
        .unwrap_or(1.0)
        .max(1.0);
    let mut chart = ChartBuilder::on(&root)
        .margin(10)
        .build_cartesian_2d(0.0..xmax, 0.0..1.05)
        .map_err(|e| err(e.to_string()))?;
    // Grid lines at every 0.25 and every tenth of the x range.
    for k in 0..=4 {
        let y = k as f64 * 0.25;
        chart
            .draw_series(LineSeries::new(
                [(0.0, y), (xmax, y)],
                RGBColor(220, 220, 220),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    for k in 0..=10 {
        let x = k as f64 * xmax / 10.0;
        chart
            .draw_series(LineSeries::new(
                [(x, 0.0), (x, 1.05)],
                RGBColor(235, 235, 235),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    let series: [(RGBColor, CurveOf); 4] = [
        (BLUE, |m, _| m.style_reward),
        (RED, |m, _| m.task_reward),
        (GREEN, |m, ep| m.mean_episode_len_s / ep),
        (BLACK, |m, _| 1.0 - m.fall_frac),
    ];
    for (color, f) in series {
        chart
            .draw_series(LineSeries::new(
                history
                    .iter()
                    .filter(|m| m.episodes > 0 || f(m, episode_s) > 0.0)
                    .map(|m| (m.steps as f64, f(m, episode_s).clamp(0.0, 1.05))),
                color.stroke_width(2),
            ))
            .map_err(|e| err(e.to_string()))?;
    }
    root.present().map_err(|e| err(e.to_string()))?;
    Ok(())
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
