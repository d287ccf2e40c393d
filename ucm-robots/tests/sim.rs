//! Integration tests of the simulation: plant, environments, sensors, determinism, and the
//! closed-loop runs of the paper's experiments with their bounds.

use ucm_robots::environment::{ContactParams, Obstacle, Shape};
use ucm_robots::pantograph::{PantographPlant, PlantParams, PlantState};
use ucm_robots::scenario::{ForceFeed, Scenario, ScenarioOptions, run_scenario};
use ucm_robots::sensors::Encoder;
use ucm_robots::sim::PlantSim;

/// The unforced, frictionless plant conserves its kinetic energy (horizontal plane: no
/// potential) to better than 1e-6 relative over 1 s with RK4 at 20 µs.
#[test]
fn energy_is_conserved() {
    let plant = PantographPlant::new(PlantParams::paper());
    let q = plant.inverse([0.01, 0.29]).unwrap();
    let mut sim = PlantSim::new(plant, Vec::new(), false, PlantState { q, qd: [2.0, -1.5] });
    let e0 = plant.kinetic_energy(&sim.state).unwrap();
    let mut worst: f64 = 0.0;
    for k in 0..5000 {
        sim.advance(k as f64 * 200e-6, 200e-6, 10, [0.0; 2])
            .unwrap();
        let e = plant.kinetic_energy(&sim.state).unwrap();
        worst = worst.max(((e - e0) / e0).abs());
    }
    println!("energy drift over 1 s: {worst:.3e} (E0 = {e0:.4e} J)");
    assert!(worst < 1e-6, "relative energy drift {worst:e}");
    // The motion was not trivial: the configuration changed.
    assert!((sim.state.q[0] - q[0]).abs() > 0.1);
}

/// With gravity in the plane, kinetic + potential energy is conserved too.
#[test]
fn energy_with_gravity_is_conserved() {
    let mut params = PlantParams::paper();
    params.gravity = [0.0, -9.81];
    let plant = PantographPlant::new(params);
    let q = plant.inverse([0.0, 0.30]).unwrap();
    let potential = |s: &PlantState| {
        // Σ m g·r over the bodies, computed from the geometry.
        let g = plant.geometry(s.q).unwrap();
        let p = &params;
        let mut u = 0.0;
        for i in 0..2 {
            let cp = p.proximal.com * s.q[i].sin();
            let cd = g.e[i][1] + p.distal.com * g.u[i][1];
            u += 9.81 * (p.proximal.mass * cp + p.distal.mass * cd);
        }
        u + 9.81 * p.end_mass * g.p[1]
    };
    let mut sim = PlantSim::new(plant, Vec::new(), false, PlantState { q, qd: [0.5, 0.5] });
    let e = |s: &PlantState| plant.kinetic_energy(s).unwrap() + potential(s);
    let e0 = e(&sim.state);
    let scale = plant.kinetic_energy(&sim.state).unwrap().max(1e-3);
    let mut worst: f64 = 0.0;
    for k in 0..1000 {
        sim.advance(k as f64 * 200e-6, 200e-6, 10, [0.0; 2])
            .unwrap();
        worst = worst.max(((e(&sim.state) - e0) / scale).abs());
    }
    println!("energy drift with gravity over 0.2 s: {worst:.3e}");
    assert!(worst < 1e-6);
}

#[test]
fn environments_penetration_and_normals() {
    let zero = [0.0; 3];
    // Wall y ≥ 0.27, outward normal −y.
    let w = Shape::exp1_wall();
    assert!(w.penetration([0.0, 0.26, 0.0], zero).is_none());
    let p = w.penetration([0.01, 0.272, 0.0], zero).unwrap();
    assert!((p.depth - 0.002).abs() < 1e-12 && p.normal == [0.0, -1.0, 0.0]);
    // Disk r = 0.05 about (0, 0.32): bottom point at y = 0.27.
    let d = Shape::exp2_disk();
    assert!(d.penetration([0.0, 0.269, 0.0], zero).is_none());
    let p = d.penetration([0.0, 0.271, 0.0], zero).unwrap();
    assert!((p.depth - 0.001).abs() < 1e-12);
    assert!((p.normal[1] + 1.0).abs() < 1e-12);
    let p = d.penetration([0.03, 0.28, 0.0], zero).unwrap();
    let r = (0.03f64.powi(2) + 0.04f64.powi(2)).sqrt();
    assert!((p.depth - (0.05 - r)).abs() < 1e-12);
    assert!((p.normal[0] - 0.03 / r).abs() < 1e-12);
    // Wedge apex (0, 0.275), faces at ±45°, obstacle above.
    let g = Shape::exp3_wedge();
    assert!(g.penetration([0.0, 0.274, 0.0], zero).is_none());
    assert!(g.penetration([0.01, 0.28, 0.0], zero).is_none()); // below the right face
    let p = g.penetration([0.002, 0.28, 0.0], zero).unwrap();
    let s = core::f64::consts::FRAC_1_SQRT_2;
    assert!((p.depth - (0.005 - 0.002) * s).abs() < 1e-12);
    assert!((p.normal[0] - s).abs() < 1e-12 && (p.normal[1] + s).abs() < 1e-12);
    // 3-D plane, sphere, box.
    let pl = Shape::Plane {
        point: [0.0, 0.0, 0.1],
        normal: [0.0, 0.0, -1.0],
    };
    assert!((pl.penetration([1.0, 2.0, 0.13], zero).unwrap().depth - 0.03).abs() < 1e-12);
    assert!(pl.penetration([0.0, 0.0, 0.09], zero).is_none());
    let sp = Shape::Sphere {
        center: [0.0, 0.0, 0.0],
        radius: 0.1,
    };
    let p = sp.penetration([0.0, 0.0, 0.09], zero).unwrap();
    assert!((p.depth - 0.01).abs() < 1e-12 && p.normal == [0.0, 0.0, 1.0]);
    let bx = Shape::Box {
        center: [0.0, 0.0, 0.0],
        half_extents: [0.1, 0.2, 0.3],
    };
    let p = bx.penetration([0.095, 0.0, 0.0], zero).unwrap();
    assert!((p.depth - 0.005).abs() < 1e-12 && p.normal == [1.0, 0.0, 0.0]);
    assert!(bx.penetration([0.0, 0.21, 0.0], zero).is_none());
    // Outlines exist for the planar shapes.
    for s in [w, d, g] {
        assert!(s.outline(0.1).len() >= 2);
    }
}

/// The contact never pulls: moving out fast while slightly inside gives zero force.
#[test]
fn contact_is_unilateral() {
    let ob = Obstacle::new(Shape::exp1_wall(), ContactParams::paper());
    // 1 mm inside, leaving at 1 m/s: K δ + D δ̇ = 5 − 17 < 0 → 0.
    let f = ob.force(0.0, [0.0, 0.271, 0.0], [0.0, -1.0, 0.0]);
    assert!(f.touching && f.normal_force == 0.0 && f.on_robot == [0.0; 3]);
    // Entering: K δ + D δ̇ = 5 + 1.7, force on the robot along −y.
    let f = ob.force(0.0, [0.0, 0.271, 0.0], [0.0, 0.1, 0.0]);
    assert!((f.normal_force - 6.7).abs() < 1e-9 && (f.on_robot[1] + 6.7).abs() < 1e-9);
    // With friction, a tangential force opposes the sliding.
    let mut c = ContactParams::paper();
    c.friction = 0.3;
    let ob = Obstacle::new(Shape::exp1_wall(), c);
    let f = ob.force(0.0, [0.0, 0.271, 0.0], [0.2, 0.0, 0.0]);
    assert!((f.on_robot[0] + 0.3 * 5.0).abs() < 1e-6);
}

#[test]
fn encoder_quantum_is_the_papers() {
    let deg = Encoder::default().quantum().to_degrees();
    println!("encoder quantum {deg:.7}°");
    assert!((deg - 0.000473).abs() < 1e-6);
}

#[test]
fn same_seed_same_record() {
    let opts = ScenarioOptions {
        duration: Some(1.0),
        ..ScenarioOptions::default()
    };
    let a = run_scenario(&Scenario::exp1(), &opts).unwrap();
    let b = run_scenario(&Scenario::exp1(), &opts).unwrap();
    assert_eq!(a.time, b.time);
    assert_eq!(a.columns, b.columns);
    let c = run_scenario(
        &Scenario::exp1(),
        &ScenarioOptions {
            seed: 2,
            ..opts.clone()
        },
    )
    .unwrap();
    assert_ne!(a.columns, c.columns, "the seed must matter (sensor noise)");
}

fn run(s: &Scenario, feed: ForceFeed, offset: Option<[f64; 2]>) -> ucm_robots::record::RunRecord {
    run_opts(
        s,
        ScenarioOptions {
            force_source: feed,
            initial_offset: offset,
            ..ScenarioOptions::default()
        },
    )
}

fn run_opts(s: &Scenario, opts: ScenarioOptions) -> ucm_robots::record::RunRecord {
    let feed = opts.force_source;
    let offset = opts.initial_offset;
    let t0 = std::time::Instant::now();
    let rec = run_scenario(s, &opts).unwrap();
    let m = &rec.metrics;
    println!(
        "{} {:6} offset {:?}: free_rms {:.3e} m (settled {:.3e}), force_err {:.4} (x {:.4}, y {:.4}; in contact {:.4}), peak {:.3}, settle {:.4} s, tv {:.2} N·m/s, max|τ| {:.3} N·m, diverged {} [{:.0} ms]",
        s.name,
        feed.name(),
        offset,
        m["free_rms_position_error_m"],
        m["free_rms_position_error_settled_m"],
        m["force_rms_error_rel"],
        m["force_rms_error_rel_x"],
        m["force_rms_error_rel_y"],
        m["force_rms_error_rel_contact"],
        m["peak_force_ratio"],
        m["settle_time_s"],
        m["chatter_tv_per_s"],
        m["max_abs_torque_nm"],
        rec.flags["diverged"],
        t0.elapsed().as_secs_f64() * 1e3,
    );
    rec
}

fn check(rec: &ucm_robots::record::RunRecord, force_err: f64) {
    let m = &rec.metrics;
    assert!(!rec.flags["diverged"], "{}: diverged", rec.scenario);
    assert!(
        m["free_rms_position_error_m"] <= 1e-4,
        "{}: free rms {}",
        rec.scenario,
        m["free_rms_position_error_m"]
    );
    assert!(
        m["force_rms_error_rel"] <= force_err,
        "{}: force error {}",
        rec.scenario,
        m["force_rms_error_rel"]
    );
    assert!(
        m["peak_force_ratio"] <= 1.25,
        "{}: peak ratio {}",
        rec.scenario,
        m["peak_force_ratio"]
    );
}

#[test]
fn exp1_with_sensor_meets_bounds() {
    check(&run(&Scenario::exp1(), ForceFeed::Sensor, None), 0.02);
}

#[test]
fn exp2_with_sensor_meets_bounds() {
    check(&run(&Scenario::exp2(), ForceFeed::Sensor, None), 0.05);
}

#[test]
fn exp3_with_sensor_meets_bounds() {
    check(&run(&Scenario::exp3(), ForceFeed::Sensor, None), 0.05);
}

#[test]
fn exp1_from_offset_meets_bounds() {
    check(
        &run(&Scenario::exp1(), ForceFeed::Sensor, Some([0.0, -0.03])),
        0.02,
    );
}

#[test]
fn exp2_from_offset_meets_bounds() {
    check(
        &run(&Scenario::exp2(), ForceFeed::Sensor, Some([0.0, -0.03])),
        0.05,
    );
}

#[test]
fn exp3_from_offset_meets_bounds() {
    check(
        &run(&Scenario::exp3(), ForceFeed::Sensor, Some([0.0, -0.03])),
        0.05,
    );
}

#[test]
fn rfob_never_diverges_and_peak_below_two() {
    let mut failures = Vec::new();
    for s in [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()] {
        for off in [None, Some([0.0, -0.03])] {
            let rec = run(&s, ForceFeed::Rfob, off);
            let peak = rec.metrics["peak_force_ratio"];
            if rec.flags["diverged"] || peak.is_nan() || peak > 2.0 {
                failures.push(format!("{} {:?}", s.name, off));
            }
        }
    }
    assert!(failures.is_empty(), "RFOB failures: {failures:?}");
}

/// `value` is the number quoted in the docs (`quoted`, given to the docs' precision): within
/// 1 % or `abs` of it.
fn quoted(label: &str, value: f64, quoted: f64, abs: f64) {
    assert!(
        (value - quoted).abs() <= abs.max(0.01 * quoted.abs()),
        "{label}: {value} but the docs quote {quoted}: update docs/simulation.md"
    );
}

/// The ideal-force rows of docs/simulation.md ("Results"): force error and peak ratio as
/// quoted, no divergence, with and without the 3 cm offset.
#[test]
fn ideal_force_runs_are_reported() {
    for (s, err, peak) in [
        (Scenario::exp1(), 0.0010, 1.001),
        (Scenario::exp2(), 0.0014, 1.021),
        (Scenario::exp3(), 0.0373, 1.082),
    ] {
        for off in [None, Some([0.0, -0.03])] {
            let rec = run(&s, ForceFeed::Ideal, off);
            assert!(
                !rec.flags["diverged"],
                "{} ideal {:?} diverged",
                s.name, off
            );
            let label = format!("{} ideal {off:?}", s.name);
            quoted(&label, rec.metrics["force_rms_error_rel"], err, 5e-5);
            quoted(&label, rec.metrics["peak_force_ratio"], peak, 5e-4);
        }
    }
}

/// The "Table 1 gains" rows of docs/simulation.md (Table 1's gains with this library's
/// algorithm, the F/T sensor model), and the exact-velocity diagnostic of the same page:
/// Table 1 with the ideal force is limited by the encoder-derived velocity (4.6 % on Exp-1),
/// not by its gains (0.00 % with the exact velocity).
#[test]
fn table1_and_exact_velocity_are_reported() {
    for (s, err, peak, free_mm) in [
        (Scenario::exp1(), 0.0642, 1.100, 0.360),
        (Scenario::exp2(), 0.0964, 1.247, 0.252),
        (Scenario::exp3(), 0.2519, 1.090, 0.250),
    ] {
        print!("Table 1: ");
        let rec = run_opts(
            &s,
            ScenarioOptions {
                force_source: ForceFeed::Sensor,
                params: Some(ucm_core::UmcParams::paper_table1()),
                ..ScenarioOptions::default()
            },
        );
        let label = format!("{} Table 1 sensor", s.name);
        quoted(&label, rec.metrics["force_rms_error_rel"], err, 5e-5);
        quoted(&label, rec.metrics["peak_force_ratio"], peak, 5e-4);
        quoted(
            &label,
            rec.metrics["free_rms_position_error_m"] * 1e3,
            free_mm,
            5e-4,
        );
    }
    for (exact, err) in [(false, 0.0460), (true, 0.0)] {
        let rec = run_opts(
            &Scenario::exp1(),
            ScenarioOptions {
                force_source: ForceFeed::Ideal,
                exact_velocity: exact,
                params: Some(ucm_core::UmcParams::paper_table1()),
                ..ScenarioOptions::default()
            },
        );
        quoted(
            &format!("exp1 Table 1 ideal, exact velocity {exact}"),
            rec.metrics["force_rms_error_rel"],
            err,
            5e-5,
        );
    }
}

/// The plant's own closed-form geometry agrees with the controller's
/// `ucm_kinematics::Pantograph` (two independent implementations of the same five-bar).
#[test]
fn plant_geometry_matches_ucm_kinematics() {
    let plant = PantographPlant::new(PlantParams::paper());
    let kin = ucm_kinematics::Pantograph::default();
    for &(x, y) in &[
        (0.0, 0.25),
        (0.03, 0.29),
        (-0.03, 0.33),
        (0.02, 0.22),
        (-0.01, 0.3),
    ] {
        let q = plant.inverse([x, y]).unwrap();
        let q_kin = kin.inverse([x, y]).unwrap();
        assert!((q[0] - q_kin[0]).abs() < 1e-9 && (q[1] - q_kin[1]).abs() < 1e-9);
        let g = plant.geometry(q).unwrap();
        let p = kin.position(q).unwrap();
        let j = kin.jacobian(q).unwrap();
        let th = kin.passive_angles(q).unwrap();
        assert!((g.p[0] - p.x).abs() < 1e-12 && (g.p[1] - p.y).abs() < 1e-12);
        for r in 0..2 {
            assert!((g.theta()[r] - th[r]).abs() < 1e-12);
            for c in 0..2 {
                assert!((g.jac[r][c] - j[(r, c)]).abs() < 1e-10, "J[{r}][{c}]");
            }
        }
    }
}

/// Fault injection on Exp-1 with the sensor: the rows of docs/robustness.md's first table
/// (force error and peak ratio as quoted there), and surface friction μ = 0.3 (within the
/// bounds; not in the table).
#[test]
fn fault_injection_is_reported() {
    let base = ScenarioOptions::default();
    let cases: Vec<(&str, ScenarioOptions, f64, f64)> = vec![
        (
            "S = 0.5",
            ScenarioOptions {
                inertia_scale: 0.5,
                ..base.clone()
            },
            0.00677,
            1.036,
        ),
        (
            "S = 2",
            ScenarioOptions {
                inertia_scale: 2.0,
                ..base.clone()
            },
            0.0132,
            1.038,
        ),
        (
            "K_e = 50 kN/m",
            ScenarioOptions {
                stiffness: 50_000.0,
                ..base.clone()
            },
            0.0113,
            1.673,
        ),
        (
            "delay 1 tick",
            ScenarioOptions {
                delay_ticks: 1,
                ..base.clone()
            },
            0.00889,
            1.021,
        ),
        (
            "jitter 20 %",
            ScenarioOptions {
                jitter: 0.2,
                ..base.clone()
            },
            0.00837,
            1.022,
        ),
    ];
    for (name, opts, err, peak) in cases {
        print!("{name}: ");
        let rec = run_opts(&Scenario::exp1(), opts);
        quoted(name, rec.metrics["force_rms_error_rel"], err, 5e-5);
        quoted(name, rec.metrics["peak_force_ratio"], peak, 5e-4);
        assert_eq!(rec.metrics["fault_ticks"], 0.0, "{name}");
    }
    let rec = run_opts(
        &Scenario::exp1(),
        ScenarioOptions {
            surface_friction: 0.3,
            ..base
        },
    );
    assert!(!rec.flags["diverged"]);
    assert!(rec.metrics["force_rms_error_rel"] <= 0.10);
    assert!(rec.metrics["peak_force_ratio"] <= 2.0);
}

/// The URDF arm plant (`arm::ArmPlant`, RK4 with the loop's default 10 substeps per 1 ms
/// period) conserves kinetic + potential energy when free, unforced and frictionless: the
/// Panda and the UR5 swinging under gravity from the example configurations, 1 s.
#[test]
fn arm_energy_is_conserved() {
    use ucm_robots::arm::{ArmPlant, ArmRobot, ArmScenario};
    use ucm_robots::sim::Plant;
    for (s, qd) in [
        (
            ArmScenario::panda_table(),
            vec![0.5, -0.4, 0.3, 0.6, -0.5, 0.4, 0.8],
        ),
        (
            ArmScenario::ur5_wall(),
            vec![0.4, -0.3, 0.5, 0.6, -0.4, 0.7],
        ),
    ] {
        let robot = ArmRobot::load(&s).unwrap();
        let mut plant = ArmPlant::new(&robot, &s.q0, Vec::new()).unwrap();
        plant.friction = false;
        plant.set_velocity(&qd);
        let e0 = plant.energy();
        let tau = vec![0.0; qd.len()];
        let mut worst: f64 = 0.0;
        let mut scale: f64 = 0.0;
        for k in 0..1000 {
            plant.advance(k as f64 * 1e-3, 1e-3, 10, &tau).unwrap();
            let e = plant.energy();
            worst = worst.max((e - e0).abs());
            scale = scale.max(0.5 * e.abs());
        }
        let moved = plant
            .q()
            .iter()
            .zip(&s.q0)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        println!(
            "{}: energy drift over 1 s {worst:.3e} J (E0 = {e0:.4} J), largest joint excursion {moved:.2} rad",
            s.name
        );
        // Relative to the energy exchanged (the robot falls under gravity: E0 alone can be
        // near zero depending on the potential's origin).
        assert!(
            worst < 1e-6 * (e0.abs() + scale).max(1.0),
            "{}: drift {worst:e} J",
            s.name
        );
        assert!(moved > 0.2, "{}: the motion was not trivial", s.name);
    }
}
