//! The counter counts the measuring thread only, and it counts.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

#[global_allocator]
static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

#[test]
fn counts_this_thread_and_ignores_the_others() {
    assert!(ucm_testkit::is_installed());
    // Another thread allocates all the time while this one measures a window without
    // allocations: nothing is counted.
    let stop = Arc::new(AtomicBool::new(false));
    let noisy = {
        let stop = Arc::clone(&stop);
        std::thread::spawn(move || {
            let mut n = 0usize;
            while !stop.load(Ordering::Relaxed) {
                n += std::hint::black_box(vec![1u8; 64]).len();
            }
            n
        })
    };
    let mut sink = 0u64;
    let ((), quiet) = ucm_testkit::measure(|| {
        for i in 0..2_000_000u64 {
            sink = sink.wrapping_add(std::hint::black_box(i));
        }
    });
    stop.store(true, Ordering::Relaxed);
    assert!(noisy.join().unwrap() > 0);
    assert_eq!(quiet, ucm_testkit::Allocations::default());
    // Two allocations of 16 and 32 bytes on this thread are counted exactly.
    let (_, two) = ucm_testkit::measure(|| {
        std::hint::black_box((vec![0u8; 16], vec![0u8; 32]));
    });
    assert_eq!(two.calls, 2);
    assert_eq!(two.bytes, 48);
    std::hint::black_box(sink);
}
