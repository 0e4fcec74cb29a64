//! The hot path allocates nothing: decoding and encoding through the compiled plans and the
//! resolved binding, measured with a counting global allocator (per thread).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use hillsim::codec::{builtin_database, Binding, BindingSpec, EncodeMode};
use hillsim::ports::Port;

struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

// SAFETY: every call is forwarded unchanged to the system allocator; counting touches only a
// const-initialised thread-local `Cell`, which never allocates.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.with(|a| a.set(a.get() + 1));
        // SAFETY: forwarded unchanged to the system allocator; our caller upholds
        // `GlobalAlloc`'s contract for these arguments.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged to the system allocator; our caller upholds
        // `GlobalAlloc`'s contract for these arguments.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

#[test]
fn decode_encode_and_binding_do_not_allocate() {
    let db = builtin_database();
    let binding = Binding::resolve(&db, &BindingSpec::builtin()).unwrap();
    let frame = [0x12u8, 0x3C, 0xF6, 0xD2, 0x04, 0x05, 0x00, 0x07];
    let values = [1.5f64; Port::COUNT];
    let mut out = [0u8; 64];
    let mut sum = 0.0;
    let before = allocations();
    for _ in 0..100 {
        for m in &db.messages {
            m.decode(&frame, |_, v| sum += v).unwrap();
            m.encode(&mut out, EncodeMode::Saturate, |i| Some(i as f64))
                .unwrap();
            // Strict mode allocates only to describe an error; these values are valid.
            m.encode(&mut out, EncodeMode::Strict, |_| Some(0.0))
                .unwrap();
            binding.decode_input(m.id, &frame, |_, v| sum += v).unwrap();
            // A malformed (short) frame is an error that allocates nothing either.
            assert!(m.decode(&frame[..2], |_, _| {}).is_err());
        }
        for o in binding.output_messages() {
            o.encode_array(&mut out, &values);
            o.encode(&mut out, &|p| p as usize as f64);
        }
    }
    let n = allocations() - before;
    assert!(sum.is_finite());
    assert_eq!(n, 0, "{n} allocations on the hot path");
}
