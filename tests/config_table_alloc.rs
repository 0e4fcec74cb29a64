//! `Table::eval` runs every simulation step, so it must not allocate: this test binary counts
//! the allocations made on the test's own thread while it evaluates a table many times.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hillsim::config::Table;

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; the counter is a
// const-initialised thread-local `Cell`, which itself never allocates.
unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator; our caller upholds
        // `GlobalAlloc`'s contract for these arguments.
        unsafe { System.alloc(layout) }
    }

    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator; our caller upholds
        // `GlobalAlloc`'s contract for these arguments.
        unsafe { System.dealloc(ptr, layout) }
    }

    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator; our caller upholds
        // `GlobalAlloc`'s contract for these arguments.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn eval_does_not_allocate() {
    let points: Vec<(f64, f64)> = (0..100).map(|i| (i as f64 * 0.1, (i % 7) as f64)).collect();
    let table = Table::new(points).unwrap();

    // The counter must see an allocation, or a zero below would prove nothing.
    let before = allocations();
    let probe = vec![1u8; 64];
    assert!(
        allocations() > before,
        "the counting allocator is not in use"
    );
    drop(probe);

    let before = allocations();
    let mut sum = 0.0;
    for step in 0..200_000 {
        sum += table.eval(step as f64 * 1e-4 - 1.0);
    }
    let during = allocations() - before;
    assert!(sum.is_finite());
    assert_eq!(
        during, 0,
        "Table::eval allocated {during} times in 200,000 calls"
    );
}
