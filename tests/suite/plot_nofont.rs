//! Without a font (`HILLSIM_PLOT_FONT=none`, as on a machine with no fonts) the Fig. 4 picture
//! is still written, with curves and bands and no text. The test runs in a child process of its
//! own, started with the variable set: the font is looked for once per process.

use crate::plot_support;

use hillsim::report::plot::{
    write_fig4_png, PlotMarks, FONT_ENV, HEIGHT, MK_COLOUR, V_COLOUR, WIDTH, X_COLOUR,
};
use plot_support::{synthetic_start, Picture};
use std::io::Write;
use std::sync::{Arc, Mutex};

/// Collects what the tracing subscriber writes.
#[derive(Clone, Default)]
struct Capture(Arc<Mutex<Vec<u8>>>);

impl Write for Capture {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}

#[test]
fn without_a_font_the_plot_is_written_without_text() {
    if std::env::var(FONT_ENV).as_deref() != Ok("none") {
        let exe = std::env::current_exe().unwrap();
        let out = crate::child::command(
            &exe,
            module_path!(),
            "without_a_font_the_plot_is_written_without_text",
        )
        .env(FONT_ENV, "none")
        .output()
        .expect("run the test binary");
        crate::child::assert_passed(&out);
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("plot.png");
    let log = Capture::default();
    let sink = log.clone();
    let subscriber = tracing_subscriber::fmt()
        .with_writer(move || sink.clone())
        .with_ansi(false)
        .finish();
    tracing::subscriber::with_default(subscriber, || {
        write_fig4_png(&path, "no font", &synthetic_start(), &PlotMarks::default())
    })
    .unwrap_or_else(|e| panic!("{e}"));
    let log = String::from_utf8(log.0.lock().unwrap().clone()).unwrap();
    assert!(
        log.contains("WARN") && log.contains("no usable font found"),
        "no warning about the missing font; log was: {log:?}"
    );
    let p = Picture::read(&path);
    assert_eq!((p.width, p.height), (WIDTH, HEIGHT));
    for colour in [MK_COLOUR, V_COLOUR, X_COLOUR] {
        assert!(p.count(colour) >= 300, "curve {colour:?} missing");
    }
    // Only text goes outside the frame: nothing there (the old check, rows 0..10 blank, was
    // blank with the font too, the title starting lower).
    assert_eq!(
        p.text_outside_frame(),
        (0, 0),
        "text drawn although no font"
    );
}
