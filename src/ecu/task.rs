//! An ECU as a tokio task on a real-time transport: it takes every frame it receives and is
//! polled every millisecond to send what is due.
//!
//! Owns the ECU's I/O loop. It must not hold ECU logic (that is the [`Ecu`] itself).

use std::future::Future;

use crate::time::MonoTime;
use std::time::Duration;

use tokio::time::MissedTickBehavior;

use crate::bus::{CanRx, CanTx, Transport};

use super::EcuNode;

/// Runs `ecu` on `transport` until `stop` completes.
pub async fn run_ecu<E: EcuNode + Send, T: Transport>(
    mut ecu: E,
    transport: T,
    stop: impl Future<Output = ()>,
) -> E {
    let (tx, mut rx) = transport.split();
    let mut poll = tokio::time::interval(Duration::from_millis(1));
    poll.set_missed_tick_behavior(MissedTickBehavior::Skip);
    tokio::pin!(stop);
    loop {
        tokio::select! {
            biased;
            _ = &mut stop => break,
            f = rx.recv() => match f {
                Some(f) => ecu.on_frame(&f),
                None => break,
            },
            _ = poll.tick() => {
                ecu.poll(MonoTime::now(), &mut |frame| {
                    let _ = tx.send(&frame);
                });
            }
        }
    }
    ecu
}
