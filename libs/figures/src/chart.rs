//! Line charts (training curves, losses): the header with title and legend, then axes with
//! ticks, tick labels and axis labels, a light grid, and one line per curve.

use std::ops::Range;
use std::path::Path;

use plotters::coord::ranged1d::Ranged;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::font::{HPos, VPos, text};
use crate::header::{LegendEntry, header};
use crate::{Area, DrawResult, FigureError, compact_number, save_png};

/// The chart context a [`LineChart`] draws in.
type Chart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// One line of a chart.
#[derive(Clone, Debug, PartialEq)]
pub struct Curve {
    /// Its legend label.
    pub label: String,
    /// Its colour.
    pub color: RGBColor,
    /// Its points (x, y), in x order.
    pub points: Vec<(f64, f64)>,
}

/// A chart of curves against one x axis.
#[derive(Clone, Debug, PartialEq)]
pub struct LineChart {
    /// Title: what is plotted, of which skill or run.
    pub title: String,
    /// The x axis' label, with its unit.
    pub x_label: String,
    /// The y axis' label, with its unit.
    pub y_label: String,
    /// The y range (default: the data's, with a margin).
    pub y_range: Option<Range<f64>>,
    /// A logarithmic y axis (points at or below 0 are left out).
    pub log_y: bool,
    /// The curves.
    pub curves: Vec<Curve>,
}

impl LineChart {
    /// Size of a saved chart (pixels).
    pub const SIZE: (u32, u32) = (800, 460);

    /// Writes the chart to `path` as PNG (atomically); a chart without points writes nothing.
    pub fn save(&self, path: &Path) -> Result<(), FigureError> {
        if self.points().next().is_none() {
            return Ok(());
        }
        save_png(path, Self::SIZE, |area| self.draw(area))
    }

    /// Draws the chart onto `area`.
    pub fn draw(&self, area: &Area<'_>) -> DrawResult {
        let legend: Vec<LegendEntry> = self
            .curves
            .iter()
            .map(|c| LegendEntry::line(&c.label, c.color))
            .collect();
        let body = header(area, &self.title, &legend)?;
        let (xr, yr) = self.ranges();
        let chart = ChartBuilder::on(&body)
            .margin_left(8)
            .margin_right(24)
            .margin_top(8)
            .margin_bottom(6)
            .x_label_area_size(48)
            .y_label_area_size(72)
            .build_cartesian_2d(xr.clone(), yr.clone())?;
        self.axes(area, &chart, xr, yr)?;
        for c in &self.curves {
            let pts: Vec<(f64, f64)> = c.points.iter().filter_map(|&p| self.plotted(p)).collect();
            let plot = chart.plotting_area();
            // A lone point is a dot: a line through it would not show.
            match pts.as_slice() {
                [p] => plot.draw(&Circle::new(*p, 4, c.color.filled())),
                _ => plot.draw(&PathElement::new(pts, c.color.stroke_width(2))),
            }?;
        }
        Ok(())
    }

    /// Grid lines at the axes' key values, the two axes, their ticks and tick labels, and
    /// the axis labels (the y one turned to read upwards).
    fn axes(
        &self,
        area: &Area<'_>,
        chart: &Chart<'_, '_>,
        xr: Range<f64>,
        yr: Range<f64>,
    ) -> DrawResult {
        let base = area.get_base_pixel();
        let at = |x: f64, y: f64| {
            let (u, v) = chart.backend_coord(&(x, y));
            (u - base.0, v - base.1)
        };
        let xs = RangedCoordf64::from(xr.clone()).key_points(10);
        let ys = RangedCoordf64::from(yr.clone()).key_points(8);
        let plot = chart.plotting_area();
        let grid = RGBColor(225, 225, 225);
        for &x in &xs {
            plot.draw(&PathElement::new(vec![(x, yr.start), (x, yr.end)], grid))?;
        }
        for &y in &ys {
            plot.draw(&PathElement::new(vec![(xr.start, y), (xr.end, y)], grid))?;
        }
        let (left, bottom) = at(xr.start, yr.start);
        let (right, top) = at(xr.end, yr.end);
        area.draw(&PathElement::new(
            vec![(left, top), (left, bottom), (right, bottom)],
            BLACK,
        ))?;
        let label = text(13.0, BLACK);
        for &x in &xs {
            let (u, v) = at(x, yr.start);
            area.draw(&PathElement::new(vec![(u, v), (u, v + 5)], BLACK))?;
            label
                .anchor(HPos::Center, VPos::Top)
                .draw(area, &compact_number(x), (u, v + 8))?;
        }
        for &y in &ys {
            let (u, v) = at(xr.start, y);
            area.draw(&PathElement::new(vec![(u - 5, v), (u, v)], BLACK))?;
            let s = if self.log_y {
                log_tick(y)
            } else {
                compact_number(y)
            };
            label
                .anchor(HPos::Right, VPos::Center)
                .draw(area, &s, (u - 8, v))?;
        }
        let desc = text(15.0, BLACK);
        desc.anchor(HPos::Center, VPos::Top).draw(
            area,
            &self.x_label,
            ((left + right) / 2, bottom + 27),
        )?;
        desc.vertical().anchor(HPos::Center, VPos::Top).draw(
            area,
            &self.y_label,
            (left - 68, (top + bottom) / 2),
        )
    }

    /// A point as plotted (y as log10 on a log axis), or `None` when it cannot be.
    fn plotted(&self, (x, y): (f64, f64)) -> Option<(f64, f64)> {
        let y = if self.log_y {
            (y > 0.0).then(|| y.log10())?
        } else {
            y
        };
        (x.is_finite() && y.is_finite()).then_some((x, y))
    }

    /// Every plotted point of every curve.
    fn points(&self) -> impl Iterator<Item = (f64, f64)> + '_ {
        self.curves
            .iter()
            .flat_map(|c| c.points.iter().filter_map(|&p| self.plotted(p)))
    }

    /// The x range of the data and the y range (given, or the data's with a 5 % margin), in
    /// plotted units.
    fn ranges(&self) -> (Range<f64>, Range<f64>) {
        let span = |lo: f64, hi: f64| {
            if hi > lo { lo..hi } else { lo - 0.5..lo + 0.5 }
        };
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for (x, y) in self.points() {
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
        let y = match &self.y_range {
            Some(r) if self.log_y => r.start.log10()..r.end.log10(),
            Some(r) => r.clone(),
            None => {
                let pad = 0.05 * (y1 - y0);
                span(y0 - pad, y1 + pad)
            }
        };
        (span(x0.min(0.0), x1), y)
    }
}

/// A tick label on a log10 axis: the value itself, to two significant digits.
fn log_tick(v: f64) -> String {
    let x = 10f64.powf(v);
    if (0.01..10_000.0).contains(&x) {
        let digits = (1 - x.log10().floor() as i32).max(0) as usize;
        format!("{x:.digits$}")
    } else {
        format!("{x:.1e}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::header::HEADER_PX;

    /// Dark pixels (all channels below 100) in the rectangle [x0, x1) × [y0, y1) of an RGB
    /// image `w` pixels wide.
    fn dark_pixels(
        rgb: &[u8],
        w: usize,
        (x0, x1): (usize, usize),
        (y0, y1): (usize, usize),
    ) -> usize {
        (y0..y1)
            .flat_map(|y| (x0..x1).map(move |x| (y * w + x) * 3))
            .filter(|&i| rgb[i] < 100 && rgb[i + 1] < 100 && rgb[i + 2] < 100)
            .count()
    }

    fn chart() -> LineChart {
        LineChart {
            title: "reward curve: wave_to_a_friend".into(),
            x_label: "environment steps".into(),
            y_label: "mean per iteration (0-1)".into(),
            y_range: Some(0.0..1.05),
            log_y: false,
            curves: vec![
                Curve {
                    label: "task reward".into(),
                    color: RGBColor(210, 50, 40),
                    points: (0..20)
                        .map(|i| (i as f64 * 4096.0, i as f64 / 20.0))
                        .collect(),
                },
                Curve {
                    label: "style reward".into(),
                    color: RGBColor(31, 90, 200),
                    points: (0..20).map(|i| (i as f64 * 4096.0, 0.5)).collect(),
                },
            ],
        }
    }

    /// Renders the chart into an RGB buffer.
    fn render(c: &LineChart) -> Vec<u8> {
        let (w, h) = LineChart::SIZE;
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
            c.draw(&area).unwrap();
            area.present().unwrap();
        }
        rgb
    }

    #[test]
    fn title_legend_and_tick_labels_are_drawn_as_text() {
        let c = chart();
        let rgb = render(&c);
        let w = LineChart::SIZE.0 as usize;
        // The title line: text across its first ~300 pixels, nothing but text there.
        let title = dark_pixels(&rgb, w, (12, 320), (0, 32));
        assert!(title > 400, "title: {title} dark pixels");
        // The legend line, right of the first swatch (22 px line + gap): its label's glyphs
        // are black; the swatch itself is red, not dark.
        let legend = dark_pixels(&rgb, w, (40, 140), (32, HEADER_PX as usize));
        assert!(legend > 100, "legend label: {legend} dark pixels");
        // The y tick labels left of the axis, below the header.
        let h = LineChart::SIZE.1 as usize;
        let ticks = dark_pixels(&rgb, w, (20, 64), (HEADER_PX as usize + 10, h - 50));
        assert!(ticks > 100, "y tick labels: {ticks} dark pixels");
        // Without a title the title line is blank: the pixels were the text's.
        let blank = render(&LineChart {
            title: String::new(),
            ..c
        });
        assert_eq!(dark_pixels(&blank, w, (12, 320), (0, 32)), 0);
    }

    #[test]
    fn log_axis_ticks_read_as_values() {
        assert_eq!(log_tick(0.0), "1.0");
        assert_eq!(log_tick(-1.0), "0.10");
        assert_eq!(log_tick(2.0), "100");
        assert_eq!(log_tick(-3.0), "1.0e-3");
    }

    #[test]
    fn saved_chart_is_a_png_and_an_empty_one_writes_nothing() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("c.png");
        chart().save(&p).unwrap();
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(&bytes[1..4], b"PNG");
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "a temporary file left"
        );
        let empty = dir.path().join("e.png");
        LineChart {
            curves: vec![],
            ..chart()
        }
        .save(&empty)
        .unwrap();
        assert!(!empty.exists());
    }
}
