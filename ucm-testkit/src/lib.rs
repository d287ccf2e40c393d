//! Test support shared by the workspace: **one** counting global allocator.
//!
//! Every allocation test (and the `ucm bench` allocation count) installs it with
//!
//! ```ignore
//! #[global_allocator]
//! static ALLOC: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;
//! ```
//!
//! and measures with [`measure`]. Counting is switched on by a thread-local flag, only on the
//! thread that called [`measure`], and the count is thread-local too: allocations of other
//! threads of the process (the test harness, other tests running in parallel, a logger) never
//! land in the measured window. A process-wide counter did, and made the 7-DOF allocation test
//! fail intermittently on a loaded machine.
//!
//! Thread-locals with `const` initialisers and no destructor live in the thread's static TLS
//! block, so reading them from inside the allocator does not allocate.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    /// Counting is on for this thread only.
    static MEASURING: Cell<bool> = const { Cell::new(false) };
    /// Allocation calls (`alloc`, `alloc_zeroed`, `realloc`) counted on this thread.
    static CALLS: Cell<usize> = const { Cell::new(0) };
    /// Bytes requested by those calls.
    static BYTES: Cell<usize> = const { Cell::new(0) };
}

/// A global allocator that forwards to [`System`] and counts, on the measuring thread only.
pub struct CountingAlloc;

fn record(bytes: usize) {
    // `try_with`: during thread teardown the thread-locals may be gone; count nothing then.
    if MEASURING.try_with(Cell::get).unwrap_or(false) {
        let _ = CALLS.try_with(|c| c.set(c.get() + 1));
        let _ = BYTES.try_with(|b| b.set(b.get() + bytes));
    }
}

// SAFETY: every call is forwarded unchanged to `System`; the bookkeeping touches only
// thread-local `Cell`s and never allocates.
unsafe impl GlobalAlloc for CountingAlloc {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        record(layout.size());
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        record(new_size);
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// What [`measure`] counted.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Allocations {
    /// Allocation calls (`alloc`, `alloc_zeroed`, `realloc`).
    pub calls: usize,
    /// Bytes requested by them.
    pub bytes: usize,
}

/// Runs `f` on this thread with counting on and returns its result and the allocations it
/// made on this thread. Nested calls count into the outer window too. Meaningful only when
/// [`CountingAlloc`] is the global allocator (see [`is_installed`]).
pub fn measure<R>(f: impl FnOnce() -> R) -> (R, Allocations) {
    let outer = MEASURING.with(Cell::get);
    let (c0, b0) = (CALLS.with(Cell::get), BYTES.with(Cell::get));
    MEASURING.with(|m| m.set(true));
    let r = f();
    MEASURING.with(|m| m.set(outer));
    let counted = Allocations {
        calls: CALLS.with(Cell::get) - c0,
        bytes: BYTES.with(Cell::get) - b0,
    };
    (r, counted)
}

/// `true` if [`CountingAlloc`] is the global allocator of this process (one probe allocation
/// is counted).
pub fn is_installed() -> bool {
    let (_, a) = measure(|| std::hint::black_box(Box::new(0u64)));
    a.calls > 0
}
