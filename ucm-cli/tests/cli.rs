//! The `ucm` binary: output format, agreement with the Pinocchio fixtures, and one-line
//! errors (never a panic, never a hang) on every bad file or argument.

use std::path::PathBuf;
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use serde_json::Value;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn model(name: &str) -> String {
    root()
        .join("ucm-robots/models")
        .join(name)
        .display()
        .to_string()
}

/// Runs `ucm args...` with a 30 s timeout.
fn ucm(args: &[&str]) -> Output {
    let mut child = Command::new(env!("CARGO_BIN_EXE_ucm"))
        .args(args)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn ucm");
    let start = Instant::now();
    loop {
        if child.try_wait().unwrap().is_some() {
            return child.wait_with_output().unwrap();
        }
        if start.elapsed() > Duration::from_secs(30) {
            child.kill().unwrap();
            panic!("ucm {args:?} hung");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Asserts a failure with a one-line error containing every `needle`.
fn fails_with(args: &[&str], needles: &[&str]) {
    let out = ucm(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "ucm {args:?} succeeded");
    assert_ne!(
        out.status.code(),
        Some(101),
        "ucm {args:?} panicked: {stderr}"
    );
    assert!(!stderr.contains("panicked"), "{stderr}");
    assert!(
        out.stdout.is_empty(),
        "ucm {args:?} printed to stdout on error"
    );
    assert_eq!(
        stderr.trim_end().lines().count(),
        1,
        "not one line: {stderr}"
    );
    for n in needles {
        assert!(stderr.contains(n), "ucm {args:?}: '{n}' not in: {stderr}");
    }
}

fn floats(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(floats).collect(),
        Value::Number(n) => vec![n.as_f64().unwrap()],
        other => panic!("not a number: {other}"),
    }
}

#[test]
fn inspect_lists_links_joints_masses_and_chains() {
    let out = ucm(&["inspect", &model("panda.urdf")]);
    assert!(out.status.success());
    let s = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "panda_joint4",
        "revolute",
        "limits [-3.0718, -0.0698]",
        "4.970684",
        "panda_link0 -> panda_hand_tcp: 7 DOF",
    ] {
        assert!(s.contains(needle), "'{needle}' missing from:\n{s}");
    }
}

#[test]
fn kinematics_matches_the_pinocchio_fixtures() {
    for (fixture, urdf) in [
        ("panda.json", "panda.urdf"),
        ("ur5.json", "ur5.urdf"),
        ("planar2.json", "planar2.urdf"),
    ] {
        let path = root().join("ucm-kinematics/tests/fixtures").join(fixture);
        let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
            panic!(
                "fixture {} missing ({e}): run scripts/gen_fixtures.py",
                path.display()
            )
        });
        let fx: Value = serde_json::from_str(&text).unwrap();
        for s in fx["samples"].as_array().unwrap().iter().take(5) {
            let join = |v: &Value| {
                floats(v)
                    .iter()
                    .map(|x| format!("{x:e}"))
                    .collect::<Vec<_>>()
                    .join(",")
            };
            let (q, qd) = (join(&s["q"]), join(&s["qd"]));
            let out = ucm(&[
                "kinematics",
                &model(urdf),
                "--base",
                fx["base"].as_str().unwrap(),
                "--tip",
                fx["tip"].as_str().unwrap(),
                "--q",
                &q,
                "--qd",
                &qd,
                "--json",
            ]);
            assert!(
                out.status.success(),
                "{}",
                String::from_utf8_lossy(&out.stderr)
            );
            let stdout = String::from_utf8(out.stdout).unwrap();
            assert_eq!(
                stdout.trim_end().lines().count(),
                1,
                "exactly one JSON object"
            );
            let got: Value = serde_json::from_str(&stdout).unwrap();
            let order: Vec<usize> = [
                "\"joints\"",
                "\"position\"",
                "\"rotation\"",
                "\"jacobian\"",
                "\"mass_matrix\"",
                "\"gravity\"",
                "\"bias\"",
            ]
            .iter()
            .map(|k| stdout.find(k).unwrap())
            .collect();
            assert!(
                order.windows(2).all(|w| w[0] < w[1]),
                "field order: {stdout}"
            );
            assert_eq!(got["joints"], fx["joints"]);
            for key in [
                "position",
                "rotation",
                "jacobian",
                "mass_matrix",
                "gravity",
                "bias",
            ] {
                let (a, b) = (floats(&got[key]), floats(&s[key]));
                assert_eq!(a.len(), b.len(), "{fixture} {key}");
                let e = a
                    .iter()
                    .zip(&b)
                    .map(|(x, y)| (x - y).abs())
                    .fold(0.0, f64::max);
                assert!(e < 1e-9, "{fixture} {key}: error {e:e}");
            }
        }
    }
}

#[test]
fn qd_defaults_to_zero_so_bias_is_gravity() {
    let out = ucm(&[
        "kinematics",
        &model("ur5.urdf"),
        "--q",
        "0.1,-1.2,0.8,-0.4,1.1,0.3",
    ]);
    assert!(out.status.success());
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["bias"], v["gravity"]);
    assert_eq!(floats(&v["jacobian"]).len(), 36);
}

#[test]
fn bad_arguments_give_one_line_errors() {
    let p = model("planar2.urdf");
    fails_with(
        &["kinematics", &p, "--q", "0.1,abc"],
        &["--q", "value 2", "abc"],
    );
    fails_with(
        &["kinematics", &p, "--q", "0.1,nan"],
        &["--q", "not finite"],
    );
    fails_with(
        &["kinematics", &p, "--q", "0.1"],
        &["--q has 1 values", "shoulder, elbow"],
    );
    fails_with(
        &["kinematics", &p, "--q", "0.1,0.2", "--qd", "1,2,3"],
        &["--qd has 3 values"],
    );
    fails_with(
        &[
            "kinematics",
            &p,
            "--base",
            "nope",
            "--tip",
            "tool",
            "--q",
            "0,0",
        ],
        &["unknown link 'nope'"],
    );
    fails_with(
        &[
            "kinematics",
            &p,
            "--base",
            "link2",
            "--tip",
            "link1",
            "--q",
            "0,0",
        ],
        &["'link1' is not below base link 'link2'"],
    );
    fails_with(
        &["kinematics", "/nonexistent.urdf", "--q", "0"],
        &["/nonexistent.urdf"],
    );
    fails_with(
        &["kinematics", "/dev/zero", "--q", "0"],
        &["/dev/zero", "not a regular file"],
    );
    fails_with(&["inspect", "/"], &["not a regular file"]);
    // Command-line syntax errors (clap) are one line too.
    fails_with(&["kinematics", &p], &["--q"]);
    fails_with(&["frobnicate"], &["frobnicate"]);
    fails_with(&["inspect"], &["URDF"]);
}

#[test]
fn every_malformed_file_fails_cleanly() {
    let dir = root().join("ucm-kinematics/tests/malformed");
    let mut n = 0;
    for entry in std::fs::read_dir(&dir).expect("malformed corpus missing") {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().to_string();
        if !name.ends_with(".urdf") || name == "ok.urdf" || name == "nonunit_axis.urdf" {
            continue;
        }
        n += 1;
        let p = path.display().to_string();
        // --strict: the files that load under the loading policy (missing limit, triangle
        // inequality, inapplicable mimic) load with a warning, which --strict refuses.
        fails_with(
            &[
                "kinematics",
                &p,
                "--base",
                "base",
                "--tip",
                "tip",
                "--q",
                "0,0",
                "--strict",
            ],
            &[&name],
        );
        let out = ucm(&["inspect", &p]);
        assert_ne!(out.status.code(), Some(101), "inspect {name} panicked");
    }
    assert!(n >= 30);
}

#[test]
fn ok_file_of_the_corpus_works() {
    let p = root().join("ucm-kinematics/tests/malformed/ok.urdf");
    let out = ucm(&[
        "kinematics",
        &p.display().to_string(),
        "--base",
        "base",
        "--tip",
        "tip",
        "--q=-0.5,0.25",
        "--json",
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["joints"], serde_json::json!(["j1", "j2"]));
}
