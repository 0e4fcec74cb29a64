//! The transport traits used the way the real-time loop will: generic code over any
//! `Transport`, its halves moved into spawned tokio tasks (so their futures must be `Send`),
//! run here over the virtual bus. The SocketCAN transport is type-checked with the same code
//! (it runs over vcan0 in tests/bus_socketcan.rs).

use std::time::Duration;

use hillsim::bus::{CanRx, CanTx, Frame, LinkState, SocketCanBus, Transport, VirtualBus};
use hillsim::codec::CanId;

/// Echoes every received frame back with its id + 1 until `n` frames were echoed; returns how
/// many sends failed.
async fn spawn_echo<T: Transport>(transport: T, n: usize) -> tokio::task::JoinHandle<u64> {
    let (tx, mut rx) = transport.split();
    tokio::spawn(async move {
        let mut failed = 0;
        for _ in 0..n {
            let Some(got) = rx.recv().await else { break };
            let id = CanId::standard(got.frame.id().id + 1);
            if tx
                .send(&Frame::classic(id, got.frame.data()).unwrap())
                .is_err()
            {
                failed += 1;
            }
        }
        failed
    })
}

#[allow(dead_code)]
fn socketcan_is_a_transport_too(bus: SocketCanBus) -> impl std::future::Future {
    spawn_echo(bus, 1)
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn generic_echo_over_the_virtual_bus_with_a_fault_in_the_middle() {
    let bus = VirtualBus::new();
    let mut tester = bus.node("tester");
    let echo = spawn_echo(bus.node("echo"), 20).await;
    let id = CanId::standard(0x10);
    for i in 0..20u8 {
        if i == 10 {
            // The echo node's reply fails while the link is down; it counts and carries on.
            bus.set_link(LinkState::Down);
            tester.send(&Frame::classic(id, &[i]).unwrap()).unwrap_err();
            bus.set_link(LinkState::Up);
        }
        tester.send(&Frame::classic(id, &[i]).unwrap()).unwrap();
        let reply = tokio::time::timeout(Duration::from_secs(5), tester.recv())
            .await
            .expect("echo did not answer")
            .unwrap();
        assert_eq!((reply.frame.id().id, reply.frame.data()), (0x11, &[i][..]));
    }
    assert_eq!(echo.await.unwrap(), 0);
    let c = CanTx::counters(&tester);
    assert_eq!((c.sent, c.send_failed_down, c.received), (20, 1, 20));
}
