//! Animated GIFs of frames drawn like any other figure. The palette is fixed by the
//! figure's inks (each blended with white in steps, for the font's anti-aliased edges), so
//! colours do not flicker between frames; each frame after the first stores only the
//! rectangle that changed, with unchanged pixels transparent, which keeps a 10 s animation
//! of a stick figure small.

use std::collections::HashMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use gif::{DisposalMethod, Encoder, Frame, Repeat};
use plotters::prelude::*;

use crate::{Area, DrawResult, FigureError};

/// Blend steps from white to each ink (white itself is the palette's first colour).
const BLEND_STEPS: usize = 7;
/// The colour stored for the transparent index (never shown).
const TRANSPARENT_RGB: [u8; 3] = [255, 0, 255];

/// Frames, rate and size of a written GIF.
#[derive(Clone, Debug, PartialEq)]
pub struct GifSummary {
    /// Frames written.
    pub frames: usize,
    /// Frames per second as stored (GIF delays are whole hundredths of a second).
    pub fps: f64,
    /// Width and height (pixels).
    pub size: (u32, u32),
    /// File size (bytes).
    pub bytes: u64,
}

/// Writes an animated GIF frame by frame.
pub struct GifWriter {
    path: PathBuf,
    /// The file being written, renamed into place by `finish`.
    replacement: atomic_file::Replacement,
    encoder: Encoder<BufWriter<File>>,
    size: (u32, u32),
    delay_cs: u16,
    palette: Vec<[u8; 3]>,
    nearest: HashMap<[u8; 3], u8>,
    previous: Option<Vec<u8>>,
    frames: usize,
}

impl GifWriter {
    /// Starts `path` (written atomically on [`GifWriter::finish`]): `size` (width, height)
    /// pixels, `fps` frames per second, looping; `inks` are the colours the frames are drawn
    /// in besides white (at most 36).
    pub fn create(
        path: &Path,
        size: (u32, u32),
        fps: f64,
        inks: &[RGBColor],
    ) -> Result<Self, FigureError> {
        let err = |e: &dyn std::fmt::Display| FigureError::new(path, e);
        if !(fps.is_finite() && fps > 0.0 && fps <= 100.0) {
            return Err(err(&format!(
                "frame rate {fps} is not in (0, 100] per second"
            )));
        }
        let dims = (u16::try_from(size.0), u16::try_from(size.1));
        let (Ok(w), Ok(h)) = dims else {
            return Err(err(&format!(
                "{}×{} pixels is too large for a GIF",
                size.0, size.1
            )));
        };
        let palette = palette(inks);
        // One index more for the transparent pixels.
        if palette.len() + 1 > 256 {
            return Err(err(&format!(
                "{} inks are more than a GIF palette holds",
                inks.len()
            )));
        }
        let replacement = atomic_file::Replacement::begin(path);
        let file = File::create(replacement.temporary()).map_err(|e| err(&e))?;
        let flat: Vec<u8> = palette
            .iter()
            .chain([&TRANSPARENT_RGB])
            .flatten()
            .copied()
            .collect();
        let mut encoder = Encoder::new(BufWriter::new(file), w, h, &flat).map_err(|e| err(&e))?;
        encoder.set_repeat(Repeat::Infinite).map_err(|e| err(&e))?;
        Ok(Self {
            path: path.to_path_buf(),
            replacement,
            encoder,
            size,
            delay_cs: (100.0 / fps).round().max(1.0) as u16,
            nearest: HashMap::new(),
            palette,
            previous: None,
            frames: 0,
        })
    }

    /// Draws the next frame on white with `draw` and appends it.
    pub fn draw_frame(
        &mut self,
        draw: impl FnOnce(&Area<'_>) -> DrawResult,
    ) -> Result<(), FigureError> {
        let (w, h) = self.size;
        let mut rgb = vec![255u8; (w * h * 3) as usize];
        {
            let area = BitMapBackend::with_buffer(&mut rgb, self.size).into_drawing_area();
            draw(&area).map_err(|e| FigureError::new(&self.path, e))?;
            area.present()
                .map_err(|e| FigureError::new(&self.path, e))?;
        }
        self.push_rgb(&rgb)
    }

    /// Appends a frame given as RGB bytes (row by row, `width × height × 3`).
    pub fn push_rgb(&mut self, rgb: &[u8]) -> Result<(), FigureError> {
        let (w, h) = (self.size.0 as usize, self.size.1 as usize);
        if rgb.len() != w * h * 3 {
            return Err(FigureError::new(
                &self.path,
                format!("a frame of {} bytes is not {w}×{h} RGB", rgb.len()),
            ));
        }
        let indices: Vec<u8> = rgb
            .chunks_exact(3)
            .map(|p| self.index_of([p[0], p[1], p[2]]))
            .collect();
        let frame = match &self.previous {
            None => Frame {
                width: w as u16,
                height: h as u16,
                buffer: indices.as_slice().into(),
                ..self.frame_defaults()
            },
            Some(prev) => changed_part(prev, &indices, w, self.transparent())
                .map(|(left, top, width, height, buffer)| Frame {
                    left,
                    top,
                    width,
                    height,
                    buffer: buffer.into(),
                    transparent: Some(self.transparent()),
                    ..self.frame_defaults()
                })
                // Nothing changed: one transparent pixel keeps the frame's time.
                .unwrap_or_else(|| Frame {
                    width: 1,
                    height: 1,
                    buffer: vec![self.transparent()].into(),
                    transparent: Some(self.transparent()),
                    ..self.frame_defaults()
                }),
        };
        self.encoder
            .write_frame(&frame)
            .map_err(|e| FigureError::new(&self.path, e))?;
        self.previous = Some(indices);
        self.frames += 1;
        Ok(())
    }

    /// Finishes the file (synced, then renamed into place) and says what was written.
    pub fn finish(self) -> Result<GifSummary, FigureError> {
        let writer = self
            .encoder
            .into_inner()
            .map_err(|e| FigureError::new(&self.path, e))?;
        writer
            .into_inner()
            .map_err(|e| FigureError::new(&self.path, e.error()))?;
        self.replacement
            .commit()
            .map_err(|e| FigureError::new(&self.path, e))?;
        let bytes = std::fs::metadata(&self.path)
            .map_err(|e| FigureError::new(&self.path, e))?
            .len();
        Ok(GifSummary {
            frames: self.frames,
            fps: 100.0 / self.delay_cs as f64,
            size: self.size,
            bytes,
        })
    }

    /// The palette index of unchanged pixels: the one after the colours.
    fn transparent(&self) -> u8 {
        self.palette.len() as u8
    }

    fn frame_defaults(&self) -> Frame<'static> {
        Frame {
            delay: self.delay_cs,
            dispose: DisposalMethod::Keep,
            ..Frame::default()
        }
    }

    /// The palette colour nearest to `c` (remembered: a figure has few distinct colours).
    fn index_of(&mut self, c: [u8; 3]) -> u8 {
        let palette = &self.palette;
        *self.nearest.entry(c).or_insert_with(|| {
            let d =
                |p: &[u8; 3]| -> i32 { (0..3).map(|k| (p[k] as i32 - c[k] as i32).pow(2)).sum() };
            (0..palette.len())
                .min_by_key(|&i| d(&palette[i]))
                .expect("the palette has white") as u8
        })
    }
}

/// White, then each ink blended with white in [`BLEND_STEPS`] steps.
fn palette(inks: &[RGBColor]) -> Vec<[u8; 3]> {
    let mut p = vec![[255, 255, 255]];
    for ink in inks {
        for s in 1..=BLEND_STEPS {
            let a = s as f64 / BLEND_STEPS as f64;
            let mix = |c: u8| (255.0 + a * (c as f64 - 255.0)).round() as u8;
            let c = [mix(ink.0), mix(ink.1), mix(ink.2)];
            if !p.contains(&c) {
                p.push(c);
            }
        }
    }
    p
}

/// The bounding rectangle of the pixels of `now` that differ from `prev` (`w` pixels
/// wide), as (left, top, width, height, indices) with unchanged pixels set to
/// `transparent`; `None` when nothing changed.
fn changed_part(
    prev: &[u8],
    now: &[u8],
    w: usize,
    transparent: u8,
) -> Option<(u16, u16, u16, u16, Vec<u8>)> {
    let (mut x0, mut x1, mut y0, mut y1) = (usize::MAX, 0, usize::MAX, 0);
    for (i, (a, b)) in prev.iter().zip(now).enumerate() {
        if a != b {
            let (x, y) = (i % w, i / w);
            (x0, x1, y0, y1) = (x0.min(x), x1.max(x), y0.min(y), y1.max(y));
        }
    }
    if x0 == usize::MAX {
        return None;
    }
    let mut buf = Vec::with_capacity((x1 - x0 + 1) * (y1 - y0 + 1));
    for y in y0..=y1 {
        for x in x0..=x1 {
            let i = y * w + x;
            buf.push(if prev[i] == now[i] {
                transparent
            } else {
                now[i]
            });
        }
    }
    Some((
        x0 as u16,
        y0 as u16,
        (x1 - x0 + 1) as u16,
        (y1 - y0 + 1) as u16,
        buf,
    ))
}

/// A GIF's frames as a viewer shows them.
#[derive(Clone, Debug, PartialEq)]
pub struct GifFrames {
    /// Canvas width (pixels).
    pub width: usize,
    /// Canvas height (pixels).
    pub height: usize,
    /// Each frame's delay (hundredths of a second).
    pub delays_cs: Vec<u16>,
    /// Each frame's full canvas, RGBA row by row.
    pub canvases: Vec<Vec<u8>>,
}

/// Decodes the GIF at `path` (with the `gif` crate's decoder) into full canvases: each
/// frame's rectangle composited over the canvas before it, its transparent pixels leaving
/// what was there (the "keep" disposal [`GifWriter`] writes).
pub fn read_frames(path: &Path) -> Result<GifFrames, FigureError> {
    let err = |e: &dyn std::fmt::Display| FigureError::new(path, e);
    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::RGBA);
    let file = File::open(path).map_err(|e| err(&e))?;
    let mut d = opts.read_info(file).map_err(|e| err(&e))?;
    let (w, h) = (d.width() as usize, d.height() as usize);
    let mut canvas = vec![0u8; w * h * 4];
    let (mut canvases, mut delays_cs) = (Vec::new(), Vec::new());
    while let Some(f) = d.read_next_frame().map_err(|e| err(&e))? {
        let (fw, fh) = (f.width as usize, f.height as usize);
        if f.left as usize + fw > w || f.top as usize + fh > h {
            return Err(err(&"a frame reaches outside the canvas"));
        }
        for y in 0..fh {
            for x in 0..fw {
                let s = (y * fw + x) * 4;
                if f.buffer[s + 3] != 0 {
                    let t = ((f.top as usize + y) * w + f.left as usize + x) * 4;
                    canvas[t..t + 4].copy_from_slice(&f.buffer[s..s + 4]);
                }
            }
        }
        delays_cs.push(f.delay);
        canvases.push(canvas.clone());
    }
    Ok(GifFrames {
        width: w,
        height: h,
        delays_cs,
        canvases,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frames_decode_to_what_was_drawn() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("a.gif");
        let red = RGBColor(210, 50, 40);
        let mut g = GifWriter::create(&path, (120, 80), 12.5, &[BLACK, red]).unwrap();
        for i in 0..5 {
            g.draw_frame(|a| {
                a.draw(&Rectangle::new(
                    [(10 + 10 * i, 20), (30 + 10 * i, 40)],
                    red.filled(),
                ))?;
                crate::text(14.0, BLACK).draw(a, &format!("t = {i}"), (60, 60))
            })
            .unwrap();
        }
        // An unchanged frame still counts.
        g.draw_frame(|a| {
            a.draw(&Rectangle::new([(50, 20), (70, 40)], red.filled()))?;
            crate::text(14.0, BLACK).draw(a, "t = 4", (60, 60))
        })
        .unwrap();
        let s = g.finish().unwrap();
        assert_eq!(s.frames, 6);
        assert_eq!(s.fps, 12.5);
        assert_eq!(s.bytes, std::fs::metadata(&path).unwrap().len());
        assert_eq!(
            std::fs::read_dir(dir.path()).unwrap().count(),
            1,
            "a temporary file left"
        );
        let read = read_frames(&path).unwrap();
        assert_eq!((read.width, read.height), (120, 80));
        assert!(read.delays_cs.iter().all(|&d| d == 8));
        let frames = read.canvases;
        assert_eq!(frames.len(), 6);
        let px =
            |f: &Vec<u8>, x: usize, y: usize| f[(y * 120 + x) * 4..(y * 120 + x) * 4 + 3].to_vec();
        // The square moved: red where it is, white where it was.
        assert_eq!(px(&frames[0], 15, 30), vec![210, 50, 40]);
        assert_eq!(px(&frames[4], 15, 30), vec![255, 255, 255]);
        assert_eq!(px(&frames[4], 55, 30), vec![210, 50, 40]);
        assert_eq!(frames[4], frames[5]);
        assert_ne!(frames[0], frames[1]);
    }

    #[test]
    fn bad_settings_are_refused_with_the_reason() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.gif");
        let e = GifWriter::create(&p, (100, 100), 0.0, &[BLACK])
            .err()
            .unwrap();
        assert!(e.to_string().contains("frame rate 0"), "{e}");
        let e = GifWriter::create(&p, (70_000, 10), 10.0, &[BLACK])
            .err()
            .unwrap();
        assert!(e.to_string().contains("too large"), "{e}");
        let mut g = GifWriter::create(&p, (10, 10), 10.0, &[BLACK]).unwrap();
        let e = g.push_rgb(&[0; 12]).err().unwrap();
        assert!(e.to_string().contains("not 10×10 RGB"), "{e}");
    }
}
