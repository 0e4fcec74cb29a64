//! Helpers shared by the plot tests: decode a PNG back into pixels, count colours, make a
//! synthetic Fig. 4 series. Owns no assertions of its own.

#![allow(dead_code)]

use std::fs::File;
use std::path::Path;

use hillsim::plant::Phase;
use hillsim::report::plot::Fig4Series;
use plotters::style::RGBColor;

/// A decoded 8-bit RGB picture.
pub struct Picture {
    pub width: u32,
    pub height: u32,
    pub rgb: Vec<[u8; 3]>,
}

impl Picture {
    /// Decodes the PNG at `path`; panics with the reason when it is no 8-bit RGB(A) PNG.
    pub fn read(path: &Path) -> Picture {
        let file = File::open(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        let mut reader = png::Decoder::new(file)
            .read_info()
            .unwrap_or_else(|e| panic!("{} is no PNG: {e}", path.display()));
        let mut buf = vec![0; reader.output_buffer_size()];
        let info = reader.next_frame(&mut buf).expect("PNG frame");
        assert_eq!(info.bit_depth, png::BitDepth::Eight, "bit depth");
        let channels = match info.color_type {
            png::ColorType::Rgb => 3,
            png::ColorType::Rgba => 4,
            other => panic!("unexpected colour type {other:?}"),
        };
        let rgb = buf[..info.buffer_size()]
            .chunks_exact(channels)
            .map(|p| [p[0], p[1], p[2]])
            .collect();
        Picture {
            width: info.width,
            height: info.height,
            rgb,
        }
    }

    /// Pixels of exactly `colour`.
    pub fn count(&self, colour: RGBColor) -> usize {
        let c = [colour.0, colour.1, colour.2];
        self.rgb.iter().filter(|p| **p == c).count()
    }

    /// Pixels in rows `rows` darker than `level` in every channel (text is drawn black).
    pub fn dark_in_rows(&self, rows: std::ops::Range<u32>, level: u8) -> usize {
        let w = self.width as usize;
        self.rgb[rows.start as usize * w..rows.end as usize * w]
            .iter()
            .filter(|p| p.iter().all(|c| *c < level))
            .count()
    }

    /// The rows of the plot frame's top and bottom lines: the first and the last row with
    /// more than half of its pixels dark.
    pub fn frame_rows(&self) -> (u32, u32) {
        let full = |y: &u32| self.dark_in_rows(*y..*y + 1, 60) > self.width as usize / 2;
        let top = (0..self.height)
            .find(full)
            .expect("the picture has a frame");
        let bottom = (0..self.height)
            .rev()
            .find(full)
            .expect("the picture has a frame");
        (top, bottom)
    }

    /// Dark pixels above the frame's top line, and below its bottom line past the tick marks
    /// (from the first blank row under it): only text goes there (the title above; tick
    /// labels and the legend below), curves, bands and marks are drawn inside. Both are 0 on
    /// a picture drawn without a font.
    pub fn text_outside_frame(&self) -> (usize, usize) {
        let (top, bottom) = self.frame_rows();
        let blank = (bottom + 1..self.height)
            .find(|y| self.dark_in_rows(*y..*y + 1, 60) == 0)
            .unwrap_or(self.height);
        (
            self.dark_in_rows(0..top, 60),
            self.dark_in_rows(blank..self.height, 60),
        )
    }

    /// Pixels of exactly `colour` in rows `rows`.
    pub fn count_in_rows(&self, colour: RGBColor, rows: std::ops::Range<u32>) -> usize {
        let (w, c) = (self.width as usize, [colour.0, colour.1, colour.2]);
        self.rgb[rows.start as usize * w..rows.end as usize * w]
            .iter()
            .filter(|p| **p == c)
            .count()
    }

    /// Rows among `rows` with at least one pixel of exactly `colour`: how tall it is drawn.
    pub fn rows_with(&self, colour: RGBColor, rows: std::ops::Range<u32>) -> usize {
        let (w, c) = (self.width as usize, [colour.0, colour.1, colour.2]);
        rows.filter(|&r| self.rgb[r as usize * w..(r as usize + 1) * w].contains(&c))
            .count()
    }

    /// Number of distinct colours.
    pub fn distinct_colours(&self) -> usize {
        let mut all: Vec<[u8; 3]> = self.rgb.clone();
        all.sort_unstable();
        all.dedup();
        all.len()
    }
}

/// A hill start made up for the tests: clutch ramp, elastic zone, a short roll-back, move-off.
pub fn synthetic_start() -> Fig4Series {
    let mut s = Fig4Series::default();
    for i in 0..=600 {
        let t = i as f64 * 0.01;
        let (phase, x, v) = if t < 0.5 {
            (Phase::Stationary, 0.0, 0.0)
        } else if t < 1.5 {
            (Phase::Elastic, 0.008 * (t - 0.5), 0.008)
        } else if t < 2.0 {
            let v = -0.05 * (t - 1.5).sin();
            (Phase::Rollback, 0.008 - 0.01 * (t - 1.5), v)
        } else {
            let d = t - 2.0;
            (Phase::Rolling, 0.003 + 0.1 * d * d, 0.2 * d)
        };
        let mk = 9000.0 * (t / 3.0).min(1.0);
        let mfw = if phase == Phase::Stationary {
            mk
        } else {
            mk - 600.0 * (3.0 * t).sin()
        };
        s.push(t, mk, mfw, v, x, phase);
    }
    s
}
