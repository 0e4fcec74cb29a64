//! The Fig. 4 PNG renderer (`hillsim::report::plot`): the picture is written at its size, shows
//! every curve and the phases that occur, and bad input is refused with a clear error.

use crate::plot_support;

use std::path::Path;

use hillsim::plant::Phase;
use hillsim::report::plot::{
    phase_colour, write_fig4_png, Axis, Fig4Series, Mark, PlotError, PlotMarks, HEIGHT,
    MAIN_HEIGHT, MARK_COLOUR, MFW_COLOUR, MK_COLOUR, P8_COLOUR, P9_COLOUR, PANEL_HEIGHT,
    PRESSURE_COLOUR, RELEASE_COLOUR, V_COLOUR, WIDTH, X_COLOUR,
};
use plot_support::{synthetic_start, Picture};

/// More pixels than a legend swatch (30 x 3 px) can give: the curve itself is drawn.
const CURVE_PIXELS: usize = 300;

fn render(dir: &Path, name: &str, s: &Fig4Series, marks: &PlotMarks) -> Picture {
    let path = dir.join(name);
    write_fig4_png(&path, "hillsim test: synthetic start", s, marks)
        .unwrap_or_else(|e| panic!("{e}"));
    let picture = Picture::read(&path);
    assert_eq!(
        (picture.width, picture.height),
        (WIDTH, HEIGHT),
        "picture size"
    );
    picture
}

fn font_expected() -> bool {
    let here = Path::new("/usr/share/fonts/truetype/dejavu/DejaVuSans.ttf").exists();
    if !here {
        crate::resources::missing(
            "plot_fig4",
            "the text checks",
            "no DejaVu Sans on this machine (Debian: fonts-dejavu-core); the plot has no text",
        );
    }
    here
}

#[test]
fn fig4_shows_four_curves_and_the_phases_that_occur() {
    let dir = tempfile::tempdir().unwrap();
    let p = render(
        dir.path(),
        "fig4.png",
        &synthetic_start(),
        &PlotMarks::default(),
    );
    for (name, colour) in [
        ("M_k", MK_COLOUR),
        ("M_fw", MFW_COLOUR),
        ("v", V_COLOUR),
        ("x", X_COLOUR),
    ] {
        let n = p.count(colour);
        assert!(
            n >= CURVE_PIXELS,
            "curve {name}: only {n} pixels of its colour"
        );
    }
    for phase in [
        Phase::Stationary,
        Phase::Elastic,
        Phase::Rollback,
        Phase::Rolling,
    ] {
        let n = p.count(phase_colour(phase));
        assert!(
            n >= 2000,
            "phase {phase}: only {n} pixels of its band colour"
        );
    }
    assert_eq!(
        p.count(phase_colour(Phase::Sliding)),
        0,
        "SLIDING never occurs"
    );
    assert_eq!(p.count(MARK_COLOUR), 0, "no marks were asked for");
    assert!(p.distinct_colours() > 20, "picture looks blank");
    if font_expected() {
        // Text lies outside the frame; drawn without a font, both counts are 0 (the old check,
        // dark pixels in rows 0..40 and in the last 60 rows, counted the frame itself: 1,206
        // and 1,240 without a font, so it passed on a picture with no text).
        let (title, below) = p.text_outside_frame();
        assert!(
            title > 100,
            "no title text above the frame ({title} dark px)"
        );
        assert!(
            below > 200,
            "no tick labels or legend below the frame ({below} dark px)"
        );
    }
}

#[test]
fn nan_samples_are_skipped_and_an_all_nan_curve_is_not_drawn() {
    let mut s = synthetic_start();
    for x in &mut s.x {
        *x = f64::NAN;
    }
    for i in (0..s.v.len()).step_by(7) {
        s.v[i] = f64::NAN;
    }
    s.mk[100] = f64::INFINITY;
    s.t[300] = f64::NAN;
    let dir = tempfile::tempdir().unwrap();
    let p = render(dir.path(), "nan.png", &s, &PlotMarks::default());
    assert!(p.count(MK_COLOUR) >= CURVE_PIXELS);
    assert!(
        p.count(V_COLOUR) >= CURVE_PIXELS,
        "broken v curve still drawn"
    );
    let x = p.count(X_COLOUR);
    assert!(
        x < CURVE_PIXELS,
        "x is all NaN, yet {x} pixels of its colour"
    );
}

#[test]
fn a_single_sample_and_constant_values_still_make_a_picture() {
    let dir = tempfile::tempdir().unwrap();
    let mut one = Fig4Series::default();
    one.push(0.0, 150.0, 150.0, 0.0, 0.0, Phase::Stationary);
    let p = render(dir.path(), "one.png", &one, &PlotMarks::default());
    let band = p.count(phase_colour(Phase::Stationary));
    assert!(band > 100_000, "single sample: band covers only {band} px");
    assert!(p.count(MK_COLOUR) > 10, "single sample: no dot for M_k");

    let mut flat = Fig4Series::default();
    for i in 0..50 {
        flat.push(i as f64 * 0.1, 150.0, 150.0, 0.0, 0.0, Phase::Stationary);
    }
    let p = render(dir.path(), "flat.png", &flat, &PlotMarks::default());
    // M_fw equals M_k and is drawn over it; v and x coincide at zero.
    assert!(p.count(MFW_COLOUR) >= CURVE_PIXELS);
    assert!(p.count(X_COLOUR) >= CURVE_PIXELS);
}

#[test]
fn marks_are_drawn_on_their_axes() {
    let dir = tempfile::tempdir().unwrap();
    let marks = PlotMarks {
        hlines: vec![
            Mark::new(8100.0, Axis::Torque, "M_k,roll"),
            Mark::new(-0.02, Axis::Velocity, "v limit"),
            Mark::new(0.00809, Axis::Displacement, "x = e"),
        ],
        vlines: vec![Mark::new(2.0, Axis::Time, "brake off")],
    };
    let p = render(dir.path(), "marks.png", &synthetic_start(), &marks);
    let n = p.count(MARK_COLOUR);
    assert!(n > 1000, "only {n} pixels of mark colour for four lines");
}

#[test]
fn bad_input_is_refused_with_a_clear_error() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("bad.png");
    let none = PlotMarks::default();

    let err = write_fig4_png(&path, "t", &Fig4Series::default(), &none).unwrap_err();
    assert!(matches!(err, PlotError::Empty { .. }), "{err}");
    assert!(err.to_string().contains("bad.png"), "{err}");

    let mut s = synthetic_start();
    s.mfw.pop();
    let err = write_fig4_png(&path, "t", &s, &none).unwrap_err();
    assert!(err.to_string().contains("`mfw` has 600 samples"), "{err}");

    let mut s = Fig4Series::default();
    s.push(f64::NAN, 1.0, 1.0, 1.0, 1.0, Phase::Rolling);
    let err = write_fig4_png(&path, "t", &s, &none).unwrap_err();
    assert!(matches!(err, PlotError::NoFiniteTime { .. }), "{err}");

    let marks = PlotMarks {
        hlines: vec![Mark::new(1.0, Axis::Time, "wrong")],
        vlines: vec![],
    };
    let err = write_fig4_png(&path, "t", &synthetic_start(), &marks).unwrap_err();
    assert!(err.to_string().contains("`wrong`"), "{err}");
    assert!(!path.exists(), "a refused plot left a file behind");

    let missing_dir = dir.path().join("no/such/dir/plot.png");
    let err = write_fig4_png(&missing_dir, "t", &synthetic_start(), &none).unwrap_err();
    assert!(matches!(err, PlotError::Write { .. }), "{err}");
    let text = err.to_string();
    assert!(text.contains("no/such/dir/plot.png"), "{err}");
    assert!(
        text.ends_with("No such file or directory (os error 2)"),
        "{err}"
    );
    // A folder where the picture should go: the file's own error, not plotters' Debug form.
    let folder = dir.path().join("plot.png");
    std::fs::create_dir(&folder).unwrap();
    let err = write_fig4_png(&folder, "t", &synthetic_start(), &none).unwrap_err();
    let text = err.to_string();
    assert_eq!(
        text,
        format!(
            "cannot write plot {}: Is a directory (os error 21)",
            folder.display()
        )
    );
}

/// The synthetic start with its brake: held at 3 bar until 1.4 s, P8 from 2.5 s, P9 from 3 s.
fn with_brake() -> Fig4Series {
    let mut s = synthetic_start();
    for i in 0..s.len() {
        let t = s.t[i];
        let p = if t < 1.4 { 3.0 } else { 0.0 };
        s.push_brake(p, 3000.0 * p, t >= 2.5, t >= 3.0);
    }
    s
}

#[test]
fn the_millimetres_before_the_body_moves_are_drawn_tall_with_the_brake_and_the_warnings() {
    let dir = tempfile::tempdir().unwrap();
    let p = render(
        dir.path(),
        "panels.png",
        &with_brake(),
        &PlotMarks::default(),
    );
    // x rises by 8 mm in the elastic zone: on the main panel's metre axis that is under a
    // pixel; the x [mm] panel below it draws it over most of its height.
    let panel = MAIN_HEIGHT..MAIN_HEIGHT + PANEL_HEIGHT;
    let rows = p.rows_with(X_COLOUR, panel.clone());
    assert!(
        rows > PANEL_HEIGHT as usize / 2,
        "x spans only {rows} rows of the x [mm] panel"
    );
    let pressure = MAIN_HEIGHT + PANEL_HEIGHT..MAIN_HEIGHT + 2 * PANEL_HEIGHT;
    let n = p.count_in_rows(PRESSURE_COLOUR, pressure.clone());
    assert!(n >= CURVE_PIXELS, "pressure curve: {n} pixels in its panel");
    // The release and the two warnings are vertical lines through all three panels.
    for (name, colour) in [
        ("release", RELEASE_COLOUR),
        ("P8", P8_COLOUR),
        ("P9", P9_COLOUR),
    ] {
        let main = p.rows_with(colour, 0..MAIN_HEIGHT);
        let low = p.rows_with(colour, pressure.clone());
        assert!(
            main > 300 && low > 50,
            "{name} marker: {main} rows in the main panel, {low} in the pressure panel"
        );
    }
    // The release (1.4 s) lies in the x [mm] panel's window, the warnings (2.5 s, 3 s) after it.
    assert!(p.rows_with(RELEASE_COLOUR, panel.clone()) > 50);
    assert_eq!(
        p.count_in_rows(P9_COLOUR, panel),
        0,
        "P9 is outside the zoom"
    );

    // Without brake columns: no marker, no pressure curve, the x [mm] panel all the same.
    let p = render(
        dir.path(),
        "plain.png",
        &synthetic_start(),
        &PlotMarks::default(),
    );
    for colour in [RELEASE_COLOUR, P8_COLOUR, P9_COLOUR, PRESSURE_COLOUR] {
        assert_eq!(p.count(colour), 0, "{colour:?}");
    }
    assert!(p.rows_with(X_COLOUR, MAIN_HEIGHT..MAIN_HEIGHT + PANEL_HEIGHT) > 50);
}
