//! The header strip every figure starts with: its title on the first line, its legend (a
//! swatch and a label per entry) on the second.

use plotters::prelude::*;

use crate::font::text;
use crate::{Area, DrawResult};

/// Height of the header strip (pixels).
pub const HEADER_PX: u32 = 58;
/// Title text size (pixels).
const TITLE_PX: f64 = 20.0;
/// Legend text size (pixels).
const LEGEND_PX: f64 = 15.0;
/// Left margin of the header's text (pixels).
const LEFT_PX: i32 = 12;
/// Top of the legend line (pixels from the header's top).
const LEGEND_TOP_PX: i32 = 34;

/// How a legend entry's swatch is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mark {
    /// A line segment of the given stroke width: a curve or a limb.
    Line(u32),
    /// A filled dot: points, targets.
    Dot,
}

/// One entry of a legend.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendEntry {
    /// What the colour stands for.
    pub label: String,
    /// Its colour.
    pub color: RGBColor,
    /// Its swatch.
    pub mark: Mark,
}

impl LegendEntry {
    /// An entry drawn as a line of width 3.
    pub fn line(label: impl Into<String>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            color,
            mark: Mark::Line(3),
        }
    }

    /// An entry drawn as a dot.
    pub fn dot(label: impl Into<String>, color: RGBColor) -> Self {
        Self {
            label: label.into(),
            color,
            mark: Mark::Dot,
        }
    }
}

/// Draws `title` and `legend` across the top [`HEADER_PX`] of `area` and returns the area
/// below it, where the figure goes.
pub fn header<'a>(area: &Area<'a>, title: &str, legend: &[LegendEntry]) -> DrawResult<Area<'a>> {
    let (top, body) = area.split_vertically(HEADER_PX);
    text(TITLE_PX, BLACK).draw(&top, title, (LEFT_PX, 8))?;
    draw_legend(&top, legend)?;
    Ok(body)
}

/// The legend line: swatch, label, gap, next entry.
fn draw_legend(top: &Area<'_>, legend: &[LegendEntry]) -> DrawResult {
    let style = text(LEGEND_PX, BLACK);
    let mid = LEGEND_TOP_PX + (LEGEND_PX / 2.0) as i32;
    let mut x = LEFT_PX;
    for e in legend {
        match e.mark {
            Mark::Line(w) => top.draw(&PathElement::new(
                vec![(x, mid), (x + 22, mid)],
                e.color.stroke_width(w),
            )),
            Mark::Dot => top.draw(&Circle::new((x + 11, mid), 4, e.color.filled())),
        }?;
        style.draw(top, &e.label, (x + 28, LEGEND_TOP_PX))?;
        let (w, _) = style.size_of(&e.label);
        x += 28 + w as i32 + 22;
    }
    Ok(())
}
