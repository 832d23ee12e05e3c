//! PNG figures (drawn the project's one way, `figures`): loss curves and strips of stick
//! figures, as the paper's motion-frame figures.

use std::path::Path;

use figures::plotters::prelude::*;
use figures::{Curve, LegendEntry, LineChart, RULER_PX, header, height_ruler, text};
use human_motion::Motion;
use human_motion::skeleton::PARENTS;

use crate::error::{Error, Result};

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

/// Loss curves titled `title`: x training step, y loss on a log scale, one named series
/// per curve; written atomically.
pub fn loss_curve(path: &Path, title: &str, series: &[(&str, &[(f32, f32)])]) -> Result<()> {
    let chart = LineChart {
        title: title.to_string(),
        x_label: "training step".into(),
        y_label: "loss (log scale)".into(),
        y_range: None,
        log_y: true,
        curves: series
            .iter()
            .zip(figures::SERIES_COLORS.iter().cycle())
            .map(|(&(label, pts), &color)| Curve {
                label: label.to_string(),
                color,
                points: pts.iter().map(|&(x, y)| (x as f64, y as f64)).collect(),
            })
            .collect(),
    };
    chart.save(path).map_err(|e| plot_err(path, e.why))
}

/// A strip of `count` stick figures titled `title` (side view: x forward to the right, z
/// up), evenly spaced in time, each centred on its pelvis in its own cell and labelled with
/// its time; left limbs blue, right limbs red; a height scale in metres at the left.
pub fn stick_strip(path: &Path, title: &str, motion: &Motion, count: usize) -> Result<()> {
    let n = motion.num_frames();
    if n == 0 {
        return Err(plot_err(path, "empty motion"));
    }
    let count = count.clamp(1, n);
    let frames: Vec<usize> = (0..count)
        .map(|i| i * (n - 1) / (count - 1).max(1))
        .collect();
    let cell = 160i32;
    let size = (
        (RULER_PX + cell * count as i32) as u32,
        figures::HEADER_PX + 250,
    );
    let [blue, red, _, black, ..] = figures::SERIES_COLORS;
    figures::save_png(path, size, |root| {
        let body = header(
            root,
            title,
            &[
                LegendEntry::line("left limbs", blue),
                LegendEntry::line("right limbs", red),
                LegendEntry::line("spine and head", black),
            ],
        )?;
        let (scale, ground) = (120.0, 250 - 25); // pixels per metre; floor line
        height_ruler(&body, RULER_PX - 10, ground, scale, 1.75)?;
        body.draw(&PathElement::new(
            vec![(RULER_PX, ground), (size.0 as i32, ground)],
            figures::ink::GROUND,
        ))?;
        for (i, &t) in frames.iter().enumerate() {
            let cx = RULER_PX + cell * i as i32 + cell / 2;
            text(13.0, BLACK).draw(
                &body,
                &format!("t = {:.2} s", t as f64 / motion.fps as f64),
                (cx - cell / 2 + 8, 2),
            )?;
            let px = motion.joint(t, 0).x;
            let p = |j: usize| {
                let v = motion.joint(t, j);
                (
                    cx + ((v.x - px) * scale) as i32,
                    ground - (v.z * scale) as i32,
                )
            };
            for (j, parent) in PARENTS.iter().enumerate() {
                if let Some(pj) = parent {
                    let name = human_motion::skeleton::JOINT_NAMES[j];
                    let color = if name.starts_with("left") {
                        blue
                    } else if name.starts_with("right") {
                        red
                    } else {
                        black
                    };
                    body.draw(&PathElement::new(vec![p(*pj), p(j)], color.stroke_width(3)))?;
                }
            }
            body.draw(&Circle::new(p(15), 7, black.stroke_width(2)))?;
        }
        Ok(())
    })
    .map_err(|e| plot_err(path, e.why))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn loss_curves_and_stick_strips_are_written_and_an_empty_motion_refused() {
        let dir = tempfile::tempdir().unwrap();
        let pts: Vec<(f32, f32)> = (1..50).map(|i| (i as f32, 1.0 / i as f32)).collect();
        let loss = dir.path().join("loss.png");
        loss_curve(&loss, "VQ-VAE training losses: test", &[("total", &pts)]).unwrap();
        // Two frames of a made-up pose (joint j at height 0.07 j), the second further on.
        let frame = |x: f32| std::array::from_fn(|j| [x + 0.01 * j as f32, 0.0, 0.07 * j as f32]);
        let motion = Motion::new(20.0, vec![frame(0.0), frame(0.3)]).unwrap();
        let strip = dir.path().join("strip.png");
        stick_strip(&strip, "\"stand\": test", &motion, 8).unwrap();
        for p in [&loss, &strip] {
            assert_eq!(&std::fs::read(p).unwrap()[1..4], b"PNG", "{}", p.display());
        }
        let empty = Motion::new(20.0, vec![]).unwrap();
        let e = stick_strip(&dir.path().join("e.png"), "empty", &empty, 8).unwrap_err();
        assert!(e.to_string().contains("empty motion"), "{e}");
    }
}
