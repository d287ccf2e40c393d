//! Zero heap allocations per tick for each benchmarked configuration, counted by the global
//! allocator (on the measuring thread only).

use ucm_bench::{
    PandaCrba, PandaFkJacobian, PandaRnea, PandaTick, PantographTick, States, UrdfFkJacobian,
    allocations, panda_chain,
};

#[global_allocator]
static A: ucm_bench::alloc::Counting = ucm_bench::alloc::Counting;

#[test]
fn benchmarked_ticks_allocate_nothing() {
    assert_eq!(allocations(&mut PantographTick::new(), 10_000), 0);
    assert_eq!(allocations(&mut PandaTick::constant(), 10_000), 0);
    assert_eq!(allocations(&mut PandaTick::model(), 10_000), 0);
    assert_eq!(allocations(&mut PandaTick::model_two_passes(), 10_000), 0);
    assert_eq!(allocations(&mut UrdfFkJacobian::new(), 10_000), 0);
    let states = States::random(&panda_chain().1, 100, 1);
    assert_eq!(allocations(&mut PandaCrba::new(states.clone()), 1_000), 0);
    assert_eq!(allocations(&mut PandaRnea::new(states.clone()), 1_000), 0);
    assert_eq!(allocations(&mut PandaFkJacobian::new(states), 1_000), 0);
    // The counter works: k's Jacobian allocates.
    assert!(allocations(&mut ucm_bench::KFkJacobian::new(), 100) >= 100);
}
