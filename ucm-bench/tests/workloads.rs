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

/// `ucm bench`'s `exp1_controller_realtime_factor` times a replay of Exp-1's controller: the
/// replay must be the run's computation, tick for tick and bit for bit.
#[test]
fn exp1_controller_replay_is_the_run() {
    let replay = ucm_bench::Exp1ControllerReplay::new().expect("exp1 runs");
    let dt = ucm_robots::scenario::ScenarioOptions::default().dt;
    let ticks = (replay.simulated_s() / dt).round() as usize;
    assert!(ticks > 1000, "{ticks} ticks");
    assert_eq!(replay.ticks(), ticks);
    let torques = replay.replay().expect("replay");
    assert_eq!(torques.len(), ticks);
    let bits = |t: &[Vec<f64>]| -> Vec<u64> { t.iter().flatten().map(|x| x.to_bits()).collect() };
    assert_eq!(bits(&torques), bits(replay.recorded_torques()));
    // The torques are not trivially equal: the controller moves the robot.
    assert!(torques.iter().any(|t| t.iter().any(|x| x.abs() > 1e-3)));
    replay.replay_timed().expect("timed replay");
}
