//! The height scale of the stick-figure figures: a vertical axis in metres beside the
//! figures, so that heights and strides can be read off them.

use plotters::prelude::*;

use crate::font::{HPos, VPos, text};
use crate::{Area, DrawResult};

/// Width the ruler takes at the left of a figure (pixels).
pub const RULER_PX: i32 = 48;

/// Draws a vertical axis at `x` (pixels) from the floor at `floor_y` up to `top_m` metres,
/// `px_per_m` pixels per metre, with a tick every 0.25 m and a label every 0.5 m.
pub fn height_ruler(
    area: &Area<'_>,
    x: i32,
    floor_y: i32,
    px_per_m: f64,
    top_m: f64,
) -> DrawResult {
    let y = |m: f64| floor_y - (m * px_per_m).round() as i32;
    area.draw(&PathElement::new(vec![(x, y(0.0)), (x, y(top_m))], BLACK))?;
    let style = text(12.0, BLACK).anchor(HPos::Right, VPos::Center);
    let quarters = (top_m / 0.25).floor() as i32;
    for q in 0..=quarters {
        let m = q as f64 * 0.25;
        let long = q % 2 == 0;
        let tick = if long { 6 } else { 3 };
        area.draw(&PathElement::new(vec![(x - tick, y(m)), (x, y(m))], BLACK))?;
        if long {
            let label = if q == quarters - quarters % 2 {
                format!("{m:.1} m")
            } else {
                format!("{m:.1}")
            };
            style.draw(area, &label, (x - 8, y(m)))?;
        }
    }
    Ok(())
}
