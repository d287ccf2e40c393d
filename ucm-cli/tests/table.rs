//! `ucm simulate table` on the shipped Panda: the JSON has the exp1 shape plus the table
//! metrics, every metric is finite and within the issue-13 bounds; bad `--q0` is refused with
//! a message naming it.

use std::process::Command;

fn ucm(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_ucm"))
        .args(args)
        .current_dir(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
        .output()
        .unwrap()
}

const PANDA: [&str; 7] = [
    "simulate",
    "table",
    "--urdf",
    "ucm-robots/models/panda.urdf",
    "--base",
    "panda_link0",
    "--tip",
];

#[test]
fn panda_table_json_is_finite_and_within_bounds() {
    let mut args = PANDA.to_vec();
    args.extend(["panda_link8", "--json"]);
    let out = ucm(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["scenario"], "table");
    let m = &v["metrics"];
    for k in [
        "free_rms_position_error_m",
        "force_rms_error_rel",
        "peak_force_ratio",
        "chatter_tv_per_s",
        "max_abs_torque_nm",
        "contact_rms_tangential_error_m",
        "torque_rate_max_nm_s",
        "torque_rate_p99_nm_s",
    ] {
        assert!(m[k].as_f64().is_some_and(f64::is_finite), "{k}: {}", m[k]);
    }
    assert_eq!(m["diverged"], false);
    assert!(m["force_rms_error_rel"].as_f64().unwrap() <= 0.05);
    assert!(m["peak_force_ratio"].as_f64().unwrap() <= 2.0);
    assert!(m["free_rms_position_error_m"].as_f64().unwrap() <= 1e-3);
    assert!(m["contact_rms_tangential_error_m"].as_f64().unwrap() <= 1e-3);
}

#[test]
fn bad_q0_is_refused_naming_it() {
    let mut args = PANDA.to_vec();
    args.extend(["panda_link8", "--q0", "0,0,0"]);
    let out = ucm(&args);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--q0 has 3 values") && err.contains("7 joints"),
        "{err}"
    );
    let mut args = PANDA.to_vec();
    args.extend(["panda_link8", "--q0", "0,0,0,0,0,0,0"]);
    let out = ucm(&args);
    let err = String::from_utf8_lossy(&out.stderr);
    // Joint 4 of the Panda has the range [-3.07, -0.07] rad: 0 is outside it.
    assert!(
        err.contains("--q0: value 4") && err.contains("panda_joint4"),
        "{err}"
    );
}

#[test]
fn position_task_and_bad_options() {
    let mut args = PANDA.to_vec();
    args.extend([
        "panda_link8",
        "--task",
        "position",
        "--inertia-scale",
        "0.8",
        "--json",
    ]);
    let out = ucm(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let m = &v["metrics"];
    assert_eq!(m["diverged"], false);
    assert!(m["force_rms_error_rel"].as_f64().unwrap() <= 0.05);
    assert!(m["contact_rms_tangential_error_m"].as_f64().unwrap() <= 1e-3);
    for (extra, needle) in [
        (["--task", "joint"], "--task must be `position` or `pose`"),
        (["--force-source", "ideal"], "--force-source must be"),
        (["--force=-1", "--seed=1"], "--force = -1"),
        (["--inertia-scale", "0"], "--inertia-scale must be"),
    ] {
        let mut args = PANDA.to_vec();
        args.push("panda_link8");
        args.extend(extra);
        let out = ucm(&args);
        assert!(!out.status.success(), "{extra:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{extra:?}: {err}");
    }
}
