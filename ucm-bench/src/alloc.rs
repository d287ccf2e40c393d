//! A counting global allocator. A binary that wants allocation counts declares
//! `#[global_allocator] static A: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;`
//! and passes [`count`] to [`crate::allocations`].
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

thread_local! {
    // Counted per thread: another thread (a test harness's) may allocate while a tick is
    // measured, which made a global count flaky under load. Const-initialised, no destructor:
    // touching it never allocates.
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn bump() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

/// Forwards to the system allocator and counts `alloc` and `realloc` calls.
pub struct Counting;

// SAFETY: every call is forwarded unchanged to `System`; the counter is thread-local.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: same contract as the caller's.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: same contract as the caller's.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Allocations counted so far on the calling thread (meaningful only when [`Counting`] is the
/// global allocator).
pub fn count() -> usize {
    ALLOCATIONS.with(Cell::get)
}
