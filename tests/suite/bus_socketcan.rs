//! The SocketCAN transport against a real vcan0, checked with can-utils (`cansend`, `candump`,
//! `cangen`) and `ip link`: frames both ways, a burst that must lose nothing, CAN FD, bus-off
//! from error frames, and the interface going down (or away) and coming back.
//!
//! Needs a kernel with SocketCAN and root (the tests take vcan0 down and up). Where there is
//! none (this project's development machines), every test prints a SKIPPED line and passes;
//! `scripts/vcan-smoke.sh` runs this binary inside the VM of `scripts/vcan-vm.sh` with
//! `HILLSIM_REQUIRE_VCAN=1`, which turns any skip into a failure. The interface is
//! `$HILLSIM_VCAN_IF` (default vcan0). The tests run one at a time (they share the interface).

use std::io::{BufRead, BufReader};

use hillsim::time::MonoTime;
use std::process::{Child, Command, Stdio};
use std::sync::mpsc as std_mpsc;
use std::time::{Duration, Instant};

use crate::resources::loud;
use hillsim::bus::{
    socketcan_available, BusError, CanRx, CanTx, Frame, LinkState, SocketCanBus, SocketCanConfig,
    TimestampedFrame, Transport,
};
use hillsim::codec::CanId;

static ONE_AT_A_TIME: tokio::sync::Mutex<()> = tokio::sync::Mutex::const_new(());

fn iface() -> String {
    std::env::var("HILLSIM_VCAN_IF").unwrap_or_else(|_| "vcan0".to_owned())
}

/// `true` if the test can run; otherwise says so loudly (and fails if a run was required).
fn vcan_ready(test: &str) -> bool {
    let required = std::env::var("HILLSIM_REQUIRE_VCAN").is_ok_and(|v| v == "1");
    let why = if !socketcan_available() {
        Some("no SocketCAN in this kernel (errno 97)".to_owned())
    } else if !std::path::Path::new(&format!("/sys/class/net/{}", iface())).exists() {
        Some(format!("no interface {}", iface()))
    } else {
        None
    };
    match why {
        None => true,
        Some(why) if required => panic!("{test}: {why}, but HILLSIM_REQUIRE_VCAN=1"),
        Some(why) => {
            loud(&format!(
                "SKIPPED {test}: {why}; run scripts/vcan-smoke.sh (boots a VM with vcan0 via \
                 scripts/vcan-vm.sh)"
            ));
            false
        }
    }
}

fn sid(id: u32) -> CanId {
    CanId::standard(id)
}

fn run(program: &str, args: &[&str]) {
    let status = Command::new(program)
        .args(args)
        .status()
        .unwrap_or_else(|e| panic!("cannot run {program}: {e}"));
    assert!(status.success(), "{program} {args:?} failed: {status}");
}

fn ip_link(args: &[&str]) {
    let mut all = vec!["link"];
    all.extend_from_slice(args);
    run("ip", &all);
}

fn cansend(frame: &str) {
    run("cansend", &[&iface(), frame]);
}

/// Waits until `cond` holds, polling every 20 ms, or panics after `limit` with `what`.
async fn eventually(limit: Duration, what: &str, mut cond: impl FnMut() -> bool) {
    let start = Instant::now();
    while !cond() {
        assert!(start.elapsed() < limit, "not within {limit:?}: {what}");
        tokio::time::sleep(Duration::from_millis(20)).await;
    }
}

async fn recv_within(rx: &mut impl CanRx, limit: Duration) -> TimestampedFrame {
    tokio::time::timeout(limit, rx.recv())
        .await
        .unwrap_or_else(|_| panic!("no frame within {limit:?}"))
        .expect("transport closed")
}

/// A `candump -L` of the interface, read line by line on a thread.
struct Candump {
    child: Child,
    lines: std_mpsc::Receiver<String>,
}

/// Identifier of the frames that only tell us candump is listening.
const MARKER_ID: u32 = 0x7FE;

impl Candump {
    /// Starts candump and waits until it demonstrably receives (a marker frame shows up).
    async fn start(tx: &impl CanTx) -> Self {
        let mut child = Command::new("candump")
            .args(["-L", &iface()])
            .stdout(Stdio::piped())
            .spawn()
            .expect("cannot run candump");
        let stdout = child.stdout.take().unwrap();
        let (line_tx, lines) = std_mpsc::channel();
        std::thread::spawn(move || {
            for line in BufReader::new(stdout).lines().map_while(Result::ok) {
                if line_tx.send(line).is_err() {
                    break;
                }
            }
        });
        let mut dump = Candump { child, lines };
        let marker = Frame::classic(sid(MARKER_ID), &[0xAA]).unwrap();
        let start = Instant::now();
        loop {
            assert!(
                start.elapsed() < Duration::from_secs(10),
                "candump never listened"
            );
            tx.send(&marker).unwrap();
            tokio::time::sleep(Duration::from_millis(100)).await;
            if dump.drain().iter().any(|f| f.id() == sid(MARKER_ID)) {
                return dump;
            }
        }
    }

    /// Frames candump printed so far (markers excluded), parsed from `(t) iface FRAME` lines.
    fn drain(&mut self) -> Vec<Frame> {
        self.lines
            .try_iter()
            .map(|line| {
                let text = line.split_whitespace().nth(2).expect("candump -L line");
                text.parse::<Frame>()
                    .unwrap_or_else(|e| panic!("candump printed {line:?}: {e}"))
            })
            .collect()
    }

    /// Waits for `n` non-marker frames.
    async fn expect(&mut self, n: usize, limit: Duration) -> Vec<Frame> {
        let start = Instant::now();
        let mut got = Vec::new();
        while got.len() < n {
            got.extend(
                self.drain()
                    .into_iter()
                    .filter(|f| f.id() != sid(MARKER_ID)),
            );
            assert!(
                start.elapsed() < limit,
                "candump saw {} of {n} frames: {got:?}",
                got.len()
            );
            tokio::time::sleep(Duration::from_millis(20)).await;
        }
        got
    }
}

impl Drop for Candump {
    fn drop(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

/// Restores the interface (re-created and up) however a test ends.
struct RestoreIface;

impl Drop for RestoreIface {
    fn drop(&mut self) {
        let name = iface();
        if !std::path::Path::new(&format!("/sys/class/net/{name}")).exists() {
            let _ = Command::new("ip")
                .args(["link", "add", "dev", &name, "type", "vcan"])
                .status();
            let _ = Command::new("ip")
                .args(["link", "set", &name, "mtu", "72"])
                .status();
        }
        let _ = Command::new("ip")
            .args(["link", "set", "up", &name])
            .status();
    }
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_sent_reach_candump_exactly() {
    if !vcan_ready("frames_sent_reach_candump_exactly") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let (tx, mut rx) = SocketCanBus::open(SocketCanConfig::new(&iface()))
        .unwrap()
        .split();
    let mut dump = Candump::start(&tx).await;
    let frames = [
        Frame::classic(sid(0x123), &[0xDE, 0xAD, 0xBE, 0xEF]).unwrap(),
        Frame::classic(CanId::extended(0x18FE_F100), &[1, 2, 3, 4, 5, 6, 7, 8]).unwrap(),
        Frame::classic(CanId::extended(0x42), &[]).unwrap(),
        Frame::remote(sid(0x321), 4).unwrap(),
    ];
    let before = MonoTime::now();
    for f in &frames {
        let t = tx.send(f).unwrap();
        assert!(t >= before);
    }
    assert_eq!(
        dump.expect(frames.len(), Duration::from_secs(5)).await,
        frames
    );
    assert!(
        rx.try_recv().is_none(),
        "the sending socket received its own frames"
    );
    let c = tx.counters();
    assert_eq!(c.send_failed, 0);
    assert!(c.sent > frames.len() as u64, "{c:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn frames_from_cansend_arrive_with_kernel_timestamps() {
    if !vcan_ready("frames_from_cansend_arrive_with_kernel_timestamps") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    let texts = [
        "123#0102",
        "1FFFFFFF#DEADBEEFCAFE",
        "7FF#",
        "010#R3",
        "00000010#11.22",
    ];
    let mut last = MonoTime::ZERO;
    for text in texts {
        let sent_after = MonoTime::now();
        cansend(text);
        let got = recv_within(&mut bus, Duration::from_secs(5)).await;
        assert_eq!(got.frame, text.parse::<Frame>().unwrap());
        let now = MonoTime::now();
        assert!(got.t >= sent_after, "stamped before it was sent: {got:?}");
        assert!(got.t <= now && got.t >= last, "{got:?}");
        last = got.t;
    }
    let c = CanRx::counters(&bus);
    assert_eq!((c.received, c.rx_dropped, c.error_frames), (5, 0, 0));
    let info = bus.info();
    assert!(
        info.rx_buffer_bytes >= 8 << 20,
        "receive buffer only {} bytes (forced: {})",
        info.rx_buffer_bytes,
        info.rx_buffer_forced
    );
    eprintln!("receive buffer granted: {info:?}");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_cangen_burst_loses_nothing() {
    if !vcan_ready("a_cangen_burst_loses_nothing") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    const N: usize = 20_000;
    // -g 0: no gap, as fast as the sender can; -I i -D i: incrementing id and payload.
    let n = N.to_string();
    let gen = std::thread::spawn(move || {
        run(
            "cangen",
            &[
                &iface(),
                "-g",
                "0",
                "-n",
                &n,
                "-I",
                "i",
                "-L",
                "8",
                "-D",
                "i",
            ],
        )
    });
    let start = Instant::now();
    let mut got = 0usize;
    let mut last_id = None;
    while got < N {
        let f = recv_within(&mut bus, Duration::from_secs(20)).await;
        let id = f.frame.id().id;
        if let Some(prev) = last_id {
            assert_eq!(
                id,
                (prev + 1) & 0x7FF,
                "frame lost or reordered after {got}"
            );
        }
        last_id = Some(id);
        got += 1;
    }
    gen.join().unwrap();
    let c = CanRx::counters(&bus);
    eprintln!("{N} frames from cangen in {:?}: {c:?}", start.elapsed());
    assert_eq!(
        (c.received, c.rx_dropped, c.kernel_rx_dropped),
        (N as u64, 0, 0)
    );
}

/// The receive buffer alone holds a 20,000-frame burst while the reader cannot run at all (a
/// default-sized buffer kept 278 of them, see ../shared/vcan-vm.md).
#[test]
fn a_stalled_reader_still_gets_a_20000_frame_burst() {
    if !vcan_ready("a_stalled_reader_still_gets_a_20000_frame_burst") {
        return;
    }
    let _one = ONE_AT_A_TIME.blocking_lock();
    // One thread: while this thread blocks below, the supervisor task cannot read.
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
        const N: usize = 20_000;
        let n = N.to_string();
        std::thread::spawn(move || run("cangen", &[&iface(), "-g", "0", "-n", &n, "-L", "8"]))
            .join()
            .unwrap();
        assert_eq!(
            CanRx::counters(&bus).received,
            0,
            "the reader ran during the burst"
        );
        let mut got = 0;
        while got < N {
            recv_within(&mut bus, Duration::from_secs(20)).await;
            got += 1;
        }
        let c = CanRx::counters(&bus);
        assert_eq!(
            (c.received, c.rx_dropped, c.kernel_rx_dropped),
            (N as u64, 0, 0)
        );
        tokio::time::sleep(Duration::from_millis(200)).await;
        assert!(bus.try_recv().is_none(), "more frames than cangen sent");
    });
}

/// The counter-check of the test above: with Linux's default-sized receive buffer
/// (212,992 bytes) the same stalled burst loses most frames, and the kernel's drop count
/// (`kernel_rx_dropped`) accounts for every one of them.
#[test]
fn a_default_sized_buffer_loses_the_burst_and_counts_every_loss() {
    if !vcan_ready("a_default_sized_buffer_loses_the_burst_and_counts_every_loss") {
        return;
    }
    let _one = ONE_AT_A_TIME.blocking_lock();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    rt.block_on(async {
        let mut cfg = SocketCanConfig::new(&iface());
        cfg.rx_buffer_bytes = 212_992 / 2; // the kernel doubles it
        let mut bus = SocketCanBus::open(cfg).unwrap();
        assert_eq!(bus.info().rx_buffer_bytes, 212_992);
        const N: u64 = 20_000;
        let n = N.to_string();
        std::thread::spawn(move || run("cangen", &[&iface(), "-g", "0", "-n", &n, "-L", "8"]))
            .join()
            .unwrap();
        let mut got = 0u64;
        while tokio::time::timeout(Duration::from_millis(500), bus.recv())
            .await
            .is_ok()
        {
            got += 1;
        }
        let c = CanRx::counters(&bus);
        eprintln!(
            "default buffer kept {got} of {N} frames: {} bytes of buffer per queued frame",
            212_992 / got.max(1)
        );
        assert!(
            got < N / 10,
            "kept {got} of {N}: the buffer is larger than thought"
        );
        assert_eq!(c.received, got);
        assert_eq!(c.received + c.kernel_rx_dropped, N, "{c:?}");
    });
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn can_fd_frames_go_both_ways() {
    if !vcan_ready("can_fd_frames_go_both_ways") {
        return;
    }
    let mtu = std::fs::read_to_string(format!("/sys/class/net/{}/mtu", iface())).unwrap();
    if mtu.trim() != "72" {
        let name = iface();
        loud(&format!(
            "SKIPPED can_fd_frames_go_both_ways: {name} has MTU {} (not CAN FD); \
             `ip link set {name} mtu 72`",
            mtu.trim()
        ));
        assert!(
            std::env::var("HILLSIM_REQUIRE_VCAN").is_err(),
            "FD required"
        );
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let (tx, mut rx) = SocketCanBus::open(SocketCanConfig::new(&iface()).with_fd(true))
        .unwrap()
        .split();
    let mut dump = Candump::start(&tx).await;
    let data: Vec<u8> = (0..64).collect();
    let fd = Frame::fd(CanId::extended(0x18DA_F110), &data, true).unwrap();
    let classic = Frame::classic(sid(0x100), &[9]).unwrap();
    tx.send(&fd).unwrap();
    tx.send(&classic).unwrap();
    assert_eq!(dump.expect(2, Duration::from_secs(5)).await, [fd, classic]);
    cansend("123##1112233445566778899AABBCC");
    let got = recv_within(&mut rx, Duration::from_secs(5)).await;
    assert_eq!(
        got.frame,
        "123##1112233445566778899AABBCC".parse::<Frame>().unwrap()
    );
    // A classic socket refuses FD frames before they reach the kernel.
    let classic_bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    assert!(matches!(classic_bus.send(&fd), Err(BusError::FdNotEnabled)));
}

/// Removes a traffic-control qdisc from the interface however a test ends.
struct RestoreQdisc;

impl Drop for RestoreQdisc {
    fn drop(&mut self) {
        let _ = Command::new("tc")
            .args(["qdisc", "del", "dev", &iface(), "root"])
            .status();
    }
}

/// A full transmit queue (ENOBUFS, as a real controller's queue gives when the bus is slower
/// than the sender): a token-bucket qdisc that lets through about 10 frames/s and queues at
/// most a few makes vcan0 behave so. Sends fail fast with `TxQueueFull`, are counted, the link
/// stays up, and sending works again once the queue drains.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_full_transmit_queue_fails_fast_and_is_counted() {
    if !vcan_ready("a_full_transmit_queue_fails_fast_and_is_counted") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let _restore = RestoreQdisc;
    run(
        "tc",
        &[
            "qdisc",
            "add",
            "dev",
            &iface(),
            "root",
            "tbf",
            "rate",
            "8kbit",
            "burst",
            "2kb",
            "limit",
            "200",
        ],
    );
    let bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    let f = Frame::classic(sid(0x500), &[5; 8]).unwrap();
    let start = Instant::now();
    let (mut ok, mut full) = (0u64, 0u64);
    for _ in 0..500 {
        match bus.send(&f) {
            Ok(_) => ok += 1,
            Err(BusError::TxQueueFull) => full += 1,
            Err(other) => panic!("unexpected send error {other}"),
        }
    }
    let took = start.elapsed();
    eprintln!("500 sends into a full queue: {ok} queued, {full} refused, in {took:?}");
    assert!(full > 0, "the queue never filled");
    assert!(took < Duration::from_secs(2), "sending blocked: {took:?}");
    let c = CanTx::counters(&bus);
    assert_eq!(
        (c.sent, c.send_failed, c.send_failed_queue_full),
        (ok, full, full)
    );
    assert_eq!(c.link, LinkState::Up);
    drop(_restore);
    eventually(Duration::from_secs(5), "sending works again", || {
        bus.send(&f).is_ok()
    })
    .await;
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn bus_off_error_frames_stop_sending_until_restart() {
    if !vcan_ready("bus_off_error_frames_stop_sending_until_restart") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    let f = Frame::classic(sid(0x200), &[1]).unwrap();
    bus.send(&f).unwrap();
    // An error frame with CAN_ERR_BUSOFF (0x40), as a controller driver would report it;
    // cansend writes an error frame for an 8-digit id with the error flag 0x20000000.
    cansend("20000040#0000000000000000");
    eventually(Duration::from_secs(3), "bus-off seen", || {
        CanTx::counters(&bus).link == LinkState::BusOff
    })
    .await;
    assert!(matches!(bus.send(&f), Err(BusError::BusOff)));
    cansend("20000100#0000000000000000"); // CAN_ERR_RESTARTED
    eventually(Duration::from_secs(3), "restart seen", || {
        CanTx::counters(&bus).link == LinkState::Up
    })
    .await;
    bus.send(&f).unwrap();
    let c = CanTx::counters(&bus);
    assert_eq!((c.error_frames, c.bus_off_events), (2, 1), "{c:?}");
    assert_eq!(
        (c.sent, c.send_failed, c.send_failed_bus_off),
        (2, 1, 1),
        "{c:?}"
    );
    assert_eq!(c.received, 0, "error frames were queued as data");
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn interface_down_for_two_seconds_then_up_reconnects_and_resumes() {
    if !vcan_ready("interface_down_for_two_seconds_then_up_reconnects_and_resumes") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let _restore = RestoreIface;
    let (tx, mut rx) = SocketCanBus::open(SocketCanConfig::new(&iface()))
        .unwrap()
        .split();
    let f = Frame::classic(sid(0x300), &[3]).unwrap();
    tx.send(&f).unwrap();

    ip_link(&["set", "down", &iface()]);
    let down_at = Instant::now();
    eventually(Duration::from_secs(3), "link seen down", || {
        tx.counters().link == LinkState::Down
    })
    .await;
    eprintln!("down detected after {:?}", down_at.elapsed());
    // Publishing keeps going (as the plant would, every 10 ms) and every failure is counted.
    let mut failed = 0u64;
    while down_at.elapsed() < Duration::from_secs(2) {
        match tx.send(&f) {
            Err(BusError::InterfaceDown) | Err(BusError::InterfaceGone) => failed += 1,
            other => panic!("send while down: {other:?}"),
        }
        tokio::time::sleep(Duration::from_millis(10)).await;
    }
    ip_link(&["set", "up", &iface()]);
    let up_at = Instant::now();
    eventually(Duration::from_secs(4), "link back up", || {
        tx.counters().link == LinkState::Up
    })
    .await;
    eprintln!(
        "reconnected {:?} after the interface came up",
        up_at.elapsed()
    );

    let c = tx.counters();
    assert!(c.reopen_attempts >= 1 && c.reconnects == 1, "{c:?}");
    assert_eq!(
        (c.send_failed, c.send_failed_down),
        (failed, failed),
        "{c:?}"
    );
    assert!(failed >= 50, "only {failed} sends attempted while down");

    // Resumed both ways.
    let mut dump = Candump::start(&tx).await;
    tx.send(&f).unwrap();
    assert_eq!(dump.expect(1, Duration::from_secs(5)).await, [f]);
    while rx.try_recv().is_some() {}
    cansend("301#04");
    let got = recv_within(&mut rx, Duration::from_secs(5)).await;
    assert_eq!(got.frame, "301#04".parse::<Frame>().unwrap());
}

/// Down and up again quicker than the once-a-second health check: the kernel reports the
/// ENETDOWN on the next read; the frames that arrived after it must not be lost.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn a_blip_shorter_than_a_health_check_loses_no_later_frame() {
    if !vcan_ready("a_blip_shorter_than_a_health_check_loses_no_later_frame") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let _restore = RestoreIface;
    let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    run(
        "sh",
        &[
            "-c",
            &format!("ip link set down {0} && ip link set up {0}", iface()),
        ],
    );
    let texts = ["601#01", "602#02", "603#03"];
    for text in texts {
        cansend(text);
    }
    for text in texts {
        let got = recv_within(&mut bus, Duration::from_secs(5)).await;
        assert_eq!(got.frame, text.parse::<Frame>().unwrap());
    }
    let c = CanRx::counters(&bus);
    assert_eq!(c.link, LinkState::Up, "{c:?}");
    eprintln!("after the blip: {c:?}");
}

/// An interface that exists but is down at start is accepted and waited for; a missing one is
/// refused with its name.
#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn opening_a_down_interface_waits_for_it_and_a_missing_one_is_refused() {
    if !vcan_ready("opening_a_down_interface_waits_for_it_and_a_missing_one_is_refused") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let _restore = RestoreIface;
    match SocketCanBus::open(SocketCanConfig::new("hillsim-nosuch0")) {
        Err(BusError::NoSuchInterface(name)) => assert_eq!(name, "hillsim-nosuch0"),
        other => panic!("opening a missing interface gave {other:?}"),
    }
    ip_link(&["set", "down", &iface()]);
    let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    assert_eq!(CanTx::counters(&bus).link, LinkState::Down);
    let f = Frame::classic(sid(0x700), &[7]).unwrap();
    assert!(matches!(bus.send(&f), Err(BusError::InterfaceDown)));
    ip_link(&["set", "up", &iface()]);
    eventually(Duration::from_secs(4), "link up", || {
        CanTx::counters(&bus).link == LinkState::Up
    })
    .await;
    bus.send(&f).unwrap();
    cansend("701#07");
    let got = recv_within(&mut bus, Duration::from_secs(5)).await;
    assert_eq!(got.frame, "701#07".parse::<Frame>().unwrap());
    let c = CanTx::counters(&bus);
    assert_eq!(
        (c.sent, c.send_failed_down, c.reconnects),
        (1, 1, 1),
        "{c:?}"
    );
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn interface_deleted_and_recreated_reconnects() {
    if !vcan_ready("interface_deleted_and_recreated_reconnects") {
        return;
    }
    let _one = ONE_AT_A_TIME.lock().await;
    let _restore = RestoreIface;
    let mut bus = SocketCanBus::open(SocketCanConfig::new(&iface())).unwrap();
    ip_link(&["del", "dev", &iface()]);
    eventually(Duration::from_secs(3), "link seen gone", || {
        CanTx::counters(&bus).link == LinkState::Down
    })
    .await;
    let f = Frame::classic(sid(0x400), &[4]).unwrap();
    assert!(bus.send(&f).unwrap_err().is_link_lost());
    tokio::time::sleep(Duration::from_millis(1500)).await;
    ip_link(&["add", "dev", &iface(), "type", "vcan"]);
    ip_link(&["set", &iface(), "mtu", "72"]);
    ip_link(&["set", "up", &iface()]);
    eventually(Duration::from_secs(4), "link back", || {
        CanTx::counters(&bus).link == LinkState::Up
    })
    .await;
    cansend("401#05");
    let got = recv_within(&mut bus, Duration::from_secs(5)).await;
    assert_eq!(got.frame, "401#05".parse::<Frame>().unwrap());
    let c = CanTx::counters(&bus);
    assert!(c.reconnects == 1 && c.reopen_attempts >= 1, "{c:?}");
}
