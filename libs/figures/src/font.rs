//! Text in every figure: the Go font (regular, BSD licence, beside it in `fonts/`), compiled
//! into the binary so that text renders on a machine without fonts, laid out and
//! rasterised with ab_glyph (pure Rust) and blended onto the bitmap pixel by pixel.
//! (Plotters' own ab_glyph text drops each glyph's left side bearing, which spaces letters
//! unevenly; figures draw all their text here instead.)

use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, GlyphId, PxScale, ScaleFont, point};
use plotters::prelude::*;
pub use plotters::style::text_anchor::{HPos, VPos};

use crate::{Area, DrawError, DrawResult};

/// The TrueType font carried by the project.
static GO_REGULAR: &[u8] = include_bytes!("../fonts/Go-Regular.ttf");

/// The carried font, parsed once.
fn font() -> &'static FontRef<'static> {
    static FONT: OnceLock<FontRef<'static>> = OnceLock::new();
    FONT.get_or_init(|| {
        // Compiled in and tested: not reachable from any input.
        FontRef::try_from_slice(GO_REGULAR).expect("the carried font fonts/Go-Regular.ttf parses")
    })
}

/// How a piece of text is drawn: size, colour, which point of it the position names, and
/// whether it reads left to right or bottom to top (a y axis' label).
#[derive(Clone, Copy)]
pub struct Text {
    size: f32,
    color: RGBColor,
    h: HPos,
    v: VPos,
    vertical: bool,
}

/// Text `size` pixels high (ascent to descent) in `color`, positioned by its top left.
pub fn text(size: f64, color: RGBColor) -> Text {
    Text {
        size: size as f32,
        color,
        h: HPos::Left,
        v: VPos::Top,
        vertical: false,
    }
}

impl Text {
    /// Positioned by the point `h`, `v` of its box instead.
    pub fn anchor(self, h: HPos, v: VPos) -> Self {
        Self { h, v, ..self }
    }

    /// Turned a quarter left: reads bottom to top (anchors name the unturned box).
    pub fn vertical(self) -> Self {
        Self {
            vertical: true,
            ..self
        }
    }

    /// Width and height of `s`'s box (pixels, unturned).
    pub fn size_of(&self, s: &str) -> (u32, u32) {
        let f = font().as_scaled(PxScale::from(self.size));
        let w = layout(s, self.size)
            .last()
            .map_or(0.0, |&(id, x)| x + f.h_advance(id));
        (w.ceil() as u32, (f.ascent() - f.descent()).ceil() as u32)
    }

    /// Draws `s` on `area` at `pos` (area pixels).
    pub fn draw(&self, area: &Area<'_>, s: &str, pos: (i32, i32)) -> DrawResult {
        let (w, h) = self.size_of(s);
        let dx = match self.h {
            HPos::Left => 0,
            HPos::Center => w as i32 / 2,
            HPos::Right => w as i32,
        };
        let dy = match self.v {
            VPos::Top => 0,
            VPos::Center => h as i32 / 2,
            VPos::Bottom => h as i32,
        };
        let ascent = font().as_scaled(PxScale::from(self.size)).ascent();
        // Offsets of the glyphs' pixels from the box's top left, unturned.
        let mut err = None;
        for (id, x) in layout(s, self.size) {
            let glyph = id.with_scale_and_position(self.size, point(x, ascent));
            let Some(outline) = font().outline_glyph(glyph) else {
                continue;
            };
            let b = outline.px_bounds();
            outline.draw(|gx, gy, coverage| {
                let (u, v) = (
                    b.min.x as i32 + gx as i32 - dx,
                    b.min.y as i32 + gy as i32 - dy,
                );
                let p = if self.vertical {
                    (pos.0 + v, pos.1 - u)
                } else {
                    (pos.0 + u, pos.1 + v)
                };
                if coverage > 0.0
                    && err.is_none()
                    && let Err(e) = area.draw_pixel(p, &self.color.mix(coverage.min(1.0) as f64))
                {
                    err = Some(DrawError::from(e));
                }
            });
        }
        err.map_or(Ok(()), Err)
    }
}

/// Each character's glyph and the x of its origin (pixels, kerned).
fn layout(s: &str, size: f32) -> Vec<(GlyphId, f32)> {
    let f = font().as_scaled(PxScale::from(size));
    let mut x = 0.0;
    let mut prev: Option<GlyphId> = None;
    s.chars()
        .map(|c| {
            let id = f.glyph_id(c);
            if let Some(p) = prev {
                x += f.kern(p, id);
            }
            let at = (id, x);
            x += f.h_advance(id);
            prev = Some(id);
            at
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_carried_font_has_every_glyph_the_figures_use() {
        let f = font();
        for c in
            "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789 .,:;()[]/%−–+-=×→\"'_"
                .chars()
        {
            assert_ne!(f.glyph_id(c).0, 0, "{c:?} has no glyph");
        }
    }

    #[test]
    fn wider_text_measures_wider_and_anchors_move_it() {
        let t = text(20.0, BLACK);
        let (w1, h) = t.size_of("1");
        let (w10, _) = t.size_of("10 s");
        assert!(w10 > 2 * w1, "{w1} {w10}");
        assert!((18..=26).contains(&h), "{h}");
        let mut rgb = vec![255u8; 100 * 40 * 3];
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (100, 40)).into_drawing_area();
            t.anchor(HPos::Right, VPos::Top)
                .draw(&area, "10", (100, 0))
                .unwrap();
        }
        // Right-anchored at the right edge: ink in the right half only.
        let ink_at = |x0: usize, x1: usize| {
            (0..40)
                .flat_map(|y| (x0..x1).map(move |x| (y * 100 + x) * 3))
                .filter(|&i| rgb[i] < 128)
                .count()
        };
        assert!(ink_at(70, 100) > 20);
        assert_eq!(ink_at(0, 50), 0);
    }
}
