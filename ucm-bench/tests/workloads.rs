//! The tick workloads time good ticks: every tick of every set-up returns `Ok` (a refused
//! input would time the error path instead), over more than one cycle of their input tables.

use ucm_bench::{PANTOGRAPH_INPUT_TICKS, PandaTick, PantographTick, Workload};

fn run(w: &mut dyn Workload, ticks: usize) -> usize {
    for k in 0..ticks {
        w.run(k);
    }
    w.failures()
}

#[test]
fn every_benchmarked_tick_succeeds() {
    let ticks = 2 * PANTOGRAPH_INPUT_TICKS + 17;
    assert_eq!(run(&mut PantographTick::new(), ticks), 0);
    assert_eq!(run(&mut PantographTick::synthesized(), ticks), 0);
    assert_eq!(run(&mut PandaTick::constant(), ticks), 0);
    assert_eq!(run(&mut PandaTick::model(), ticks), 0);
    assert_eq!(run(&mut PandaTick::model_two_passes(), ticks), 0);
}
