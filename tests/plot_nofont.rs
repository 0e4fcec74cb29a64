//! Without a font (`HILLSIM_PLOT_FONT=none`, as on a machine with no fonts) the Fig. 4 picture
//! is still written, with curves and bands and no text. Its own test binary: the font is looked
//! for once per process.

mod plot_support;

use hillsim::report::plot::{
    write_fig4_png, PlotMarks, FONT_ENV, HEIGHT, MK_COLOUR, V_COLOUR, WIDTH, X_COLOUR,
};
use plot_support::{synthetic_start, Picture};

#[test]
fn without_a_font_the_plot_is_written_without_text() {
    // Edition 2021: set_var is safe; this binary has one test, so no other thread reads it.
    std::env::set_var(FONT_ENV, "none");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.png");
    write_fig4_png(&path, "no font", &synthetic_start(), &PlotMarks::default())
        .unwrap_or_else(|e| panic!("{e}"));
    let p = Picture::read(&path);
    assert_eq!((p.width, p.height), (WIDTH, HEIGHT));
    for colour in [MK_COLOUR, V_COLOUR, X_COLOUR] {
        assert!(p.count(colour) >= 300, "curve {colour:?} missing");
    }
    // The frame is black, but the top 10 rows (above it) hold only the title when there is text.
    assert_eq!(p.dark_in_rows(0..10, 60), 0, "text drawn although no font");
}
