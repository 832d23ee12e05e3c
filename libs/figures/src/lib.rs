//! `figures`: the one way the project draws a figure.
//!
//! Every PNG and GIF the project writes (reward curves, text-to-motion losses, retargeted
//! motion frames, the animation of a learned skill) is drawn with plotters' bitmap backend
//! and set up here: the font the project carries ([`font`]), a header with the title and
//! the legend ([`header`]), axes with ticks and labels ([`LineChart`]), a height scale in
//! metres for stick figures ([`height_ruler`]), PNG files written
//! atomically ([`save_png`]) and animated GIFs ([`GifWriter`]). A leaf crate, so that the
//! trainer, retarget and text_to_motion can all depend on it.

pub mod chart;
pub mod font;
pub mod gif_writer;
pub mod header;
pub mod ruler;

use std::path::{Path, PathBuf};

pub use chart::{Curve, LineChart};
pub use font::{HPos, Text, VPos, text};
pub use gif_writer::{GifFrames, GifSummary, GifWriter, read_frames};
pub use header::{HEADER_PX, LegendEntry, Mark, header};
/// The plotters the figures are drawn with (one version and feature set for the workspace).
pub use plotters;
pub use ruler::{RULER_PX, height_ruler};

use plotters::coord::Shift;
use plotters::prelude::*;

/// A figure could not be drawn or written.
#[derive(Debug, thiserror::Error)]
#[error("figure {path}: {why}")]
pub struct FigureError {
    /// The file being written.
    pub path: PathBuf,
    /// What went wrong.
    pub why: String,
}

impl FigureError {
    /// A failure writing `path`.
    pub fn new(path: &Path, why: impl std::fmt::Display) -> Self {
        Self {
            path: path.to_path_buf(),
            why: why.to_string(),
        }
    }
}

/// A drawing area on the bitmap backend, as figures draw on it.
pub type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;

/// Drawing onto an area failed: plotters' error, as text (the caller names the file, in a
/// [`FigureError`]).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct DrawError(pub String);

impl<E: std::error::Error + Send + Sync> From<DrawingAreaErrorKind<E>> for DrawError {
    fn from(e: DrawingAreaErrorKind<E>) -> Self {
        DrawError(e.to_string())
    }
}

/// Result of drawing onto an area.
pub type DrawResult<T = ()> = Result<T, DrawError>;

/// Draws a `size` (width, height) pixel figure on white with `draw` and writes it to `path`
/// as PNG, atomically (a temporary file beside it, synced, then renamed).
pub fn save_png(
    path: &Path,
    size: (u32, u32),
    draw: impl FnOnce(&Area<'_>) -> DrawResult,
) -> Result<(), FigureError> {
    let replacement = atomic_file::Replacement::begin(path);
    {
        let root = BitMapBackend::new(replacement.temporary(), size).into_drawing_area();
        root.fill(&WHITE).map_err(|e| FigureError::new(path, e))?;
        draw(&root).map_err(|e| FigureError::new(path, e))?;
        root.present().map_err(|e| FigureError::new(path, e))?;
    }
    replacement.commit().map_err(|e| FigureError::new(path, e))
}

/// A tick label for a count or a quantity that spans decades: 0, 250, 1.5k, 40k, 2.5M.
pub fn compact_number(v: f64) -> String {
    let a = v.abs();
    let (scaled, suffix) = if a >= 1e6 {
        (v / 1e6, "M")
    } else if a >= 1e3 {
        (v / 1e3, "k")
    } else {
        (v, "")
    };
    let s = format!("{scaled:.2}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    format!("{s}{suffix}")
}

/// Colours of the series of one figure, in order (distinct on white, and in greyscale).
pub const SERIES_COLORS: [RGBColor; 6] = [
    RGBColor(31, 90, 200),
    RGBColor(210, 50, 40),
    RGBColor(40, 150, 60),
    RGBColor(0, 0, 0),
    RGBColor(190, 60, 190),
    RGBColor(230, 140, 20),
];

/// The inks of the project's drawings of bodies, one meaning each across every figure and
/// animation (retargeting frames, skill animations).
pub mod ink {
    use plotters::style::RGBColor;

    /// The simulated or retargeted Digit.
    pub const ROBOT: RGBColor = RGBColor(200, 50, 40);
    /// Digit's closed-loop rods.
    pub const ROD: RGBColor = RGBColor(230, 140, 60);
    /// The human motion.
    pub const HUMAN: RGBColor = RGBColor(40, 90, 200);
    /// The reference motion shown behind the robot.
    pub const GHOST: RGBColor = RGBColor(165, 185, 225);
    /// Hand and foot targets.
    pub const TARGET: RGBColor = RGBColor(30, 160, 60);
    /// The ground line.
    pub const GROUND: RGBColor = RGBColor(140, 140, 140);
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn compact_numbers_read_as_counts() {
        assert_eq!(compact_number(0.0), "0");
        assert_eq!(compact_number(250.0), "250");
        assert_eq!(compact_number(1500.0), "1.5k");
        assert_eq!(compact_number(40_960.0), "40.96k");
        assert_eq!(compact_number(2_500_000.0), "2.5M");
        assert_eq!(compact_number(0.25), "0.25");
    }
}
