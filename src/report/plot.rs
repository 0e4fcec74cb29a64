//! The paper's Fig. 4 as a PNG picture of a run (`plot.png` of a run's output folder).
//!
//! Owns the rendering of a sampled trace into a picture: M_k and M_fw [N m] on the left axis,
//! v [m/s] and x [m] on the right axis against t [s], the phases (SPEC section 6) as shaded
//! background bands, optional horizontal and vertical marks (assertion limits), a legend and
//! the title. It must not run the plant, read scenarios or decide anything about the run: it
//! draws exactly the samples it is handed and skips the ones that are not finite.
//!
//! Drawing is done by `plotters` (bitmap backend: coordinates, clipping, lines, bands) rather
//! than by hand. Text is the one part written here, as a small painter over the `ab_glyph`
//! crate: plotters' `ttf` feature needs fontconfig and FreeType libraries at build time, and
//! its `ab_glyph` feature drops each glyph's left side bearing, which garbles words ("cl"
//! reads as "d"). The font is found at run time: the file named by `HILLSIM_PLOT_FONT`, then a
//! short list of standard locations, then fontconfig's `fc-match` if it is installed. Without
//! a font the picture is still written, with curves, bands, grid and ticks but no text, and a
//! warning is logged: a missing font never fails a run.

use std::error::Error;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

use ab_glyph::{point, Font, FontVec, GlyphId, PxScale, ScaleFont};
use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::*;

use crate::plant::Phase;

/// Width of the picture [px].
pub const WIDTH: u32 = 1200;
/// Height of the picture [px].
pub const HEIGHT: u32 = 700;
/// Environment variable naming the TrueType/OpenType font file for the plot's text; the value
/// `none` turns text off.
pub const FONT_ENV: &str = "HILLSIM_PLOT_FONT";

/// Colour of the M_k curve (paper Fig. 4, curve 1).
pub const MK_COLOUR: RGBColor = RGBColor(31, 90, 200);
/// Colour of the M_fw curve (paper Fig. 4, curve 2).
pub const MFW_COLOUR: RGBColor = RGBColor(220, 110, 0);
/// Colour of the v curve.
pub const V_COLOUR: RGBColor = RGBColor(20, 140, 60);
/// Colour of the x curve.
pub const X_COLOUR: RGBColor = RGBColor(170, 30, 120);
/// Colour of the mark lines.
pub const MARK_COLOUR: RGBColor = RGBColor(70, 70, 110);

/// Background colour of a phase band: light enough that curves and grid stay readable.
pub fn phase_colour(phase: Phase) -> RGBColor {
    match phase {
        Phase::Stationary => RGBColor(228, 228, 228),
        Phase::Elastic => RGBColor(255, 240, 190),
        Phase::Rolling => RGBColor(214, 238, 214),
        Phase::Sliding => RGBColor(226, 214, 246),
        Phase::Rollback => RGBColor(250, 208, 208),
    }
}

/// The sampled quantities of Fig. 4, one entry per output interval; all columns equally long.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Fig4Series {
    /// Time [s].
    pub t: Vec<f64>,
    /// Wheel torque M_k [N m] (SPEC section 3).
    pub mk: Vec<f64>,
    /// Resisting moment at the drive wheels M_fw [N m] (SPEC section 3).
    pub mfw: Vec<f64>,
    /// Body velocity v [m/s].
    pub v: Vec<f64>,
    /// Body displacement x [m].
    pub x: Vec<f64>,
    /// Phase (SPEC section 6) of each sample; it shades the interval up to the next sample.
    pub phase: Vec<Phase>,
}

impl Fig4Series {
    /// Appends one sample.
    pub fn push(&mut self, t: f64, mk: f64, mfw: f64, v: f64, x: f64, phase: Phase) {
        self.t.push(t);
        self.mk.push(mk);
        self.mfw.push(mfw);
        self.v.push(v);
        self.x.push(x);
        self.phase.push(phase);
    }

    /// Number of samples (the length of `t`).
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// True when there is no sample.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// The axis a mark's value is measured on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// Left axis, N m (horizontal lines).
    Torque,
    /// Right axis, in m/s of the v curve, scaled with it (horizontal lines).
    Velocity,
    /// Right axis, in m of the x curve, scaled with it (horizontal lines).
    Displacement,
    /// Time axis, s (vertical lines).
    Time,
}

/// A labelled reference line, e.g. an assertion limit.
#[derive(Debug, Clone, PartialEq)]
pub struct Mark {
    /// Position on `axis`, in that axis's unit.
    pub value: f64,
    /// Which axis `value` is on.
    pub axis: Axis,
    /// Text drawn beside the line.
    pub label: String,
}

impl Mark {
    /// A mark at `value` on `axis`.
    pub fn new(value: f64, axis: Axis, label: impl Into<String>) -> Self {
        Mark {
            value,
            axis,
            label: label.into(),
        }
    }
}

/// Reference lines drawn over the curves; the default draws none.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlotMarks {
    /// Horizontal lines: `Axis::Torque`, `Axis::Velocity` or `Axis::Displacement`.
    pub hlines: Vec<Mark>,
    /// Vertical lines: `Axis::Time`.
    pub vlines: Vec<Mark>,
}

/// Why a plot could not be written.
#[derive(Debug, thiserror::Error)]
#[allow(missing_docs)] // each variant's doc names and explains its fields
pub enum PlotError {
    /// No sample at all.
    #[error("cannot plot {path}: the series has no sample")]
    Empty { path: PathBuf },
    /// A column's length differs from `t`'s.
    #[error("cannot plot {path}: column `{column}` has {len} samples but `t` has {expected}")]
    LengthMismatch {
        path: PathBuf,
        column: &'static str,
        len: usize,
        expected: usize,
    },
    /// Every time stamp is NaN or infinite.
    #[error("cannot plot {path}: no sample has a finite time `t`")]
    NoFiniteTime { path: PathBuf },
    /// A mark is on an axis its direction cannot use, or its value is not finite.
    #[error(
        "cannot plot {path}: mark `{label}` ({direction} line on {axis:?} at {value}): {rule}"
    )]
    BadMark {
        path: PathBuf,
        label: String,
        direction: &'static str,
        axis: Axis,
        value: f64,
        rule: &'static str,
    },
    /// The drawing or the file write failed.
    #[error("cannot write plot {path}: {message}")]
    Draw { path: PathBuf, message: String },
}

/// Renders `series` as the paper's Fig. 4 into the PNG file `path` (WIDTH x HEIGHT px).
///
/// Non-finite samples are skipped (a curve is broken there); the picture is written even when
/// no font is found, then without text (see the module doc).
pub fn write_fig4_png(
    path: &Path,
    title: &str,
    series: &Fig4Series,
    marks: &PlotMarks,
) -> Result<(), PlotError> {
    render(path, title, series, marks, text_font())
}

fn render(
    path: &Path,
    title: &str,
    series: &Fig4Series,
    marks: &PlotMarks,
    font: Option<&FontVec>,
) -> Result<(), PlotError> {
    let layout = Layout::new(path, series, marks)?;
    let painter = font.map(|font| Painter { font });
    draw(path, title, series, marks, &layout, painter.as_ref()).map_err(|e| PlotError::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    })
}

// ---------------------------------------------------------------------------------------------
// Fonts

/// Standard places of a sans-serif TrueType font on Linux distributions, macOS and Windows.
const FONT_CANDIDATES: &[&str] = &[
    "/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/TTF/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu/DejaVuSans.ttf",
    "/usr/share/fonts/dejavu-sans-fonts/DejaVuSans.ttf",
    "/usr/share/fonts/truetype/liberation/LiberationSans-Regular.ttf",
    "/usr/share/fonts/liberation-sans/LiberationSans-Regular.ttf",
    "/usr/share/fonts/truetype/freefont/FreeSans.ttf",
    "/usr/share/fonts/noto/NotoSans-Regular.ttf",
    "/usr/share/fonts/truetype/noto/NotoSans-Regular.ttf",
    "/System/Library/Fonts/Supplemental/Arial.ttf",
    "/Library/Fonts/Arial.ttf",
    "C:\\Windows\\Fonts\\arial.ttf",
];

/// The plot font, looked for once per process; `None` when text cannot be drawn.
fn text_font() -> Option<&'static FontVec> {
    static FONT: OnceLock<Option<FontVec>> = OnceLock::new();
    FONT.get_or_init(|| {
        let found = find_font();
        match &found {
            Some((path, _)) => tracing::debug!(font = %path.display(), "plot font loaded"),
            None => tracing::warn!(
                "no usable font found (set {FONT_ENV} to a .ttf file, or install DejaVu Sans): \
                 plots are written without text"
            ),
        }
        found.map(|(_, font)| font)
    })
    .as_ref()
}

fn find_font() -> Option<(PathBuf, FontVec)> {
    if let Some(value) = std::env::var_os(FONT_ENV) {
        if value == "none" {
            return None;
        }
        let path = PathBuf::from(value);
        if let Some(font) = load_font(&path) {
            return Some((path, font));
        }
        tracing::warn!(font = %path.display(), "{FONT_ENV} names no readable TrueType font");
    }
    FONT_CANDIDATES
        .iter()
        .map(PathBuf::from)
        .chain(fc_match())
        .find_map(|path| load_font(&path).map(|font| (path, font)))
}

/// The file fontconfig picks for "sans-serif", if `fc-match` is installed.
fn fc_match() -> Option<PathBuf> {
    let out = Command::new("fc-match")
        .args(["--format=%{file}", "sans-serif"])
        .output()
        .ok()?;
    let file = String::from_utf8(out.stdout).ok()?;
    (out.status.success() && !file.trim().is_empty()).then(|| PathBuf::from(file.trim()))
}

/// The font in the file at `path`; `None` if it is missing or not a TrueType/OpenType font.
fn load_font(path: &Path) -> Option<FontVec> {
    FontVec::try_from_vec(std::fs::read(path).ok()?).ok()
}

/// Where a text box is anchored along one direction.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Align {
    Start,
    Middle,
    End,
}

/// Draws text with `ab_glyph` straight into the picture's pixels (see the module doc for why);
/// plotters itself draws no text in this plot.
struct Painter<'f> {
    font: &'f FontVec,
}

impl Painter<'_> {
    /// The glyphs of `text` at `size` px with their pen positions, and the advance width.
    fn layout(&self, text: &str, size: f32) -> (Vec<(GlyphId, f32)>, f32) {
        let font = self.font.as_scaled(PxScale::from(size));
        let mut glyphs = Vec::with_capacity(text.len());
        let mut caret = 0.0;
        let mut prev = None;
        for c in text.chars() {
            let id = font.glyph_id(c);
            if let Some(p) = prev {
                caret += font.kern(p, id);
            }
            glyphs.push((id, caret));
            caret += font.h_advance(id);
            prev = Some(id);
        }
        (glyphs, caret)
    }

    /// Advance width of `text` at `size` px.
    fn width(&self, text: &str, size: f32) -> f32 {
        self.layout(text, size).1
    }

    /// Draws `text` so that its box is aligned `h` (along the text) and `v` (across it) at the
    /// pixel `at`; `vertical` turns it to read from bottom to top.
    #[allow(clippy::too_many_arguments)]
    fn text(
        &self,
        area: &Area<'_>,
        text: &str,
        size: f32,
        at: (i32, i32),
        (h, v): (Align, Align),
        vertical: bool,
        colour: RGBColor,
    ) -> DrawResult {
        let scale = PxScale::from(size);
        let font = self.font.as_scaled(scale);
        let offset = |align, extent: f32| match align {
            Align::Start => 0.0,
            Align::Middle => -extent / 2.0,
            Align::End => -extent,
        };
        let (glyphs, width) = self.layout(text, size);
        let dx = offset(h, width);
        let dy = offset(v, font.ascent() - font.descent());
        let mut pixels: Vec<(i32, i32, f32)> = Vec::new();
        for (id, caret) in glyphs {
            let glyph = id.with_scale_and_position(scale, point(caret + dx, font.ascent() + dy));
            if let Some(outline) = self.font.outline_glyph(glyph) {
                let b = outline.px_bounds();
                outline.draw(|gx, gy, coverage| {
                    pixels.push((
                        b.min.x as i32 + gx as i32,
                        b.min.y as i32 + gy as i32,
                        coverage,
                    ))
                });
            }
        }
        for (lx, ly, coverage) in pixels {
            if coverage > 0.0 {
                let p = if vertical {
                    (at.0 + ly, at.1 - lx)
                } else {
                    (at.0 + lx, at.1 + ly)
                };
                area.draw_pixel(p, &colour.mix(f64::from(coverage.min(1.0))))?;
            }
        }
        Ok(())
    }
}

// ---------------------------------------------------------------------------------------------
// Scales

/// Axis ranges, scale factors and phase bands worked out from the data before drawing.
#[derive(Debug, Clone, PartialEq)]
struct Layout {
    t: (f64, f64),
    left: (f64, f64),
    right: (f64, f64),
    /// Number of tick labels on each y axis: both axes share the grid and their zero.
    y_ticks: usize,
    left_step: f64,
    right_step: f64,
    /// Factors v and x are multiplied by before they are drawn on the right axis.
    v_scale: f64,
    x_scale: f64,
    bands: Vec<(Phase, f64, f64)>,
}

impl Layout {
    fn new(path: &Path, s: &Fig4Series, marks: &PlotMarks) -> Result<Layout, PlotError> {
        let n = s.t.len();
        if n == 0 {
            return Err(PlotError::Empty {
                path: path.to_path_buf(),
            });
        }
        let lens = [
            ("mk", s.mk.len()),
            ("mfw", s.mfw.len()),
            ("v", s.v.len()),
            ("x", s.x.len()),
            ("phase", s.phase.len()),
        ];
        if let Some(&(column, len)) = lens.iter().find(|(_, len)| *len != n) {
            return Err(PlotError::LengthMismatch {
                path: path.to_path_buf(),
                column,
                len,
                expected: n,
            });
        }
        let valid: Vec<usize> = (0..n).filter(|&i| s.t[i].is_finite()).collect();
        if valid.is_empty() {
            return Err(PlotError::NoFiniteTime {
                path: path.to_path_buf(),
            });
        }
        check_marks(path, marks)?;

        let marks_on = |axis: Axis| {
            marks
                .hlines
                .iter()
                .chain(&marks.vlines)
                .filter(move |m| m.axis == axis)
                .map(|m| m.value)
        };
        let column = |c: &[f64]| valid.iter().map(|&i| c[i]).collect::<Vec<f64>>();

        let t = column(&s.t);
        let (t_min, t_max) = min_max(t.iter().copied()).expect("t has a finite sample");
        let (t0, t1) = min_max(t.iter().copied().chain(marks_on(Axis::Time))).expect("finite");
        let t_range = if t1 - t0 > 1e-12 * t1.abs().max(1.0) {
            (t0, t1)
        } else {
            (t0 - 0.5, t1 + 0.5)
        };

        let (v, x) = (column(&s.v), column(&s.x));
        let (v_scale, x_scale) = motion_scales(max_abs(&v), max_abs(&x));

        let torque = column(&s.mk)
            .into_iter()
            .chain(column(&s.mfw))
            .chain(marks_on(Axis::Torque));
        let motion = v
            .iter()
            .chain(marks_on(Axis::Velocity).collect::<Vec<_>>().iter())
            .map(|a| a * v_scale)
            .chain(
                x.iter()
                    .chain(marks_on(Axis::Displacement).collect::<Vec<_>>().iter())
                    .map(|a| a * x_scale),
            )
            .collect::<Vec<f64>>();
        let (left, right) = axis_extents(
            extent_with_zero(torque),
            extent_with_zero(motion.into_iter()),
        );
        let axes = aligned_axes(left, right);

        let mut bands: Vec<(Phase, f64, f64)> = Vec::new();
        for (k, &i) in valid.iter().enumerate() {
            let phase = s.phase[i];
            let end = valid.get(k + 1).map_or(t_max, |&j| s.t[j]);
            match bands.last_mut() {
                Some(last) if last.0 == phase => last.2 = end,
                _ => bands.push((phase, s.t[i], end)),
            }
        }
        if t_max - t_min <= 1e-12 * t_max.abs().max(1.0) {
            // One instant only: its phase is all there is to show.
            for band in &mut bands {
                band.1 = t_range.0;
                band.2 = t_range.1;
            }
        }

        Ok(Layout {
            t: t_range,
            left: axes.left,
            right: axes.right,
            y_ticks: axes.ticks,
            left_step: axes.left_step,
            right_step: axes.right_step,
            v_scale,
            x_scale,
            bands,
        })
    }

    fn phases(&self) -> Vec<Phase> {
        Phase::ALL
            .into_iter()
            .filter(|p| self.bands.iter().any(|b| b.0 == *p))
            .collect()
    }
}

fn check_marks(path: &Path, marks: &PlotMarks) -> Result<(), PlotError> {
    let bad = |m: &Mark, direction, rule| PlotError::BadMark {
        path: path.to_path_buf(),
        label: m.label.clone(),
        direction,
        axis: m.axis,
        value: m.value,
        rule,
    };
    for m in &marks.hlines {
        if m.axis == Axis::Time {
            return Err(bad(m, "horizontal", "a horizontal line needs a y axis"));
        }
        if !m.value.is_finite() {
            return Err(bad(m, "horizontal", "the value must be finite"));
        }
    }
    for m in &marks.vlines {
        if m.axis != Axis::Time {
            return Err(bad(m, "vertical", "a vertical line must be on Axis::Time"));
        }
        if !m.value.is_finite() {
            return Err(bad(m, "vertical", "the value must be finite"));
        }
    }
    Ok(())
}

fn min_max(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    values
        .filter(|a| a.is_finite())
        .fold(None, |acc, a| match acc {
            None => Some((a, a)),
            Some((lo, hi)) => Some((lo.min(a), hi.max(a))),
        })
}

fn max_abs(values: &[f64]) -> f64 {
    values
        .iter()
        .filter(|a| a.is_finite())
        .fold(0.0, |m, a| m.max(a.abs()))
}

/// v and x share the right axis: when their magnitudes differ by more than 10x, the smaller is
/// multiplied by the power of ten that brings it within 10x of the larger.
fn motion_scales(v_max: f64, x_max: f64) -> (f64, f64) {
    if v_max <= 0.0 || x_max <= 0.0 {
        return (1.0, 1.0);
    }
    let ratio = v_max.max(x_max) / v_max.min(x_max);
    if ratio <= 10.0 {
        return (1.0, 1.0);
    }
    // At most 10^9: beyond that one of the two is effectively zero and scaling misleads.
    let factor = 10f64.powi((ratio.log10().floor() as i32).min(9));
    if v_max < x_max {
        (factor, 1.0)
    } else {
        (1.0, factor)
    }
}

/// Smallest interval that holds every finite value and 0; `None` when that is 0 alone.
fn extent_with_zero(values: impl Iterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = min_max(values)?;
    let (lo, hi) = (lo.min(0.0), hi.max(0.0));
    (hi - lo > 0.0).then_some((lo, hi))
}

/// Extents of the two y axes; an axis with nothing but zeros takes the other's shape (so that
/// it adds no empty half), both such axes span -1 to 1.
fn axis_extents(left: Option<(f64, f64)>, right: Option<(f64, f64)>) -> ((f64, f64), (f64, f64)) {
    let unit = |(lo, hi): (f64, f64)| {
        let m = lo.abs().max(hi.abs());
        (lo / m, hi / m)
    };
    match (left, right) {
        (Some(l), Some(r)) => (l, r),
        (Some(l), None) => (l, unit(l)),
        (None, Some(r)) => (unit(r), r),
        (None, None) => ((-1.0, 1.0), (-1.0, 1.0)),
    }
}

/// Twin y axes with the same number of equal intervals, so that they share the grid and the
/// zero line.
#[derive(Debug, Clone, PartialEq)]
struct AlignedAxes {
    left: (f64, f64),
    right: (f64, f64),
    left_step: f64,
    right_step: f64,
    ticks: usize,
}

/// Fewest and most intervals of the y axes.
const Y_INTERVALS: std::ops::RangeInclusive<usize> = 4..=10;

/// Chooses one step per axis ({1, 2, 2.5, 5} x 10^k) and a common count of intervals below
/// and above zero, so that both axes share grid and zero line and as little of either axis as
/// possible is left empty.
fn aligned_axes(left: (f64, f64), right: (f64, f64)) -> AlignedAxes {
    // 2 % headroom so that a curve's extreme does not run along the frame.
    let pad = |(lo, hi): (f64, f64)| {
        let span = hi - lo;
        (
            if lo < 0.0 { lo - 0.02 * span } else { lo },
            if hi > 0.0 { hi + 0.02 * span } else { hi },
        )
    };
    let (left, right) = (pad(left), pad(right));
    let count = |a: f64, step: f64| (a / step - 1e-9).ceil().max(0.0);
    let mut best: Option<(f64, AlignedAxes)> = None;
    for left_step in candidate_steps(left.1 - left.0) {
        for &right_step in &candidate_steps(right.1 - right.0) {
            let below = count(-left.0, left_step).max(count(-right.0, right_step));
            let above = count(left.1, left_step).max(count(right.1, right_step));
            let n = (below + above) as usize;
            if !Y_INTERVALS.contains(&n) {
                continue;
            }
            let used = |span: f64, step: f64| span / (n as f64 * step);
            let empty =
                2.0 - used(left.1 - left.0, left_step) - used(right.1 - right.0, right_step);
            // A slight preference for about six intervals among equally full layouts.
            let cost = empty + 0.01 * (n as f64 - 6.0).abs();
            if best.as_ref().is_none_or(|(c, _)| cost < *c) {
                let axes = AlignedAxes {
                    left: (-below * left_step, above * left_step),
                    right: (-below * right_step, above * right_step),
                    left_step,
                    right_step,
                    ticks: n + 1,
                };
                best = Some((cost, axes));
            }
        }
    }
    best.map(|(_, axes)| axes).unwrap_or_else(|| {
        // Unreachable for finite spans (steps near span/6 always fit), kept total all the same.
        let (ls, rs) = (
            nice_step((left.1 - left.0) / 6.0),
            nice_step((right.1 - right.0) / 6.0),
        );
        let below = count(-left.0, ls).max(count(-right.0, rs));
        let above = count(left.1, ls).max(count(right.1, rs));
        AlignedAxes {
            left: (-below * ls, above * ls),
            right: (-below * rs, above * rs),
            left_step: ls,
            right_step: rs,
            ticks: (below + above) as usize + 1,
        }
    })
}

/// Steps of the form {1, 2, 2.5, 5} x 10^k that divide `span` into 2 to 10 intervals.
fn candidate_steps(span: f64) -> Vec<f64> {
    let magnitude = 10f64.powf((span / 10.0).log10().floor());
    [1.0, 2.0, 2.5, 5.0, 10.0, 20.0, 25.0, 50.0]
        .into_iter()
        .map(|m| m * magnitude)
        .filter(|step| (2.0..=10.0).contains(&(span / step)))
        .collect()
}

/// The smallest step of the form {1, 2, 5} x 10^k that is at least `raw`.
fn nice_step(raw: f64) -> f64 {
    let magnitude = 10f64.powf(raw.log10().floor());
    [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .find(|s| *s >= raw * (1.0 - 1e-9))
        .unwrap_or(10.0 * magnitude)
}

/// A tick label with as many decimals as the step needs.
fn tick_label(value: f64, step: f64) -> String {
    // Fewest decimals that write the step exactly (2.5 needs one, 0.25 two).
    let decimals = (0..=9)
        .find(|&d| {
            let scaled = step * 10f64.powi(d);
            (scaled - scaled.round()).abs() < 1e-6 * scaled.max(1.0)
        })
        .unwrap_or(9) as usize;
    let f = 10f64.powi(decimals as i32);
    // `+ 0.0` turns a negative zero into zero: no "-0.0" label.
    let rounded = (value * f).round() / f + 0.0;
    format!("{rounded:.decimals$}")
}

/// " ×10" style suffix for a scaled quantity, empty for factor 1.
fn scale_suffix(factor: f64) -> String {
    if factor == 1.0 {
        String::new()
    } else if factor <= 1e4 {
        format!(" ×{factor}")
    } else {
        format!(" ×1e{}", factor.log10().round())
    }
}

// ---------------------------------------------------------------------------------------------
// Drawing

type Area<'a> = DrawingArea<BitMapBackend<'a>, Shift>;
type DrawResult = Result<(), Box<dyn Error>>;

const LEGEND_HEIGHT: u32 = 64;
const LEGEND_ROW: i32 = 26;

/// One curve: its label, colour, data and the axis it belongs to.
struct Curve<'a> {
    label: String,
    colour: RGBColor,
    y: &'a [f64],
    scale: f64,
    right: bool,
    /// Line width [px].
    width: u32,
}

/// What a legend entry shows beside its text.
enum Swatch {
    Line(RGBColor),
    Band(RGBColor),
    Dashed(RGBColor),
}

fn draw(
    path: &Path,
    title: &str,
    s: &Fig4Series,
    marks: &PlotMarks,
    lay: &Layout,
    painter: Option<&Painter<'_>>,
) -> DrawResult {
    let root = BitMapBackend::new(path, (WIDTH, HEIGHT)).into_drawing_area();
    root.fill(&WHITE)?;
    let legend_height = if painter.is_some() { LEGEND_HEIGHT } else { 0 };
    let (plot_area, _) = root.split_vertically(HEIGHT - legend_height);

    // M_k and v go first and wider: where M_fw = M_k (stuck) or x = v = 0 their edges show.
    let curves = [
        Curve {
            label: "M_k [N m] (left)".into(),
            colour: MK_COLOUR,
            y: &s.mk,
            scale: 1.0,
            right: false,
            width: 3,
        },
        Curve {
            label: "M_fw [N m] (left)".into(),
            colour: MFW_COLOUR,
            y: &s.mfw,
            scale: 1.0,
            right: false,
            width: 2,
        },
        Curve {
            label: format!("v [m/s]{} (right)", scale_suffix(lay.v_scale)),
            colour: V_COLOUR,
            y: &s.v,
            scale: lay.v_scale,
            right: true,
            width: 3,
        },
        Curve {
            label: format!("x [m]{} (right)", scale_suffix(lay.x_scale)),
            colour: X_COLOUR,
            y: &s.x,
            scale: lay.x_scale,
            right: true,
            width: 2,
        },
    ];

    let (t0, t1) = lay.t;
    let (l0, l1) = lay.left;
    let (top, side, bottom) = if painter.is_some() {
        (52, 84, 52)
    } else {
        (14, 14, 14)
    };
    let mut chart = ChartBuilder::on(&plot_area)
        .margin(14)
        .margin_top(top)
        .x_label_area_size(bottom)
        .y_label_area_size(side)
        .right_y_label_area_size(side)
        .build_cartesian_2d(t0..t1, l0..l1)?
        .set_secondary_coord(t0..t1, lay.right.0..lay.right.1);
    let spec = chart.as_coord_spec().clone();
    let px = |t: f64, l: f64| spec.translate(&(t, l));
    let (x_left, y_top) = px(t0, l1);
    let (x_right, y_bottom) = px(t1, l0);
    // A value on the right axis expressed on the left one (the axes are linear maps).
    let to_left = |r: f64| l0 + (r - lay.right.0) / (lay.right.1 - lay.right.0) * (l1 - l0);

    // Phase bands first, so that grid and curves lie over them.
    for &(phase, a, b) in &lay.bands {
        chart.draw_series(std::iter::once(Rectangle::new(
            [(a, l0), (b, l1)],
            phase_colour(phase).filled(),
        )))?;
    }

    // Grid: the y ticks are common to both axes (see `aligned_axes`).
    let grid = RGBColor(120, 120, 120).mix(0.3);
    let y_ticks: Vec<(f64, f64)> = (0..lay.y_ticks)
        .map(|k| {
            let k = k as f64;
            (l0 + k * lay.left_step, lay.right.0 + k * lay.right_step)
        })
        .collect();
    let t_step = nice_step((t1 - t0) / 10.0);
    let first = (t0 / t_step - 1e-9).ceil();
    let t_ticks: Vec<f64> = (0..)
        .map(|k| (first + f64::from(k)) * t_step)
        .take_while(|t| *t <= t1 + t_step * 1e-9)
        .collect();
    for &(l, _) in &y_ticks {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t0, l), (t1, l)],
            grid,
        )))?;
    }
    for &t in &t_ticks {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(t, l0), (t, l1)],
            grid.mix(0.6),
        )))?;
    }
    // The shared zero line of both y axes.
    chart.draw_series(std::iter::once(PathElement::new(
        vec![(t0, 0.0), (t1, 0.0)],
        BLACK.mix(0.6),
    )))?;

    for curve in &curves {
        let style = curve.colour.stroke_width(curve.width);
        for segment in segments(&s.t, curve.y, curve.scale) {
            if segment.len() == 1 {
                let dot = Circle::new(segment[0], curve.width + 1, curve.colour.filled());
                if curve.right {
                    chart.draw_secondary_series(std::iter::once(dot))?;
                } else {
                    chart.draw_series(std::iter::once(dot))?;
                }
            } else if curve.right {
                chart.draw_secondary_series(LineSeries::new(segment, style))?;
            } else {
                chart.draw_series(LineSeries::new(segment, style))?;
            }
        }
    }

    let dashed = |points: Vec<(f64, f64)>| DashedLineSeries::new(points, 8, 5, MARK_COLOUR.into());
    // (text, anchor pixel, true when the label sits above the anchor)
    let mut mark_labels: Vec<(String, (i32, i32), bool)> = Vec::new();
    for m in &marks.hlines {
        let y = match m.axis {
            Axis::Torque => m.value,
            Axis::Velocity => to_left(m.value * lay.v_scale),
            Axis::Displacement => to_left(m.value * lay.x_scale),
            Axis::Time => unreachable!("refused by check_marks"),
        };
        chart.draw_series(dashed(vec![(t0, y), (t1, y)]))?;
        let (_, py) = px(t0, y);
        mark_labels.push((m.label.clone(), (x_left + 6, py - 3), true));
    }
    for m in &marks.vlines {
        chart.draw_series(dashed(vec![(m.value, l0), (m.value, l1)]))?;
        let (mx, _) = px(m.value, l1);
        mark_labels.push((m.label.clone(), (mx + 5, y_top + 4), false));
    }

    // Frame and tick marks of the three axes.
    let tick = 6;
    root.draw(&Rectangle::new(
        [(x_left, y_top), (x_right, y_bottom)],
        BLACK,
    ))?;
    let line = |a: (i32, i32), b: (i32, i32)| root.draw(&PathElement::new(vec![a, b], BLACK));
    for &(l, _) in &y_ticks {
        let (_, y) = px(t0, l);
        line((x_left - tick, y), (x_left, y))?;
        line((x_right, y), (x_right + tick, y))?;
    }
    for &t in &t_ticks {
        let (x, _) = px(t, l0);
        line((x, y_bottom), (x, y_bottom + tick))?;
    }

    let Some(painter) = painter else {
        root.present()?;
        return Ok(());
    };
    let label = |text: &str, size: f32, at, align, vertical| {
        painter.text(&root, text, size, at, align, vertical, BLACK)
    };
    let title_size = 24f32.min(24.0 * (WIDTH as f32 - 40.0) / painter.width(title, 24.0));
    label(
        title,
        title_size,
        (WIDTH as i32 / 2, 14),
        (Align::Middle, Align::Start),
        false,
    )?;
    for &(l, r) in &y_ticks {
        let (_, y) = px(t0, l);
        let left_text = tick_label(l, lay.left_step);
        let right_text = tick_label(r, lay.right_step);
        label(
            &left_text,
            15.0,
            (x_left - tick - 4, y),
            (Align::End, Align::Middle),
            false,
        )?;
        label(
            &right_text,
            15.0,
            (x_right + tick + 4, y),
            (Align::Start, Align::Middle),
            false,
        )?;
    }
    for &t in &t_ticks {
        let (x, _) = px(t, l0);
        let text = tick_label(t, t_step);
        label(
            &text,
            15.0,
            (x, y_bottom + tick + 3),
            (Align::Middle, Align::Start),
            false,
        )?;
    }
    let (mid_x, mid_y) = ((x_left + x_right) / 2, (y_top + y_bottom) / 2);
    let desc = (Align::Middle, Align::Start);
    label("t [s]", 17.0, (mid_x, y_bottom + tick + 24), desc, false)?;
    label("M_k, M_fw [N m]", 17.0, (16, mid_y), desc, true)?;
    let right_desc = format!(
        "v [m/s]{}, x [m]{}",
        scale_suffix(lay.v_scale),
        scale_suffix(lay.x_scale)
    );
    label(&right_desc, 17.0, (WIDTH as i32 - 38, mid_y), desc, true)?;
    // Mark labels on a light box; one that would cover an earlier one moves right of it.
    let mut placed: Vec<(i32, i32, i32, i32)> = Vec::new();
    for (text, (x, y), above) in &mark_labels {
        let (w, h) = (painter.width(text, 14.0).ceil() as i32, 17);
        let top = if *above { y - h } else { *y };
        let mut left = *x;
        while let Some(other) = placed
            .iter()
            .find(|o| left < o.2 && o.0 < left + w && top < o.3 && o.1 < top + h)
        {
            left = other.2 + 8;
        }
        placed.push((left, top, left + w, top + h));
        root.draw(&Rectangle::new(
            [(left - 2, top), (left + w + 2, top + h)],
            WHITE.mix(0.75).filled(),
        ))?;
        painter.text(
            &root,
            text,
            14.0,
            (left, top),
            (Align::Start, Align::Start),
            false,
            MARK_COLOUR,
        )?;
    }

    let mut entries: Vec<(Swatch, String)> = curves
        .iter()
        .map(|c| (Swatch::Line(c.colour), c.label.clone()))
        .collect();
    if !marks.hlines.is_empty() || !marks.vlines.is_empty() {
        entries.push((Swatch::Dashed(MARK_COLOUR), "limits".into()));
    }
    let phases = lay
        .phases()
        .into_iter()
        .map(|p| (Swatch::Band(phase_colour(p)), p.name().to_string()))
        .collect::<Vec<_>>();
    let origin = (x_left, (HEIGHT - LEGEND_HEIGHT) as i32 + 6);
    draw_legend(&root, painter, origin, &[entries, phases])?;

    root.present()?;
    Ok(())
}

/// Runs of consecutive finite points of one curve, scaled.
fn segments(t: &[f64], y: &[f64], scale: f64) -> Vec<Vec<(f64, f64)>> {
    let mut out: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut current: Vec<(f64, f64)> = Vec::new();
    for (&ti, &yi) in t.iter().zip(y) {
        let yi = yi * scale;
        if ti.is_finite() && yi.is_finite() {
            current.push((ti, yi));
        } else if !current.is_empty() {
            out.push(std::mem::take(&mut current));
        }
    }
    if !current.is_empty() {
        out.push(current);
    }
    out
}

/// The legend below the chart from `origin`: one row per group, entries left to right.
fn draw_legend(
    area: &Area<'_>,
    painter: &Painter<'_>,
    origin: (i32, i32),
    rows: &[Vec<(Swatch, String)>],
) -> DrawResult {
    let size = 16.0;
    let mut mid = origin.1 + LEGEND_ROW / 2;
    for row in rows {
        let mut x = origin.0;
        for (swatch, text) in row {
            match swatch {
                Swatch::Line(c) => area.draw(&PathElement::new(
                    vec![(x, mid), (x + 30, mid)],
                    c.stroke_width(3),
                ))?,
                Swatch::Dashed(c) => {
                    for k in 0..3 {
                        area.draw(&PathElement::new(
                            vec![(x + 12 * k, mid), (x + 12 * k + 7, mid)],
                            c.stroke_width(2),
                        ))?;
                    }
                }
                Swatch::Band(c) => {
                    let corners = [(x, mid - 8), (x + 30, mid + 8)];
                    area.draw(&Rectangle::new(corners, c.filled()))?;
                    area.draw(&Rectangle::new(corners, RGBColor(150, 150, 150)))?;
                }
            }
            let at = (x + 38, mid);
            painter.text(
                area,
                text,
                size,
                at,
                (Align::Start, Align::Middle),
                false,
                BLACK,
            )?;
            x += 38 + painter.width(text, size).ceil() as i32 + 30;
        }
        mid += LEGEND_ROW;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn nice_steps_are_1_2_5_decades() {
        assert_eq!(nice_step(0.7), 1.0);
        assert_eq!(nice_step(1.0), 1.0);
        assert_eq!(nice_step(1.3), 2.0);
        assert_eq!(nice_step(3.0), 5.0);
        assert_eq!(nice_step(6.0), 10.0);
        assert!((nice_step(0.0013) - 0.002).abs() < 1e-15);
    }

    #[test]
    fn twin_axes_share_zero_and_tick_count() {
        let a = aligned_axes((0.0, 9000.0), (-0.3, 1.2));
        // zero at the same fraction of both axes
        let f = |(lo, hi): (f64, f64)| -lo / (hi - lo);
        assert!((f(a.left) - f(a.right)).abs() < 1e-12, "{a:?}");
        assert!(a.left.0 < 0.0 && a.left.1 >= 9000.0 && a.right.0 <= -0.3 && a.right.1 >= 1.2);
        let intervals = (a.ticks - 1) as f64;
        assert!(((a.left.1 - a.left.0) / a.left_step - intervals).abs() < 1e-9);
        assert!(((a.right.1 - a.right.0) / a.right_step - intervals).abs() < 1e-9);
    }

    #[test]
    fn tick_labels_show_the_step_exactly() {
        assert_eq!(tick_label(2500.0, 2500.0), "2500");
        assert_eq!(tick_label(2.5, 2.5), "2.5");
        assert_eq!(tick_label(0.75, 0.25), "0.75");
        assert_eq!(tick_label(-0.0000001, 0.002), "0.000");
        assert_eq!(tick_label(0.3, 0.1), "0.3");
    }

    #[test]
    fn twin_axes_fill_both_axes_well() {
        // paper-fig4a-like: M_k to 16.6 kN m, v x10 and x to about 11.
        let a = aligned_axes((0.0, 16_600.0), (0.0, 10.9));
        let used = |(lo, hi): (f64, f64), top: f64| top / (hi - lo);
        assert!(used(a.left, 16_600.0) > 0.85, "{a:?}");
        assert!(used(a.right, 10.9) > 0.7, "{a:?}");
    }

    #[test]
    fn motion_scale_only_beyond_ten_times() {
        assert_eq!(motion_scales(1.0, 5.0), (1.0, 1.0));
        assert_eq!(motion_scales(0.1, 1.5), (10.0, 1.0));
        assert_eq!(motion_scales(1.2, 0.008), (1.0, 100.0));
        assert_eq!(motion_scales(0.0, 3.0), (1.0, 1.0));
        assert_eq!(motion_scales(1e300, 1e-300), (1.0, 1e9));
    }

    #[test]
    fn bands_cover_runs_of_phases_up_to_the_next_sample() {
        let mut s = Fig4Series::default();
        for (t, p) in [
            (0.0, Phase::Stationary),
            (1.0, Phase::Stationary),
            (2.0, Phase::Elastic),
            (f64::NAN, Phase::Sliding),
            (3.0, Phase::Rolling),
            (4.0, Phase::Rolling),
        ] {
            s.push(t, 1.0, 1.0, 0.0, 0.0, p);
        }
        let lay = Layout::new(Path::new("p.png"), &s, &PlotMarks::default()).unwrap();
        assert_eq!(
            lay.bands,
            vec![
                (Phase::Stationary, 0.0, 2.0),
                (Phase::Elastic, 2.0, 3.0),
                (Phase::Rolling, 3.0, 4.0)
            ]
        );
        assert_eq!(
            lay.phases(),
            vec![Phase::Stationary, Phase::Elastic, Phase::Rolling]
        );
        assert_eq!(lay.t, (0.0, 4.0));
    }

    #[test]
    fn picture_without_a_font_still_has_the_curves() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("nofont.png");
        let mut s = Fig4Series::default();
        for i in 0..=100 {
            let t = i as f64 * 0.1;
            s.push(
                t,
                1000.0 * t,
                800.0 * t,
                0.1 * t,
                0.05 * t * t,
                Phase::Rolling,
            );
        }
        render(&path, "no text", &s, &PlotMarks::default(), None).unwrap();
        let bytes = std::fs::read(&path).unwrap();
        assert!(bytes.starts_with(b"\x89PNG"), "not a PNG");
        assert!(
            bytes.len() > 2000,
            "suspiciously small PNG: {} bytes",
            bytes.len()
        );
    }
}
