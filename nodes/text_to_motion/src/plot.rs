//! PNG figures without fonts (plotters' bitmap backend): loss curves and strips of
//! stick figures, as the paper's motion-frame figures.

use std::path::Path;

use human_motion::Motion;
use human_motion::skeleton::PARENTS;
use plotters::prelude::*;

use crate::error::{Error, Result};

fn plot_err(path: &Path, e: impl std::fmt::Display) -> Error {
    Error::Plot {
        path: path.to_path_buf(),
        reason: e.to_string(),
    }
}

const COLORS: [RGBColor; 4] = [BLUE, RED, GREEN, MAGENTA];

/// Loss curves (x: step, y: log10 loss), one colour per series, with axes and a
/// grid line at every power of ten; written atomically.
pub fn loss_curve(path: &Path, series: &[&[(f32, f32)]]) -> Result<()> {
    let (w, h) = (800i32, 400i32);
    let pts: Vec<&(f32, f32)> = series
        .iter()
        .flat_map(|s| s.iter())
        .filter(|p| p.1 > 0.0)
        .collect();
    if pts.is_empty() {
        return Ok(());
    }
    let xmax = pts.iter().map(|p| p.0).fold(1.0f32, f32::max);
    let ly: Vec<f32> = pts.iter().map(|p| p.1.log10()).collect();
    let (ymin, ymax) = (
        ly.iter().cloned().fold(f32::INFINITY, f32::min).floor(),
        ly.iter()
            .cloned()
            .fold(f32::NEG_INFINITY, f32::max)
            .ceil()
            .max(ly[0].floor() + 1.0),
    );
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (w as u32, h as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        let (l, r, t, b) = (40, w - 20, 20, h - 30);
        let px = |x: f32| l + ((x / xmax) * (r - l) as f32) as i32;
        let py = |y: f32| b - (((y - ymin) / (ymax - ymin).max(1e-6)) * (b - t) as f32) as i32;
        let mut decade = ymin;
        while decade <= ymax {
            root.draw(&PathElement::new(
                vec![(l, py(decade)), (r, py(decade))],
                RGBColor(220, 220, 220),
            ))
            .map_err(|e| plot_err(path, e))?;
            decade += 1.0;
        }
        root.draw(&PathElement::new(vec![(l, t), (l, b), (r, b)], BLACK))
            .map_err(|e| plot_err(path, e))?;
        for (i, s) in series.iter().enumerate() {
            let line: Vec<(i32, i32)> = s
                .iter()
                .filter(|p| p.1 > 0.0)
                .map(|p| (px(p.0), py(p.1.log10())))
                .collect();
            root.draw(&PathElement::new(
                line,
                COLORS[i % COLORS.len()].stroke_width(2),
            ))
            .map_err(|e| plot_err(path, e))?;
        }
        root.present().map_err(|e| plot_err(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}

/// A strip of `count` stick figures (side view: x forward to the right, z up), evenly
/// spaced in time, each drawn at its place along x so travel shows; left limbs blue,
/// right limbs red.
pub fn stick_strip(path: &Path, motion: &Motion, count: usize) -> Result<()> {
    let n = motion.num_frames();
    if n == 0 {
        return Err(plot_err(path, "empty motion"));
    }
    let count = count.clamp(1, n);
    let frames: Vec<usize> = (0..count)
        .map(|i| i * (n - 1) / (count - 1).max(1))
        .collect();
    let cell = 160i32;
    let (w, h) = (cell * count as i32, 240i32);
    let scale = 120.0; // pixels per metre
    let tmp = path.with_extension("tmp.png");
    {
        let root = BitMapBackend::new(&tmp, (w as u32, h as u32)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| plot_err(path, e))?;
        let ground = h - 25;
        root.draw(&PathElement::new(
            vec![(0, ground), (w, ground)],
            RGBColor(160, 160, 160),
        ))
        .map_err(|e| plot_err(path, e))?;
        for (i, &t) in frames.iter().enumerate() {
            // Each figure centred on its pelvis in its own cell.
            let cx = cell * i as i32 + cell / 2;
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
                        BLUE
                    } else if name.starts_with("right") {
                        RED
                    } else {
                        BLACK
                    };
                    root.draw(&PathElement::new(vec![p(*pj), p(j)], color.stroke_width(3)))
                        .map_err(|e| plot_err(path, e))?;
                }
            }
            root.draw(&Circle::new(p(15), 7, BLACK.stroke_width(2)))
                .map_err(|e| plot_err(path, e))?;
        }
        root.present().map_err(|e| plot_err(path, e))?;
    }
    std::fs::rename(&tmp, path).map_err(|e| Error::io(path, e))
}
