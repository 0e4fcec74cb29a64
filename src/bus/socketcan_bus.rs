//! The SocketCAN transport: a Linux CAN interface (`can0`, `vcan0`, ...) through the `socketcan`
//! crate's tokio sockets, classic (`CanSocket`) or FD (`CanFdSocket`), kept alive by a
//! supervisor task.
//!
//! Receiving: one tokio task (the supervisor) reads the socket continuously and queues data
//! frames for [`SocketCanRx`] in a bounded queue (`rx_queue_frames`; a frame arriving when it is
//! full is dropped and counted in `rx_dropped`). Each frame carries the kernel's receive
//! timestamp (`SO_TIMESTAMPNS`, taken when the frame entered the socket), mapped onto
//! `CLOCK_MONOTONIC`; if the kernel gives none, the time of the read.
//!
//! Error frames are enabled (all classes) and counted; one reporting bus-off puts the link in
//! [`LinkState::BusOff`], in which sends are refused and counted, until a "restarted" error frame
//! or any received data frame shows the controller is back.
//!
//! Receive buffer: the socket's `SO_RCVBUF` is set to `rx_buffer_bytes` (default 8 MiB, which the
//! kernel doubles to 16 MiB), with `SO_RCVBUFFORCE` when permitted (root or CAP_NET_ADMIN) so
//! that `net.core.rmem_max` does not cap it. Why 8 MiB: each queued classic frame costs 766
//! bytes of buffer (its socket-buffer overhead, not its 16 bytes: Linux's default 212,992-byte
//! buffer keeps 278 frames of a burst, measured by the test
//! `a_default_sized_buffer_loses_the_burst_and_counts_every_loss`), so 16 MiB hold about 21,900
//! frames: one second of a saturated 1 Mbit/s bus (at most about 21,000 frames/s, for frames
//! without data). The reader may thus stall for a second without losing a frame (the test
//! `a_stalled_reader_still_gets_a_20000_frame_burst`). FD frames cost more per frame (not
//! measured). The effective size is reported in [`SocketCanInfo`]; frames the kernel still had
//! to drop are counted (`kernel_rx_dropped`, from `SO_MEMINFO`).
//!
//! Faults: sending never waits. Interface down or gone, bus-off and a full transmit queue
//! (ENOBUFS) fail the send with a typed [`BusError`] and are counted. When the link is lost (the
//! health check over netlink, every `retry_interval`, finds the interface down or missing; or a
//! read or write fails with ENETDOWN/ENODEV and the interface is not up), the supervisor closes
//! the socket and retries opening the interface every `retry_interval` (default 1 s), counting
//! attempts, until it is up again; then publishing and receiving resume (`reconnects`). A
//! down-and-up quicker than the health check keeps the socket (it stays bound) and loses no
//! frame received after it. Nothing panics and no caller blocks. (tokio does not wake a reader
//! on a bare socket error, which is why the health check, not the read, notices a link loss:
//! within `retry_interval`.)
//!
//! This module owns the kernel interface only; it must not interpret frames.

use std::io;
use std::os::fd::AsRawFd;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex, PoisonError, RwLock};
use std::time::{Duration, SystemTime};

use socketcan::frame::{can_frame_default, canfd_frame_default};
use socketcan::{
    tokio as sctokio, CanAnyFrame, CanFdFrame, CanFrame, CanInterface, CanTimestamps, SocketOptions,
};
use tokio::sync::{mpsc, Notify};

use super::stats::Stats;
use super::{
    BusCounters, BusError, CanRx, CanTx, Duplex, Frame, FrameKind, LinkState, TimestampedFrame,
};
use crate::codec::CanId;
use crate::time::MonoTime;

/// Default requested receive buffer (`SO_RCVBUF`); see the module doc for the reasoning.
pub const DEFAULT_RX_BUFFER_BYTES: usize = 8 << 20;
/// Default length of the queue between the supervisor and [`SocketCanRx`], in frames (about
/// 3 s of a saturated 1 Mbit/s bus).
pub const DEFAULT_RX_QUEUE_FRAMES: usize = 65_536;

/// How to open a SocketCAN interface.
#[derive(Clone, Debug)]
pub struct SocketCanConfig {
    /// Interface name, e.g. `vcan0`.
    pub interface: String,
    /// Open a CAN FD socket (receives and sends FD frames too; the interface needs MTU 72).
    pub fd: bool,
    /// Requested receive buffer in bytes.
    pub rx_buffer_bytes: usize,
    /// Queue length between the supervisor and the receiver, in frames.
    pub rx_queue_frames: usize,
    /// Time between attempts to reopen a lost interface, and between health checks.
    pub retry_interval: Duration,
}

impl SocketCanConfig {
    /// Defaults for `interface`: classic CAN, 8 MiB receive buffer, 1 s retry.
    pub fn new(interface: &str) -> Self {
        Self {
            interface: interface.to_owned(),
            fd: false,
            rx_buffer_bytes: DEFAULT_RX_BUFFER_BYTES,
            rx_queue_frames: DEFAULT_RX_QUEUE_FRAMES,
            retry_interval: Duration::from_secs(1),
        }
    }

    /// The same with CAN FD enabled.
    pub fn with_fd(mut self, fd: bool) -> Self {
        self.fd = fd;
        self
    }
}

/// What the kernel granted at the latest (re)open.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct SocketCanInfo {
    /// Interface name.
    pub interface: String,
    /// Whether the socket is a CAN FD socket.
    pub fd: bool,
    /// `SO_RCVBUF` as read back from the kernel (the kernel doubles the requested value).
    pub rx_buffer_bytes: usize,
    /// Whether `SO_RCVBUFFORCE` was permitted (otherwise `net.core.rmem_max` caps the buffer).
    pub rx_buffer_forced: bool,
}

/// Whether this kernel has SocketCAN (a raw CAN socket can be created). `false` on a kernel
/// without `CONFIG_CAN`, where `socket(AF_CAN)` fails with errno 97.
pub fn socketcan_available() -> bool {
    use nix::sys::socket::{socket, AddressFamily, SockFlag, SockProtocol, SockType};
    // The descriptor, if any, is an `OwnedFd`, closed when dropped right here.
    socket(
        AddressFamily::Can,
        SockType::Raw,
        SockFlag::SOCK_CLOEXEC,
        SockProtocol::CanRaw,
    )
    .is_ok()
}

/// An open SocketCAN interface: both halves. Use it directly, or [`split`](super::Transport::split) it.
pub type SocketCanBus = Duplex<SocketCanTx, SocketCanRx>;

/// The sending half. Clones share the socket and counters.
#[derive(Clone, Debug)]
pub struct SocketCanTx {
    shared: Arc<Shared>,
    _alive: Arc<Alive>,
}

/// The receiving half.
#[derive(Debug)]
pub struct SocketCanRx {
    shared: Arc<Shared>,
    queue: mpsc::Receiver<TimestampedFrame>,
    _alive: Arc<Alive>,
}

/// State shared by the halves and the supervisor task.
#[derive(Debug)]
struct Shared {
    cfg: SocketCanConfig,
    stats: Stats,
    socket: RwLock<Option<Arc<Sock>>>,
    info: Mutex<SocketCanInfo>,
    link_lost: Notify,
    shutdown: Notify,
    stopped: AtomicBool,
    /// Kernel receive drops of sockets already closed (reconnects open new ones).
    closed_kernel_drops: AtomicU64,
}

/// Held by both halves; when the last one is dropped the supervisor stops and the socket closes.
#[derive(Debug)]
struct Alive(Arc<Shared>);

impl Drop for Alive {
    fn drop(&mut self) {
        self.0.stopped.store(true, Ordering::Release);
        self.0.shutdown.notify_one();
    }
}

impl SocketCanBus {
    /// Opens `cfg.interface` and starts its supervisor on the current tokio runtime.
    ///
    /// Fails with [`BusError::Unsupported`] on a kernel without SocketCAN,
    /// [`BusError::NoSuchInterface`] if the interface does not exist, and
    /// [`BusError::NoRuntime`] outside a tokio runtime. An interface that exists but is down is
    /// accepted: the link starts [`LinkState::Down`] and is retried every `retry_interval`.
    pub fn open(cfg: SocketCanConfig) -> Result<Self, BusError> {
        let runtime = tokio::runtime::Handle::try_current().map_err(|_| BusError::NoRuntime)?;
        if !socketcan_available() {
            return Err(BusError::Unsupported);
        }
        if CanInterface::open(&cfg.interface).is_err() {
            return Err(BusError::NoSuchInterface(cfg.interface.clone()));
        }
        let (queue_tx, queue) = mpsc::channel(cfg.rx_queue_frames.max(1));
        let shared = Arc::new(Shared {
            info: Mutex::new(SocketCanInfo {
                interface: cfg.interface.clone(),
                fd: cfg.fd,
                ..SocketCanInfo::default()
            }),
            cfg,
            stats: Stats::default(),
            socket: RwLock::new(None),
            link_lost: Notify::new(),
            shutdown: Notify::new(),
            stopped: AtomicBool::new(false),
            closed_kernel_drops: AtomicU64::new(0),
        });
        // The first open happens here, synchronously, so that the caller gets its errors.
        match shared.try_open() {
            Ok(()) => {}
            Err(BusError::InterfaceDown) => shared.stats.set_link(LinkState::Down),
            Err(BusError::InterfaceGone) => {
                return Err(BusError::NoSuchInterface(shared.cfg.interface.clone()))
            }
            Err(other) => return Err(other),
        }
        runtime.spawn(supervise(shared.clone(), queue_tx));
        let alive = Arc::new(Alive(shared.clone()));
        Ok(Duplex::new(
            SocketCanTx {
                shared: shared.clone(),
                _alive: alive.clone(),
            },
            SocketCanRx {
                shared,
                queue,
                _alive: alive,
            },
        ))
    }

    /// What the kernel granted at the latest (re)open.
    pub fn info(&self) -> SocketCanInfo {
        self.tx().info()
    }
}

impl SocketCanTx {
    /// What the kernel granted at the latest (re)open.
    pub fn info(&self) -> SocketCanInfo {
        self.shared
            .info
            .lock()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    fn try_send(&self, frame: &Frame) -> Result<(), BusError> {
        if frame.is_fd() && !self.shared.cfg.fd {
            return Err(BusError::FdNotEnabled);
        }
        if self.shared.stats.link() == LinkState::BusOff {
            return Err(BusError::BusOff);
        }
        let sock = self.shared.current().ok_or(BusError::InterfaceDown)?;
        let result = sock.try_write(frame);
        if let Err(err) = &result {
            if err.is_link_lost() {
                self.shared.link_lost.notify_one();
            }
        }
        result
    }
}

impl CanTx for SocketCanTx {
    fn send(&self, frame: &Frame) -> Result<MonoTime, BusError> {
        match self.try_send(frame) {
            Ok(()) => {
                self.shared.stats.sent();
                Ok(MonoTime::now())
            }
            Err(err) => {
                self.shared.stats.send_failed(&err);
                Err(err)
            }
        }
    }

    fn counters(&self) -> BusCounters {
        self.shared.counters()
    }
}

impl CanRx for SocketCanRx {
    fn try_recv(&mut self) -> Option<TimestampedFrame> {
        self.queue.try_recv().ok()
    }

    async fn recv(&mut self) -> Option<TimestampedFrame> {
        self.queue.recv().await
    }

    fn counters(&self) -> BusCounters {
        self.shared.counters()
    }
}

impl Shared {
    fn counters(&self) -> BusCounters {
        let mut c = self.stats.snapshot();
        let current = self.current().map_or(0, |sock| sock.kernel_drops());
        c.kernel_rx_dropped = self.closed_kernel_drops.load(Ordering::Relaxed) + current;
        c
    }

    /// Closes the current socket, keeping its kernel drop count.
    fn close_socket(&self) {
        let old = self
            .socket
            .write()
            .unwrap_or_else(PoisonError::into_inner)
            .take();
        if let Some(sock) = old {
            self.closed_kernel_drops
                .fetch_add(sock.kernel_drops(), Ordering::Relaxed);
        }
    }

    fn current(&self) -> Option<Arc<Sock>> {
        self.socket
            .read()
            .unwrap_or_else(PoisonError::into_inner)
            .clone()
    }

    fn install_socket(&self, sock: Sock) {
        *self.socket.write().unwrap_or_else(PoisonError::into_inner) = Some(Arc::new(sock));
    }

    /// Checks that the interface exists and is up, then opens and configures a socket on it.
    fn try_open(&self) -> Result<(), BusError> {
        check_interface(&self.cfg.interface)?;
        let (sock, info) = Sock::open(&self.cfg).map_err(BusError::from_io)?;
        if info.rx_buffer_bytes < self.cfg.rx_buffer_bytes {
            tracing::warn!(
                interface = %self.cfg.interface,
                granted = info.rx_buffer_bytes,
                requested = self.cfg.rx_buffer_bytes,
                "CAN receive buffer smaller than requested (SO_RCVBUFFORCE not permitted; \
                 raise net.core.rmem_max or run with CAP_NET_ADMIN): a burst may lose frames"
            );
        }
        *self.info.lock().unwrap_or_else(PoisonError::into_inner) = info;
        self.install_socket(sock);
        self.stats.set_link(LinkState::Up);
        Ok(())
    }
}

/// `Ok` if the interface exists and is administratively up.
fn check_interface(name: &str) -> Result<(), BusError> {
    let iface = CanInterface::open(name).map_err(|_| BusError::InterfaceGone)?;
    match iface.details() {
        Ok(details) if details.is_up => Ok(()),
        Ok(_) => Err(BusError::InterfaceDown),
        // The interface vanished between the two netlink calls.
        Err(_) => Err(BusError::InterfaceGone),
    }
}

/// What one read from the socket produced.
enum Received {
    Data(Frame, Option<SystemTime>),
    Error(u32),
}

/// The socket, classic or FD.
#[derive(Debug)]
enum Sock {
    Classic(sctokio::CanSocket),
    Fd(sctokio::CanFdSocket),
}

impl Sock {
    fn open(cfg: &SocketCanConfig) -> io::Result<(Self, SocketCanInfo)> {
        let sock = if cfg.fd {
            Sock::Fd(sctokio::CanFdSocket::open(&cfg.interface)?)
        } else {
            Sock::Classic(sctokio::CanSocket::open(&cfg.interface)?)
        };
        let info = match &sock {
            Sock::Classic(s) => configure(s, cfg)?,
            Sock::Fd(s) => configure(s, cfg)?,
        };
        Ok((sock, info))
    }

    fn raw_fd(&self) -> std::os::fd::RawFd {
        match self {
            Sock::Classic(s) => s.as_raw_fd(),
            Sock::Fd(s) => s.as_raw_fd(),
        }
    }

    /// Frames the kernel dropped on this socket for want of receive buffer (`SO_MEMINFO`).
    fn kernel_drops(&self) -> u64 {
        let mut info = [0u32; libc::SK_MEMINFO_DROPS as usize + 1];
        match get_socket_option(self.raw_fd(), libc::SO_MEMINFO, &mut info) {
            Ok(len) if len >= std::mem::size_of_val(&info) => {
                u64::from(info[libc::SK_MEMINFO_DROPS as usize])
            }
            _ => 0,
        }
    }

    fn try_write(&self, frame: &Frame) -> Result<(), BusError> {
        let result = match self {
            Sock::Classic(s) => s.try_write_frame(CanFrame::from(to_raw_classic(frame))),
            Sock::Fd(s) => {
                let any = if frame.is_fd() {
                    CanAnyFrame::Fd(CanFdFrame::from(to_raw_fd(frame)))
                } else {
                    CanAnyFrame::from(CanFrame::from(to_raw_classic(frame)))
                };
                s.try_write_frame(&any)
            }
        };
        result.map_err(BusError::from_io)
    }

    async fn read(&self) -> io::Result<Received> {
        let (any, ts): (CanAnyFrame, CanTimestamps) = match self {
            Sock::Classic(s) => {
                let (f, ts) = s.read_frame_with_timestamps().await?;
                (f.into(), ts)
            }
            Sock::Fd(s) => s.read_frame_with_timestamps().await?,
        };
        Ok(match any {
            CanAnyFrame::Error(e) => Received::Error(e.error_bits()),
            CanAnyFrame::Normal(d) => Received::Data(from_raw_classic(d.as_ref()), ts.socket),
            CanAnyFrame::Remote(r) => Received::Data(from_raw_classic(r.as_ref()), ts.socket),
            CanAnyFrame::Fd(f) => Received::Data(from_raw_fd(f.as_ref()), ts.socket),
        })
    }
}

/// Enables error frames and kernel receive timestamps and sizes the receive buffer.
fn configure<S: SocketOptions>(sock: &S, cfg: &SocketCanConfig) -> io::Result<SocketCanInfo> {
    sock.set_error_filter_accept_all()?;
    sock.set_recv_timestamp(true)?;
    let requested = cfg.rx_buffer_bytes.min(i32::MAX as usize) as libc::c_int;
    let forced = sock
        .set_socket_option_int(libc::SOL_SOCKET, libc::SO_RCVBUFFORCE, requested)
        .is_ok();
    if !forced {
        sock.set_socket_option_int(libc::SOL_SOCKET, libc::SO_RCVBUF, requested)?;
    }
    Ok(SocketCanInfo {
        interface: cfg.interface.clone(),
        fd: cfg.fd,
        rx_buffer_bytes: rcvbuf(sock.as_raw_fd())?,
        rx_buffer_forced: forced,
    })
}

/// `SO_RCVBUF` as the kernel reports it (through the raw descriptor: the tokio socket of
/// `socketcan` offers no `AsFd` for nix's `getsockopt`).
fn rcvbuf(fd: std::os::fd::RawFd) -> io::Result<usize> {
    let mut value: libc::c_int = 0;
    get_socket_option(fd, libc::SO_RCVBUF, &mut value)?;
    Ok(value.max(0) as usize)
}

/// Reads the `SOL_SOCKET` option `name` into `value`; returns how many bytes the kernel wrote.
fn get_socket_option<T: Copy>(
    fd: std::os::fd::RawFd,
    name: libc::c_int,
    value: &mut T,
) -> io::Result<usize> {
    let mut len = std::mem::size_of::<T>() as libc::socklen_t;
    // SAFETY: `value` is valid for writing `len` bytes (its size) and `len` for writing; the
    // kernel writes at most `len` bytes. `T: Copy` types here are plain integers and arrays.
    let rc = unsafe {
        libc::getsockopt(
            fd,
            libc::SOL_SOCKET,
            name,
            (value as *mut T).cast(),
            &mut len,
        )
    };
    if rc != 0 {
        return Err(io::Error::last_os_error());
    }
    Ok(len as usize)
}

fn id_word(id: CanId) -> u32 {
    if id.extended {
        id.id | libc::CAN_EFF_FLAG
    } else {
        id.id
    }
}

fn id_from_word(word: u32) -> CanId {
    if word & libc::CAN_EFF_FLAG != 0 {
        CanId::extended(word & libc::CAN_EFF_MASK)
    } else {
        CanId::standard(word & libc::CAN_SFF_MASK)
    }
}

fn to_raw_classic(frame: &Frame) -> libc::can_frame {
    let mut raw = can_frame_default();
    raw.can_id = id_word(frame.id());
    if frame.is_remote() {
        raw.can_id |= libc::CAN_RTR_FLAG;
    }
    raw.can_dlc = frame.len() as u8;
    raw.data[..frame.data().len()].copy_from_slice(frame.data());
    raw
}

fn to_raw_fd(frame: &Frame) -> libc::canfd_frame {
    let mut raw = canfd_frame_default();
    raw.can_id = id_word(frame.id());
    raw.len = frame.len() as u8;
    let mut flags = libc::CANFD_FDF as u8;
    if let FrameKind::Fd { brs, esi } = frame.kind() {
        if brs {
            flags |= libc::CANFD_BRS as u8;
        }
        if esi {
            flags |= libc::CANFD_ESI as u8;
        }
    }
    raw.flags = flags;
    raw.data[..frame.data().len()].copy_from_slice(frame.data());
    raw
}

fn from_raw_classic(raw: &libc::can_frame) -> Frame {
    let id = id_from_word(raw.can_id);
    let len = raw.can_dlc.min(8);
    let frame = if raw.can_id & libc::CAN_RTR_FLAG != 0 {
        Frame::remote(id, len)
    } else {
        Frame::classic(id, &raw.data[..len as usize])
    };
    frame.expect("length clamped to 8")
}

fn from_raw_fd(raw: &libc::canfd_frame) -> Frame {
    let id = id_from_word(raw.can_id);
    let brs = raw.flags & libc::CANFD_BRS as u8 != 0;
    let esi = raw.flags & libc::CANFD_ESI as u8 != 0;
    // The crate normalises `len` to a valid FD length (rounding up, zero padding).
    let len = (raw.len as usize).min(64);
    Frame::fd_with_flags(id, &raw.data[..len], brs, esi)
        .or_else(|_| Frame::fd_with_flags(id, &raw.data[..len.min(8)], brs, esi))
        .expect("8 bytes is always a valid FD length")
}

/// The supervisor: reads while the link is up, reopens while it is down, until both halves are
/// dropped.
async fn supervise(shared: Arc<Shared>, queue: mpsc::Sender<TimestampedFrame>) {
    let retry = shared.cfg.retry_interval;
    loop {
        // Whether to try reopening at once: only after an up phase of at least `retry`, so that
        // an interface that fails right after every open is retried once per `retry`, not in a
        // busy loop. (Down and up again between two health checks leaves a stale ENETDOWN on
        // the socket: reopening at once then loses nothing.)
        let mut reopen_now = false;
        if let Some(sock) = shared.current() {
            let up_since = std::time::Instant::now();
            let why = read_until_lost(&shared, &sock, &queue).await;
            drop(sock);
            shared.close_socket();
            match why {
                Stop::Shutdown => return,
                Stop::LinkLost(err) => {
                    tracing::warn!(interface = %shared.cfg.interface, "CAN link lost: {err}; retrying every {retry:?}");
                    shared.stats.set_link(LinkState::Down);
                }
            }
            reopen_now = up_since.elapsed() >= retry;
        }
        // Down: retry every `retry` until the interface is back.
        loop {
            if !reopen_now {
                tokio::select! {
                    _ = tokio::time::sleep(retry) => {}
                    _ = shared.shutdown.notified() => return,
                }
            }
            reopen_now = false;
            if shared.stopped.load(Ordering::Acquire) {
                return;
            }
            shared.stats.reopen_attempt();
            match shared.try_open() {
                Ok(()) => {
                    shared.stats.reconnect();
                    tracing::info!(interface = %shared.cfg.interface, "CAN link back up");
                    break;
                }
                Err(err) => {
                    tracing::debug!(interface = %shared.cfg.interface, "reopen failed: {err}")
                }
            }
        }
    }
}

enum Stop {
    Shutdown,
    LinkLost(BusError),
}

async fn read_until_lost(
    shared: &Shared,
    sock: &Sock,
    queue: &mpsc::Sender<TimestampedFrame>,
) -> Stop {
    let mut health = tokio::time::interval(shared.cfg.retry_interval);
    health.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Delay);
    health.tick().await; // the first tick is immediate
    loop {
        if shared.stopped.load(Ordering::Acquire) {
            return Stop::Shutdown;
        }
        tokio::select! {
            read = sock.read() => match read {
                Ok(Received::Data(frame, wall)) => {
                    let t = wall.map_or_else(MonoTime::now, MonoTime::from_wall_clock);
                    if shared.stats.link() == LinkState::BusOff {
                        shared.stats.set_link(LinkState::Up);
                    }
                    match queue.try_send(TimestampedFrame { t, frame }) {
                        Ok(()) => shared.stats.received(),
                        Err(mpsc::error::TrySendError::Full(_)) => shared.stats.rx_dropped(),
                        // The receiving half is gone; frames are read and discarded so that the
                        // socket keeps being supervised for the sending half.
                        Err(mpsc::error::TrySendError::Closed(_)) => {}
                    }
                }
                Ok(Received::Error(bits)) => on_error_frame(shared, bits),
                Err(err) => {
                    let err = BusError::from_io(err);
                    // A socket stays bound through down-and-up: the ENETDOWN of a blip shorter
                    // than a health check is reported once, by this read, while frames queued
                    // since are still there. Keep reading them.
                    if matches!(err, BusError::InterfaceDown)
                        && check_interface(&shared.cfg.interface).is_ok()
                    {
                        continue;
                    }
                    // Otherwise this socket is done: ENETDOWN or ENODEV mean the link is lost;
                    // anything else is unexpected, and a fresh socket is the safe way on.
                    return Stop::LinkLost(err);
                }
            },
            _ = shared.link_lost.notified() => {
                if let Err(lost) = check_interface(&shared.cfg.interface) {
                    return Stop::LinkLost(lost);
                }
            }
            _ = health.tick() => {
                if let Err(lost) = check_interface(&shared.cfg.interface) {
                    return Stop::LinkLost(lost);
                }
            }
            _ = shared.shutdown.notified() => return Stop::Shutdown,
        }
    }
}

fn on_error_frame(shared: &Shared, bits: u32) {
    shared.stats.error_frame();
    if bits & libc::CAN_ERR_BUSOFF != 0 {
        shared.stats.bus_off();
        shared.stats.set_link(LinkState::BusOff);
        tracing::warn!(interface = %shared.cfg.interface, "CAN controller bus-off");
    } else if bits & libc::CAN_ERR_RESTARTED != 0 && shared.stats.link() == LinkState::BusOff {
        shared.stats.set_link(LinkState::Up);
        tracing::info!(interface = %shared.cfg.interface, "CAN controller restarted");
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sid(id: u32) -> CanId {
        CanId::standard(id)
    }

    #[test]
    fn kernel_frame_conversion_round_trips() {
        let frames = [
            Frame::classic(sid(0x123), &[1, 2, 3]).unwrap(),
            Frame::classic(CanId::extended(0x1234_5678), &[0xFF; 8]).unwrap(),
            Frame::classic(CanId::extended(0x5), &[]).unwrap(),
            Frame::remote(sid(0x7FF), 6).unwrap(),
        ];
        for f in frames {
            assert_eq!(from_raw_classic(&to_raw_classic(&f)), f);
            // And through the crate's own type, as written to and read from the socket.
            let through = CanFrame::from(to_raw_classic(&f));
            let back: &libc::can_frame = through.as_ref();
            assert_eq!(from_raw_classic(back), f);
        }
        let fd = Frame::fd_with_flags(CanId::extended(0x18DA_00F1), &[7; 48], true, true).unwrap();
        assert_eq!(from_raw_fd(&to_raw_fd(&fd)), fd);
        let through = CanFdFrame::from(to_raw_fd(&fd));
        assert_eq!(from_raw_fd(through.as_ref()), fd);
    }

    #[test]
    fn kernel_flags_are_set() {
        let raw = to_raw_classic(&Frame::remote(CanId::extended(0x10), 2).unwrap());
        assert_eq!(raw.can_id, 0x10 | libc::CAN_EFF_FLAG | libc::CAN_RTR_FLAG);
        assert_eq!(raw.can_dlc, 2);
        let raw = to_raw_fd(&Frame::fd(sid(0x10), &[0; 12], true).unwrap());
        assert_eq!(raw.flags, (libc::CANFD_FDF | libc::CANFD_BRS) as u8);
        assert_eq!(raw.len, 12);
    }

    #[test]
    fn bus_off_and_restart_error_frames_drive_the_link_state() {
        let shared = Shared {
            cfg: SocketCanConfig::new("vcan-test"),
            stats: Stats::default(),
            socket: RwLock::new(None),
            info: Mutex::new(SocketCanInfo::default()),
            link_lost: Notify::new(),
            shutdown: Notify::new(),
            stopped: AtomicBool::new(false),
            closed_kernel_drops: AtomicU64::new(0),
        };
        on_error_frame(&shared, libc::CAN_ERR_CRTL);
        assert_eq!(shared.stats.link(), LinkState::Up);
        on_error_frame(&shared, libc::CAN_ERR_BUSOFF);
        assert_eq!(shared.stats.link(), LinkState::BusOff);
        on_error_frame(&shared, libc::CAN_ERR_RESTARTED);
        let c = shared.stats.snapshot();
        assert_eq!(c.link, LinkState::Up);
        assert_eq!((c.error_frames, c.bus_off_events), (3, 1));
    }

    #[test]
    fn opening_without_socketcan_says_so() {
        let rt = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
            .unwrap();
        let result = rt.block_on(async { SocketCanBus::open(SocketCanConfig::new("vcan0")) });
        match result {
            Err(BusError::Unsupported) => assert!(!socketcan_available()),
            Err(BusError::NoSuchInterface(name)) => assert_eq!(name, "vcan0"),
            Ok(_) => assert!(socketcan_available()),
            Err(other) => panic!("unexpected error {other}"),
        }
        assert!(matches!(
            SocketCanBus::open(SocketCanConfig::new("vcan0")),
            Err(BusError::NoRuntime)
        ));
    }
}
