//! The supervised control tick of the simulation allocates nothing: a counting global
//! allocator over the UMC under `ucm_core::Supervisor` behind `sim::umc_step` (pantograph and
//! Panda), including ticks while a fault is latched, and over the RK4 arm plant's period.
//! Allocations are counted on the measuring thread only (`ucm_testkit`): the test harness's
//! own thread may allocate while the test runs, which would make a global count flaky.
use ucm_robots::arm::{ArmPlant, ArmRobot, ArmScenario, ArmUmcController};
use ucm_robots::pantograph::PantographPlant;
use ucm_robots::scenario::{Scenario, ScenarioOptions};
use ucm_robots::sim::{Observation, Plant, TaskController, UmcController};

// The workspace's one counting allocator: counts only on the measuring thread.
#[global_allocator]
static GLOBAL: ucm_testkit::CountingAlloc = ucm_testkit::CountingAlloc;

fn count<F: FnMut(usize)>(steps: usize, mut f: F) -> usize {
    assert!(
        ucm_testkit::is_installed(),
        "the counting allocator is installed"
    );
    let ((), n) = ucm_testkit::measure(|| {
        for k in 0..steps {
            f(k);
        }
    });
    n.calls
}

#[test]
fn supervised_ticks_and_the_arm_plant_allocate_nothing() {
    // Pantograph, Exp-1's supervised UMC; tick 3000 is late (the watchdog latches), the rest
    // run under the latched fault (the safe output).
    let scenario = Scenario::exp1();
    let opts = ScenarioOptions::default();
    let plant = PantographPlant::new(scenario.plant);
    let params = scenario.controller_params(&opts, &plant);
    let mut ctrl = UmcController::new(plant, 1.0, params)
        .unwrap()
        .supervised(Some(scenario.safety_limits()))
        .unwrap();
    let q0 = plant.inverse([0.0, 0.25]).unwrap();
    let (q, qd, force) = (q0, [0.0; 2], [0.0; 2]);
    let mut tau = [0.0; 2];
    let mut latched = 0;
    let n = count(6000, |k| {
        let r = scenario.reference(k as f64 * 200e-6);
        let obs = Observation {
            t: k as f64 * 200e-6,
            dt: if k == 3000 { 2e-3 } else { 200e-6 },
            q: &q,
            qd: &qd,
            force: Some(&force),
            x_ref: &r.x,
            xd_ref: &r.xd,
            xdd_ref: &r.xdd,
            f_pos: &r.f_pos,
            f_neg: &r.f_neg,
        };
        let info = ctrl.step(&obs, &mut tau);
        latched += usize::from(info.latched.is_some());
    });
    assert_eq!(latched, 3000, "the late tick latched and the fault held");
    assert_eq!(n, 0, "pantograph supervised tick allocated {n} times");

    // Panda, the supervised UMC of the example application, and its RK4 plant.
    let s = ArmScenario::panda_table();
    let robot = ArmRobot::load(&s).unwrap();
    let mut ctrl =
        ArmUmcController::from_robot(&s, &robot, &Default::default(), Some(Default::default()))
            .unwrap();
    let mut plant = ArmPlant::new(&robot, &s.q0, Vec::new()).unwrap();
    let x0 = {
        let p = robot.chain.pose(&s.q0);
        let r = ucm_core::nalgebra::UnitQuaternion::from_rotation_matrix(&p.rotation).into_inner();
        let t = p.translation.vector;
        [t.x, t.y, t.z, r.i, r.j, r.k, r.w]
    };
    let (xd, f6) = ([0.0; 6], [10.0; 6]);
    let fneg = [-10.0; 6];
    let force = [0.0; 6];
    let qd = [0.0; 7];
    let mut tau = [0.0; 7];
    let n = count(2000, |k| {
        let obs = Observation {
            t: k as f64 * 1e-3,
            dt: 1e-3,
            q: &s.q0,
            qd: &qd,
            force: Some(&force),
            x_ref: &x0,
            xd_ref: &xd,
            xdd_ref: &xd,
            f_pos: &f6,
            f_neg: &fneg,
        };
        ctrl.step(&obs, &mut tau);
        plant.advance(k as f64 * 1e-3, 1e-3, 10, &tau).unwrap();
    });
    assert_eq!(
        n, 0,
        "panda supervised tick + RK4 plant allocated {n} times"
    );
    // The counter works.
    assert!(count(10, |_| drop(std::hint::black_box(vec![1u8; 64]))) >= 10);
}
