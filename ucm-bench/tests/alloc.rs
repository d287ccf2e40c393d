//! Zero heap allocations per tick for each benchmarked configuration, counted by the global
//! allocator (on the measuring thread only).

use ucm_bench::{PandaTick, PantographTick, UrdfFkJacobian, allocations};

#[global_allocator]
static A: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;

#[test]
fn benchmarked_ticks_allocate_nothing() {
    assert_eq!(allocations(&mut PantographTick::new(), 10_000), 0);
    assert_eq!(allocations(&mut PandaTick::constant(), 10_000), 0);
    assert_eq!(allocations(&mut PandaTick::model(), 10_000), 0);
    assert_eq!(allocations(&mut UrdfFkJacobian::new(), 10_000), 0);
    // The counter works: k's Jacobian allocates.
    assert!(allocations(&mut ucm_bench::KFkJacobian::new(), 100) >= 100);
}
