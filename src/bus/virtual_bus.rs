//! The in-process virtual CAN bus: for tests, `hillsim demo` and machines without SocketCAN.
//!
//! Any number of nodes share one bus. As on vcan with default socket options (loopback on,
//! receive-own-messages off), a frame one node sends reaches every *other* node, in the order
//! sent, stamped with the bus clock at the moment it was sent; the sender does not get it back.
//! Delivery is immediate (no arbitration and no bit time are modelled).
//!
//! Each node's receive queue is bounded (like a socket's receive buffer): when it is full a newly
//! arriving frame is dropped for that node and counted in its `rx_dropped`; the other nodes still
//! get it. Nothing blocks: `send` never waits.
//!
//! It is usable from tokio tasks (`recv().await`) and without any runtime (`send` and
//! `try_recv` are plain functions), so virtual-time stepping code can drive it deterministically
//! with a [`VirtualClock`](crate::time::VirtualClock). Link faults can be injected with
//! [`VirtualBus::set_link`], so that fault handling is testable without a kernel.
//!
//! It owns only the in-process delivery; it must not know SocketCAN or the codec.

use std::collections::VecDeque;

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, MutexGuard, PoisonError};

use tokio::sync::Notify;

use super::stats::Stats;
use super::{BusCounters, BusError, CanRx, CanTx, Duplex, Frame, LinkState, TimestampedFrame};
use crate::time::{Clock, MonoTime, RunClock};

/// Default receive queue length per node, in frames: about 0.8 s of a saturated 1 Mbit/s bus.
pub const DEFAULT_QUEUE_FRAMES: usize = 16_384;

/// A virtual bus. Cheap to clone; clones are the same bus.
#[derive(Clone, Debug)]
pub struct VirtualBus {
    inner: Arc<BusInner>,
}

#[derive(Debug)]
struct BusInner {
    clock: RunClock,
    queue_frames: usize,
    nodes: Mutex<Vec<Arc<NodeShared>>>,
    link: Mutex<LinkState>,
    closed: AtomicBool,
}

#[derive(Debug)]
struct NodeShared {
    name: String,
    queue: Mutex<VecDeque<TimestampedFrame>>,
    ready: Notify,
    stats: Stats,
}

fn lock<T>(m: &Mutex<T>) -> MutexGuard<'_, T> {
    // A panic elsewhere while holding one of these short locks leaves consistent data.
    m.lock().unwrap_or_else(PoisonError::into_inner)
}

impl Default for VirtualBus {
    fn default() -> Self {
        Self::new()
    }
}

impl VirtualBus {
    /// A bus on `CLOCK_MONOTONIC` with the default queue length.
    pub fn new() -> Self {
        Self::with_options(RunClock::Monotonic, DEFAULT_QUEUE_FRAMES)
    }

    /// A bus stamping frames from `clock`, each node queueing at most `queue_frames` frames.
    pub fn with_options(clock: RunClock, queue_frames: usize) -> Self {
        Self {
            inner: Arc::new(BusInner {
                clock,
                queue_frames: queue_frames.max(1),
                nodes: Mutex::new(Vec::new()),
                link: Mutex::new(LinkState::Up),
                closed: AtomicBool::new(false),
            }),
        }
    }

    /// Attaches a new node. It receives only frames sent after this call.
    pub fn node(&self, name: &str) -> VirtualNode {
        let shared = Arc::new(NodeShared {
            name: name.to_owned(),
            queue: Mutex::new(VecDeque::new()),
            ready: Notify::new(),
            stats: Stats::default(),
        });
        shared.stats.set_link(*lock(&self.inner.link));
        lock(&self.inner.nodes).push(shared.clone());
        Duplex::new(
            VirtualTx {
                bus: self.inner.clone(),
                node: shared.clone(),
            },
            VirtualRx {
                bus: self.inner.clone(),
                node: shared,
            },
        )
    }

    /// The bus clock's current time.
    pub fn now(&self) -> MonoTime {
        self.inner.clock.now()
    }

    /// Injects a link fault (or clears it with [`LinkState::Up`]): while `Down`, every send fails
    /// with [`BusError::InterfaceDown`]; while `BusOff`, with [`BusError::BusOff`]. Counted in
    /// the sender's counters, like a real interface.
    pub fn set_link(&self, state: LinkState) {
        let mut link = lock(&self.inner.link);
        *link = state;
        for node in lock(&self.inner.nodes).iter() {
            node.stats.set_link(state);
        }
    }

    /// Closes the bus: sends fail with [`BusError::Closed`]; receivers drain what is queued and
    /// then get `None`.
    pub fn close(&self) {
        self.inner.closed.store(true, Ordering::Release);
        for node in lock(&self.inner.nodes).iter() {
            node.ready.notify_one();
        }
    }

    /// Names of the attached nodes (those whose receiving half is alive).
    pub fn node_names(&self) -> Vec<String> {
        lock(&self.inner.nodes)
            .iter()
            .map(|n| n.name.clone())
            .collect()
    }
}

impl BusInner {
    fn deliver(&self, from: &Arc<NodeShared>, frame: &Frame) -> Result<MonoTime, BusError> {
        if self.closed.load(Ordering::Acquire) {
            return Err(BusError::Closed);
        }
        // The link lock is held through delivery so that a fault injected by `set_link` takes
        // effect for every send after it returns.
        let link = lock(&self.link);
        match *link {
            LinkState::Up => {}
            LinkState::Down => return Err(BusError::InterfaceDown),
            LinkState::BusOff => return Err(BusError::BusOff),
        }
        let t = self.clock.now();
        let stamped = TimestampedFrame { t, frame: *frame };
        for node in lock(&self.nodes).iter() {
            if Arc::ptr_eq(node, from) {
                continue;
            }
            let mut queue = lock(&node.queue);
            if queue.len() >= self.queue_frames {
                node.stats.rx_dropped();
                continue;
            }
            queue.push_back(stamped);
            drop(queue);
            node.stats.received();
            node.ready.notify_one();
        }
        drop(link);
        Ok(t)
    }
}

/// One node on a [`VirtualBus`]: both halves. Use it directly, or [`split`](super::Transport::split) it.
pub type VirtualNode = Duplex<VirtualTx, VirtualRx>;

impl VirtualNode {
    /// The node's name.
    pub fn name(&self) -> &str {
        &self.tx().node.name
    }
}

/// The sending half of a virtual node. Clones send as the same node.
#[derive(Clone, Debug)]
pub struct VirtualTx {
    bus: Arc<BusInner>,
    node: Arc<NodeShared>,
}

impl CanTx for VirtualTx {
    fn send(&self, frame: &Frame) -> Result<MonoTime, BusError> {
        let result = self.bus.deliver(&self.node, frame);
        match &result {
            Ok(_) => self.node.stats.sent(),
            Err(err) => self.node.stats.send_failed(err),
        }
        result
    }

    fn counters(&self) -> BusCounters {
        self.node.stats.snapshot()
    }
}

/// The receiving half of a virtual node. Dropping it detaches the node from the bus (its
/// sending half can still send).
#[derive(Debug)]
pub struct VirtualRx {
    bus: Arc<BusInner>,
    node: Arc<NodeShared>,
}

impl VirtualRx {
    /// Frames waiting in this node's queue.
    pub fn pending(&self) -> usize {
        lock(&self.node.queue).len()
    }
}

impl CanRx for VirtualRx {
    fn try_recv(&mut self) -> Option<TimestampedFrame> {
        lock(&self.node.queue).pop_front()
    }

    async fn recv(&mut self) -> Option<TimestampedFrame> {
        loop {
            if let Some(frame) = self.try_recv() {
                return Some(frame);
            }
            if self.bus.closed.load(Ordering::Acquire) {
                return None;
            }
            // `notify_one` stores a permit when nobody waits, so a frame queued between the
            // check above and this await still wakes us.
            self.node.ready.notified().await;
        }
    }

    fn counters(&self) -> BusCounters {
        self.node.stats.snapshot()
    }
}

impl Drop for VirtualRx {
    fn drop(&mut self) {
        lock(&self.bus.nodes).retain(|n| !Arc::ptr_eq(n, &self.node));
    }
}

#[cfg(test)]
mod tests {
    use std::time::Duration;

    use super::*;
    use crate::bus::Transport;
    use crate::codec::CanId;
    use crate::time::{RunClock, VirtualClock};

    fn frame(id: u32, byte: u8) -> Frame {
        Frame::classic(CanId::standard(id), &[byte]).unwrap()
    }

    #[test]
    fn every_other_node_sees_a_frame_but_not_the_sender() {
        let bus = VirtualBus::new();
        let mut a = bus.node("a");
        let mut b = bus.node("b");
        let mut c = bus.node("c");
        a.send(&frame(0x100, 1)).unwrap();
        assert_eq!(b.try_recv().unwrap().frame, frame(0x100, 1));
        assert_eq!(c.try_recv().unwrap().frame, frame(0x100, 1));
        assert!(a.try_recv().is_none(), "sender got its own frame");
        assert!(b.try_recv().is_none());
        let ca = CanTx::counters(&a);
        assert_eq!((ca.sent, ca.received), (1, 0));
        let cb = CanRx::counters(&b);
        assert_eq!((cb.sent, cb.received), (0, 1));
    }

    #[test]
    fn order_and_timestamps_follow_the_virtual_clock() {
        let clock = VirtualClock::new();
        let bus = VirtualBus::with_options(RunClock::Virtual(clock.clone()), 64);
        let a = bus.node("a");
        let mut b = bus.node("b");
        for i in 0..10u8 {
            clock.advance(Duration::from_millis(1));
            let t = a.send(&frame(0x10 + u32::from(i), i)).unwrap();
            assert_eq!(t, MonoTime::from_nanos((i as u64 + 1) * 1_000_000));
        }
        for i in 0..10u8 {
            let got = b.try_recv().unwrap();
            assert_eq!(got.frame, frame(0x10 + u32::from(i), i));
            assert_eq!(got.t, MonoTime::from_nanos((i as u64 + 1) * 1_000_000));
        }
    }

    #[test]
    fn a_full_queue_drops_new_frames_for_that_node_only_and_counts_them() {
        let bus = VirtualBus::with_options(RunClock::Monotonic, 4);
        let a = bus.node("a");
        let mut slow = bus.node("slow");
        let mut fast = bus.node("fast");
        for i in 0..10u8 {
            a.send(&frame(0x1, i)).unwrap();
            assert_eq!(fast.try_recv().unwrap().frame.data(), &[i]);
        }
        let kept: Vec<u8> = std::iter::from_fn(|| slow.try_recv())
            .map(|f| f.frame.data()[0])
            .collect();
        assert_eq!(kept, vec![0, 1, 2, 3], "oldest frames are kept");
        let c = CanRx::counters(&slow);
        assert_eq!((c.received, c.rx_dropped), (4, 6));
        assert_eq!(CanRx::counters(&fast).rx_dropped, 0);
        assert_eq!(CanTx::counters(&a).sent, 10);
    }

    #[test]
    fn injected_faults_fail_sends_and_are_counted_then_clear() {
        let bus = VirtualBus::new();
        let a = bus.node("a");
        let mut b = bus.node("b");
        bus.set_link(LinkState::Down);
        assert!(matches!(a.send(&frame(1, 0)), Err(BusError::InterfaceDown)));
        assert_eq!(CanRx::counters(&b).link, LinkState::Down);
        bus.set_link(LinkState::BusOff);
        assert!(matches!(a.send(&frame(1, 0)), Err(BusError::BusOff)));
        bus.set_link(LinkState::Up);
        a.send(&frame(1, 7)).unwrap();
        assert_eq!(b.try_recv().unwrap().frame.data(), &[7]);
        assert!(b.try_recv().is_none(), "a failed send was delivered");
        let c = CanTx::counters(&a);
        assert_eq!(
            (
                c.sent,
                c.send_failed,
                c.send_failed_down,
                c.send_failed_bus_off
            ),
            (1, 2, 1, 1)
        );
        assert_eq!(c.link, LinkState::Up);
    }

    #[test]
    fn a_dropped_receiver_leaves_the_bus() {
        let bus = VirtualBus::new();
        let a = bus.node("a");
        let (b_tx, b_rx) = bus.node("b").split();
        assert_eq!(bus.node_names(), vec!["a", "b"]);
        drop(b_rx);
        assert_eq!(bus.node_names(), vec!["a"]);
        b_tx.send(&frame(2, 0)).unwrap();
        drop(a);
    }

    #[test]
    fn close_fails_sends_and_ends_receivers_after_draining() {
        let bus = VirtualBus::new();
        let a = bus.node("a");
        let mut b = bus.node("b");
        a.send(&frame(3, 1)).unwrap();
        bus.close();
        assert!(matches!(a.send(&frame(3, 2)), Err(BusError::Closed)));
        let rt = tokio::runtime::Builder::new_current_thread()
            .build()
            .unwrap();
        rt.block_on(async {
            assert_eq!(b.recv().await.unwrap().frame.data(), &[1]);
            assert!(b.recv().await.is_none());
        });
    }

    #[tokio::test(flavor = "multi_thread", worker_threads = 2)]
    async fn tasks_exchange_frames_in_both_directions() {
        let bus = VirtualBus::new();
        let (plant_tx, mut plant_rx) = bus.node("plant").split();
        let (ecu_tx, mut ecu_rx) = bus.node("ecu").split();
        // The ECU echoes every frame back with the id + 1.
        let ecu = tokio::spawn(async move {
            for _ in 0..1000 {
                let got = ecu_rx.recv().await.unwrap();
                let id = CanId::standard(got.frame.id().id + 1);
                ecu_tx
                    .send(&Frame::classic(id, got.frame.data()).unwrap())
                    .unwrap();
            }
        });
        for i in 0..1000u32 {
            let sent_at = plant_tx.send(&frame(0x200, (i % 256) as u8)).unwrap();
            let reply = tokio::time::timeout(Duration::from_secs(5), plant_rx.recv())
                .await
                .expect("no reply within 5 s")
                .unwrap();
            assert_eq!(reply.frame.id().id, 0x201);
            assert_eq!(reply.frame.data(), &[(i % 256) as u8]);
            assert!(reply.t >= sent_at);
        }
        ecu.await.unwrap();
        assert_eq!(plant_tx.counters().sent, 1000);
        assert_eq!(plant_rx.counters().received, 1000);
    }
}
