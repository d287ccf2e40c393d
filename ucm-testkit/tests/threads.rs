//! The counter counts the measuring thread only, and it counts.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

#[global_allocator]
static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

#[test]
fn counts_this_thread_and_ignores_the_others() {
    assert!(ucm_testkit::is_installed());
    // Another thread allocates all the time; this one measures a window without allocations
    // that lasts until the other thread has made at least 1 000 allocations inside it
    // (so the test does not depend on how the threads are scheduled): nothing is counted.
    let stop = Arc::new(AtomicBool::new(false));
    let progress = Arc::new(AtomicUsize::new(0));
    let noisy = {
        let (stop, progress) = (Arc::clone(&stop), Arc::clone(&progress));
        std::thread::spawn(move || {
            while !stop.load(Ordering::Relaxed) {
                std::hint::black_box(vec![1u8; 64]);
                progress.fetch_add(1, Ordering::Relaxed);
            }
        })
    };
    let ((), quiet) = ucm_testkit::measure(|| {
        let start = progress.load(Ordering::Relaxed);
        while progress.load(Ordering::Relaxed) < start + 1_000 {
            std::hint::spin_loop();
        }
    });
    stop.store(true, Ordering::Relaxed);
    noisy.join().unwrap();
    assert_eq!(quiet, ucm_testkit::Allocations::default());
    // Two allocations of 16 and 32 bytes on this thread are counted exactly.
    let (_, two) = ucm_testkit::measure(|| {
        std::hint::black_box((vec![0u8; 16], vec![0u8; 32]));
    });
    assert_eq!(two.calls, 2);
    assert_eq!(two.bytes, 48);
}
