//! The `--log` file: every received and sent frame in candump's `-l` format,
//! `(1700000000.123456) vcan0 123#11223344`, so that `canplayer` replays it and
//! `cantools decode` reads it.
//!
//! Owns the line format and a writer thread: callers hand lines over a channel and never wait
//! for the disk; [`CandumpLog::finish`] drains the channel, flushes and reports how many lines
//! were written, so that a stopped run's log is complete to its last frame and ends with a
//! whole line. It must not decide which frames to log.

use std::fs::File;

use crate::time::MonoTime;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{SystemTime, UNIX_EPOCH};

use crate::bus::Frame;

/// Maps bus times onto wall-clock time for the log's timestamps.
#[derive(Debug, Clone, Copy)]
pub struct WallClock {
    /// Wall-clock nanoseconds since the Unix epoch at bus time zero.
    epoch_ns_at_zero: i128,
}

impl WallClock {
    /// For a bus whose clock reads `bus_now` at wall-clock time `wall_now`.
    pub fn new(bus_now: MonoTime, wall_now: SystemTime) -> Self {
        let wall = wall_now
            .duration_since(UNIX_EPOCH)
            .map_or(0, |d| d.as_nanos() as i128);
        WallClock {
            epoch_ns_at_zero: wall - i128::from(bus_now.as_nanos()),
        }
    }

    /// Wall-clock seconds and microseconds of a bus time.
    pub fn of(&self, t: MonoTime) -> (i128, u32) {
        let ns = (self.epoch_ns_at_zero + i128::from(t.as_nanos())).max(0);
        (ns / 1_000_000_000, ((ns % 1_000_000_000) / 1_000) as u32)
    }
}

/// One log line, newline included.
pub fn line(clock: &WallClock, t: MonoTime, iface: &str, frame: &Frame) -> String {
    let (s, us) = clock.of(t);
    format!("({s}.{us:06}) {iface} {frame}\n")
}

/// A candump log being written.
pub struct CandumpLog {
    path: PathBuf,
    iface: String,
    clock: WallClock,
    tx: Option<mpsc::Sender<String>>,
    writer: Option<JoinHandle<io::Result<u64>>>,
}

/// A cheap handle to log frames from another task or thread.
#[derive(Clone)]
pub struct LogHandle {
    iface: String,
    clock: WallClock,
    tx: mpsc::Sender<String>,
}

impl LogHandle {
    /// Logs a frame seen at bus time `t` (never waits).
    pub fn frame(&self, t: MonoTime, frame: &Frame) {
        let _ = self.tx.send(line(&self.clock, t, &self.iface, frame));
    }
}

impl CandumpLog {
    /// Creates `path` for frames on `iface` with timestamps from `clock`.
    pub fn create(path: &Path, iface: &str, clock: WallClock) -> io::Result<Self> {
        let file = File::create(path)?;
        let (tx, rx) = mpsc::channel::<String>();
        let writer = std::thread::Builder::new()
            .name("candump-log".into())
            .spawn(move || {
                let mut out = BufWriter::new(file);
                let mut n = 0u64;
                for l in rx {
                    out.write_all(l.as_bytes())?;
                    n += 1;
                }
                out.flush()?;
                out.get_ref().sync_all()?;
                Ok(n)
            })?;
        Ok(CandumpLog {
            path: path.to_path_buf(),
            iface: iface.to_string(),
            clock,
            tx: Some(tx),
            writer: Some(writer),
        })
    }

    /// The file.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// A handle for other tasks.
    pub fn handle(&self) -> LogHandle {
        LogHandle {
            iface: self.iface.clone(),
            clock: self.clock,
            tx: self.tx.clone().expect("log not finished"),
        }
    }

    /// Logs a frame seen at bus time `t` (never waits).
    pub fn frame(&self, t: MonoTime, frame: &Frame) {
        if let Some(tx) = &self.tx {
            let _ = tx.send(line(&self.clock, t, &self.iface, frame));
        }
    }

    /// Stops logging once every handle is dropped, writes what is queued, flushes; returns the
    /// number of lines written.
    pub fn finish(mut self) -> io::Result<u64> {
        self.tx.take();
        match self.writer.take() {
            Some(w) => w
                .join()
                .map_err(|_| io::Error::other("log writer panicked"))?,
            None => Ok(0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::codec::CanId;
    use std::time::Duration;

    #[test]
    fn lines_are_candump_l_and_complete_after_finish() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("x.log");
        let clock = WallClock::new(
            MonoTime::ZERO,
            UNIX_EPOCH + Duration::from_micros(1_700_000_000_123_456),
        );
        let log = CandumpLog::create(&path, "vcan0", clock).unwrap();
        let f = Frame::classic(CanId::standard(0x201), &[0xDE, 0xAD]).unwrap();
        let h = log.handle();
        for i in 0..1000u64 {
            h.frame(MonoTime::from_nanos(i * 1_000_000), &f);
        }
        drop(h);
        assert_eq!(log.finish().unwrap(), 1000);
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(
            text.starts_with("(1700000000.123456) vcan0 201#DEAD\n"),
            "{}",
            &text[..40]
        );
        assert!(text.ends_with('\n'));
        assert_eq!(text.lines().count(), 1000);
        assert!(text
            .lines()
            .last()
            .unwrap()
            .starts_with("(1700000001.122456)"));
    }
}
