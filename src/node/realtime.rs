//! The plant node in real time: the physics thread of `crate::rt` ticking the plant, and the
//! tokio side around it receiving, supervising, transmitting and logging frames on any
//! [`Transport`] (SocketCAN on a bench, the in-process bus for the demo).
//!
//! Owns the wiring of a real-time run: the receive task (frames in, [`RxSupervisor`], the
//! input mailbox), the transmit schedule (output mailbox, codec, frames out, each message on
//! its own absolute `GenMsgCycleTime` schedule), the candump log, the hand-over of published
//! snapshots to a recorder, and the stop. The physics thread never waits for any of these:
//! inputs and outputs cross in latest-value mailboxes. It must not hold physics or codec logic.

use std::future::Future;

use crate::time::MonoTime;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc, Mutex};
use std::time::Duration;

use tokio::sync::watch;

use crate::bus::{BusCounters, CanRx, CanTx, Frame, Transport};
use crate::rt::{
    mailbox, LoopConfig, LoopReport, PeriodicMessage, Physics, RealTimeLoop, Snapshot, TxReport,
    TxScheduler,
};

use super::bench::Bench;
use super::candump::LogHandle;
use super::core::{OutputSnapshot, PlantCore};
use super::inputs::{LatestInputs, RxCounts, RxOutcome, RxSupervisor};
use super::lockstep::{NoFaults, PlantFrameFilter};
use super::outputs::port_values;
use super::timeouts::InputTimeouts;

/// How a real-time run ticks.
#[derive(Debug, Clone)]
pub struct NodeConfig {
    /// Plant step and tick period.
    pub dt: Duration,
    /// SCHED_FIFO priority for the physics thread (`--rt-priority`).
    pub rt_priority: Option<i32>,
    /// How long before each deadline the physics thread stops sleeping and spins
    /// (`--spin-us`; `crate::rt::LoopConfig::spin`).
    pub spin: Duration,
}

impl NodeConfig {
    /// Ticks of `dt`, normal priority, the loop's default spin.
    pub fn with_dt(dt: Duration) -> Self {
        NodeConfig {
            dt,
            rt_priority: None,
            spin: LoopConfig::default().spin,
        }
    }
}

/// What a finished real-time run reports.
#[derive(Debug)]
pub struct NodeOutcome {
    /// The physics thread's account: ticks, late ticks, lateness, input-apply latency.
    pub loop_report: LoopReport,
    /// The transmit schedule's account: sent, failed, period error per message.
    pub tx: TxReport,
    /// The receive side's counters.
    pub rx: RxCounts,
    /// The transport's counters at the end.
    pub bus: BusCounters,
    /// The `--rt-priority` outcome, as words, when it was refused.
    pub rt_refused: Option<String>,
    /// The last snapshot published.
    pub last: OutputSnapshot,
}

/// The plant as the physics thread steps it (the bench's commands and timeouts included).
struct HilPhysics {
    core: PlantCore,
}

impl Physics for HilPhysics {
    type Input = LatestInputs;
    type Output = OutputSnapshot;

    fn step(&mut self, input: &LatestInputs, dt: f64) {
        // Frames carry CLOCK_MONOTONIC receive times (`crate::time`): the timeouts are
        // judged on the same clock.
        self.core.tick(input, MonoTime::now(), dt);
    }

    fn output(&self) -> OutputSnapshot {
        self.core.snapshot()
    }
}

/// Runs the plant node on `transport` until `stop` completes. Every published snapshot that is
/// new at a transmission goes to `snapshots` (for a trace or a person watching); every frame
/// received and sent goes to `log`.
pub async fn run_node<T: Transport>(
    bench: &Bench,
    transport: T,
    cfg: NodeConfig,
    log: Option<LogHandle>,
    snapshots: Option<mpsc::Sender<OutputSnapshot>>,
    stop: impl Future<Output = ()>,
) -> Result<NodeOutcome, String> {
    run_node_filtered(
        bench,
        transport,
        cfg,
        log,
        snapshots,
        Arc::new(Mutex::new(NoFaults)),
        stop,
    )
    .await
}

/// [`run_node`] with the plant's received and sent frames passed through `filter` (fault
/// injection). The filter is shared by the receive task and the transmit schedule only; the
/// physics thread never touches it.
pub async fn run_node_filtered<T: Transport, F: PlantFrameFilter + Send + 'static>(
    bench: &Bench,
    transport: T,
    cfg: NodeConfig,
    log: Option<LogHandle>,
    snapshots: Option<mpsc::Sender<OutputSnapshot>>,
    filter: Arc<Mutex<F>>,
    stop: impl Future<Output = ()>,
) -> Result<NodeOutcome, String> {
    let (tx, mut rx) = transport.split();
    let start = MonoTime::now();
    let timeouts = InputTimeouts::new(&bench.db, &bench.binding, bench.timeout_cycles, start);
    let core =
        PlantCore::new(bench.vehicle.clone(), timeouts, bench.policy).map_err(|e| e.to_string())?;
    let physics = HilPhysics { core };
    let last = Arc::new(std::sync::Mutex::new(physics.output()));
    let (mut input_w, input_r) = mailbox(LatestInputs::default());
    let (output_w, mut output_r) = mailbox(Snapshot::initial(&physics));
    let loop_cfg = LoopConfig {
        rt_priority: cfg.rt_priority,
        ..LoopConfig::with_dt(cfg.dt)
    };
    let stop_flag = Arc::new(std::sync::atomic::AtomicBool::new(false));
    let running = RealTimeLoop::spawn(loop_cfg, physics, input_r, output_w, Arc::clone(&stop_flag))
        .map_err(|e| format!("cannot start the physics thread: {e}"))?;
    let rt_refused = match running.rt_outcome() {
        Some(Err(e)) => Some(e.to_string()),
        _ => None,
    };

    let (stop_tx, stop_rx) = watch::channel(false);
    let stopped = |mut r: watch::Receiver<bool>| async move {
        let _ = r.wait_for(|v| *v).await;
    };
    let dropped = Arc::new(AtomicU64::new(0));

    // Receive: supervise every frame, publish the latest accepted inputs.
    let mut sup = RxSupervisor::new(&bench.db, &bench.binding);
    let rx_log = log.clone();
    let rx_dropped = Arc::clone(&dropped);
    let rx_stop = stopped(stop_rx.clone());
    let rx_filter = Arc::clone(&filter);
    let rx_task = tokio::spawn(async move {
        tokio::pin!(rx_stop);
        let mut handed = Vec::new();
        // Frames a filter holds back (a delay fault) are released on this 1 ms tick.
        let mut release = tokio::time::interval(Duration::from_millis(1));
        release.set_missed_tick_behavior(tokio::time::MissedTickBehavior::Skip);
        loop {
            handed.clear();
            tokio::select! {
                biased;
                _ = &mut rx_stop => break,
                f = rx.recv() => {
                    let Some(f) = f else { break };
                    if let Some(l) = &rx_log {
                        l.frame(f.t, &f.frame);
                    }
                    if let Ok(mut flt) = rx_filter.lock() {
                        flt.on_receive(MonoTime::now(), f, &mut handed);
                    }
                }
                _ = release.tick() => {
                    if let Ok(mut flt) = rx_filter.lock() {
                        flt.release(MonoTime::now(), &mut handed);
                    }
                }
            }
            for f in &handed {
                if sup.on_frame(f) == RxOutcome::Accepted {
                    input_w.publish_at(*sup.latest(), MonoTime::from_nanos(f.t.as_nanos()));
                }
            }
            if !handed.is_empty() {
                rx_dropped.store(sup.counts().wrong_length, Ordering::Relaxed);
            }
        }
        sup.counts()
    });

    // Transmit: each message on its own schedule, from the latest snapshot.
    let messages = bench.tx_messages();
    let periodic: Vec<PeriodicMessage> = messages
        .iter()
        .enumerate()
        .map(|(i, m)| PeriodicMessage {
            name: m.bound.message().name.clone(),
            period: Duration::from_nanos(m.period_ns),
            // Messages of one period are spread 200 us apart rather than sent in a burst.
            offset: Duration::from_micros(200 * i as u64),
        })
        .collect();
    let scheduler = TxScheduler::new(periodic).map_err(|e| e.to_string())?;
    let mut last_steps = u64::MAX;
    let last_tx = Arc::clone(&last);
    let tx_for_send = tx.clone();
    let send = move |i: usize, _ideal: MonoTime| -> bool {
        let polled = output_r.poll().latest.value;
        let mut snap = polled.output;
        snap.tick_overruns = polled.late_ticks;
        snap.frames_dropped = dropped.load(Ordering::Relaxed);
        if polled.steps != last_steps {
            last_steps = polled.steps;
            if let Some(s) = &snapshots {
                let _ = s.send(snap);
            }
        }
        if let Ok(mut l) = last_tx.lock() {
            *l = snap;
        }
        let values = port_values(&snap);
        let mut data = [0u8; 64];
        let m = &messages[i].bound;
        let len = m.encode_array(&mut data, &values);
        let Some(frame) = Frame::new(m.message().id, &data[..len], m.message().is_fd).ok() else {
            return false;
        };
        match tx_for_send.send(&frame) {
            Ok(t) => {
                if let Some(l) = &log {
                    l.frame(t, &frame);
                }
                true
            }
            Err(_) => false,
        }
    };
    // The transmit schedule runs on a thread of its own (with its own small runtime), one
    // priority below the physics thread when `--rt-priority` is given: a flood of received
    // frames keeps the receive task busy, and must not delay the plant's own messages.
    let tx_stop = stopped(stop_rx.clone());
    let tx_priority = cfg.rt_priority.map(|p| (p - 1).max(1));
    let (tx_done, tx_task) = tokio::sync::oneshot::channel();
    let tx_thread = std::thread::Builder::new()
        .name("hillsim-tx".into())
        .spawn(move || {
            if let Some(p) = tx_priority {
                if let Err(e) = crate::rt::request_realtime(p) {
                    tracing::warn!("transmit thread stays at normal priority: {e}");
                }
            }
            let report = match tokio::runtime::Builder::new_current_thread()
                .enable_all()
                .build()
            {
                Ok(rt) => rt.block_on(scheduler.run(MonoTime::now(), tx_stop, send)),
                Err(e) => Err(e),
            };
            let _ = tx_done.send(report);
        })
        .map_err(|e| format!("cannot start the transmit thread: {e}"))?;

    stop.await;
    let _ = stop_tx.send(true);
    let tx_report = tx_task
        .await
        .map_err(|_| "the transmit thread ended without a report".to_string())?
        .map_err(|e| e.to_string())?;
    let _ = tx_thread.join();
    let rx_counts = rx_task.await.map_err(|e| e.to_string())?;
    let loop_report = tokio::task::spawn_blocking(move || running.stop_and_join())
        .await
        .map_err(|e| e.to_string())?;
    let last = *last
        .lock()
        .map_err(|_| "transmit task panicked".to_string())?;
    Ok(NodeOutcome {
        loop_report,
        tx: tx_report,
        rx: rx_counts,
        bus: tx.counters(),
        rt_refused,
        last,
    })
}
