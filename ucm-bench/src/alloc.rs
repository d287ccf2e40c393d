//! The workspace's one counting global allocator ([`ucm_testkit::CountingAlloc`]), which
//! counts only on the thread that measures. A binary that wants allocation counts declares
//! `#[global_allocator] static A: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;`;
//! [`crate::allocations`] and [`crate::quick`] then count.

pub use ucm_testkit::CountingAlloc as Counting;
pub use ucm_testkit::{Allocations, is_installed, measure};
