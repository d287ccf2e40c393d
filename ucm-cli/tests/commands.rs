//! `ucm simulate`, `ucm bench` and `ucm identify` end to end.

use std::process::Command;

fn ucm(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_ucm"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn json(s: &str) -> serde_json::Value {
    serde_json::from_str(s.trim()).unwrap_or_else(|e| panic!("not JSON ({e}): {s}"))
}

#[test]
fn simulate_json_reports_the_metrics() {
    let (code, out, err) = ucm(&["simulate", "exp1", "--duration", "1.5", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    assert_eq!(v["scenario"], "exp1");
    for key in [
        "free_rms_position_error_m",
        "force_rms_error_rel",
        "peak_force_ratio",
        "settle_time_s",
        "chatter_tv_per_s",
        "max_abs_torque_nm",
        "diverged",
    ] {
        assert!(v["metrics"].get(key).is_some(), "missing {key}: {out}");
    }
    assert_eq!(v["metrics"]["diverged"], false);
    // The flags of the fault injection are accepted and change the run.
    let (code, out2, err) = ucm(&[
        "simulate",
        "exp1",
        "--duration",
        "1.5",
        "--json",
        "--inertia-scale",
        "0.5",
        "--stiffness",
        "20000",
        "--delay-ticks",
        "1",
        "--jitter",
        "0.1",
        "--drop-rate",
        "0.01",
        "--ft-noise",
        "0.1",
        "--encoder-lines",
        "5000",
        "--torque-limit",
        "continuous",
        "--initial-offset",
        "0",
        "-0.03",
        "--force-source",
        "rfob",
    ]);
    assert_eq!(code, 0, "{err}");
    assert_ne!(json(&out2)["metrics"], v["metrics"]);
}

#[test]
fn simulate_writes_files_and_runs_an_arm() {
    let dir = std::env::temp_dir().join(format!("ucm-cli-sim-{}", std::process::id()));
    let d = dir.to_str().unwrap();
    let (code, _, err) = ucm(&["simulate", "planar2_wall", "--out", d]);
    assert_eq!(code, 0, "{err}");
    for ext in ["csv", "json", "png", "svg"] {
        let p = dir.join(format!("planar2_wall_sensor.{ext}"));
        assert!(
            p.metadata().map(|m| m.len() > 100).unwrap_or(false),
            "{}",
            p.display()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_json_has_the_keys() {
    let (code, out, err) = ucm(&["bench", "--json"]);
    assert_eq!(code, 0, "{err}");
    let v = json(&out);
    for key in [
        "pantograph_tick_ns",
        "panda_tick_const_inertia_ns",
        "panda_tick_model_inertia_ns",
        "urdf_fk_jacobian_ns",
        "k_fk_jacobian_ns",
        "panda_crba_ns",
        "panda_rnea_ns",
        "panda_fk_jacobian_ns",
        "exp1_realtime_factor",
        "exp1_controller_realtime_factor",
        "allocations_per_tick",
    ] {
        assert!(v[key].is_number(), "{key}: {out}");
    }
    // Measured with the counting allocator of the binary: the ticks allocate nothing.
    assert_eq!(v["allocations_per_tick"], 0.0);
}

/// A logged excitation of two decoupled joints with known inertia and friction, simulated
/// here; `ucm identify` recovers them and writes a model `ucm simulate --model` checks.
#[test]
fn identify_recovers_a_per_joint_model() {
    let dir = std::env::temp_dir().join(format!("ucm-cli-ident-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let log = dir.join("log.csv");
    let (inertia, viscous, coulomb) = ([0.02, 0.05], [0.1, 0.3], [0.05, 0.2]);
    let mut csv = String::from("t,q0,q1,tau0,tau1\n");
    let (mut q, mut qd) = ([0.0f64; 2], [0.0f64; 2]);
    let dt = 1e-3;
    for k in 0..6000 {
        let t = k as f64 * dt;
        let tau = [
            1.0 * (2.1 * t).sin() + 0.6 * (5.3 * t).sin(),
            1.5 * (1.7 * t).sin() + 0.9 * (4.1 * t).cos(),
        ];
        csv.push_str(&format!("{t},{},{},{},{}\n", q[0], q[1], tau[0], tau[1]));
        for _ in 0..10 {
            for i in 0..2 {
                let f = viscous[i] * qd[i] + coulomb[i] * (qd[i] / 1e-3).tanh();
                qd[i] += dt / 10.0 * (tau[i] - f) / inertia[i];
                q[i] += dt / 10.0 * qd[i];
            }
        }
    }
    std::fs::write(&log, csv).unwrap();
    let model = dir.join("model.json");
    let (code, out, err) = ucm(&[
        "identify",
        log.to_str().unwrap(),
        "--out",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("saved"), "{out}");
    let text = std::fs::read_to_string(&model).unwrap();
    let v = json(&text);
    let joints = &v["kind"]["PerJoint"]["joints"];
    for i in 0..2 {
        let got = |k: &str| joints[i][k]["value"].as_f64().unwrap();
        assert!((got("inertia") / inertia[i] - 1.0).abs() < 0.05, "{text}");
        assert!((got("viscous") / viscous[i] - 1.0).abs() < 0.10, "{text}");
        assert!((got("coulomb") / coulomb[i] - 1.0).abs() < 0.10, "{text}");
    }
    // The identified 2-joint model is accepted by the pantograph simulation.
    let (code, out, err) = ucm(&[
        "simulate",
        "exp1",
        "--duration",
        "1",
        "--json",
        "--model",
        model.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(json(&out)["metrics"]["diverged"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_are_one_line_errors() {
    for args in [
        vec!["simulate", "exp9"],
        vec!["simulate", "exp1", "--jitter", "nan"],
        vec!["simulate", "exp1", "--force-source", "magic"],
        vec!["simulate", "panda_table", "--stiffness", "100"],
        vec!["simulate", "exp1", "--model", "/nonexistent.json"],
        vec!["identify", "/nonexistent.csv"],
    ] {
        let (code, out, err) = ucm(&args);
        assert_ne!(code, 0, "{args:?}");
        assert!(out.is_empty(), "{args:?}: {out}");
        assert_eq!(err.trim().lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("ucm: error:"), "{args:?}: {err}");
    }
}
