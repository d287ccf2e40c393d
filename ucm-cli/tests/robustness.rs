//! `ucm` answers every bad file or argument with a non-zero exit and a one-line
//! `ucm: error: ...` on standard error: never a panic trace, never a hang.
//!
//! Files: a directory, an empty file, binary garbage, a file over the size limit, `/dev/null`,
//! a nonexistent path, a FIFO with no writer, invalid UTF-8, for `inspect` and `kinematics`.
//! Arguments of `simulate`: unknown scenario, NaN / inf / negative values, out-of-range
//! jitter and drop rate, flags the arm scenarios do not support.

use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Deadline of one `ucm` run. A simulation of the default 4 s takes well under a second in
/// an optimised build; an error should be immediate.
const DEADLINE: Duration = Duration::from_secs(60);

/// A scratch directory per test (tests run in parallel).
fn scratch_for(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("ucm-cli-robustness")
        .join(test);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn model(name: &str) -> String {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../ucm-robots/models")
        .join(name)
        .display()
        .to_string()
}

/// Spawns `ucm args...` and waits with a deadline; kills it and fails the test on a hang.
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
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("ucm {args:?} hung (killed after {DEADLINE:?})");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Non-zero exit, one line on stderr starting `ucm: error:`, no panic, nothing on stdout.
#[track_caller]
fn rejects(args: &[&str]) -> String {
    let out = ucm(args);
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        !out.status.success(),
        "ucm {args:?} succeeded; stdout: {stdout}"
    );
    assert_ne!(
        out.status.code(),
        Some(101),
        "ucm {args:?} panicked: {stderr}"
    );
    assert!(
        !stderr.contains("panicked") && !stdout.contains("panicked"),
        "ucm {args:?}: {stderr}"
    );
    assert!(
        !stderr.contains("internal error"),
        "ucm {args:?} hit the panic hook: {stderr}"
    );
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert_eq!(
        lines.len(),
        1,
        "ucm {args:?}: stderr is not one line: {stderr:?}"
    );
    assert!(
        lines[0].starts_with("ucm: error:"),
        "ucm {args:?}: stderr {stderr:?}"
    );
    assert!(
        lines[0].len() < 400,
        "ucm {args:?}: error too long: {}",
        lines[0]
    );
    assert!(
        stdout.is_empty(),
        "ucm {args:?} printed to stdout: {stdout}"
    );
    stderr
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> String {
    let p = dir.join(name);
    std::fs::File::create(&p).unwrap().write_all(bytes).unwrap();
    p.display().to_string()
}

/// Every bad file, for both file-reading subcommands.
fn bad_files(test: &str) -> Vec<String> {
    let scratch = scratch_for(test);
    let dir = scratch.join("a_directory");
    std::fs::create_dir_all(&dir).unwrap();
    // Deterministic garbage (an LCG), with NULs and invalid UTF-8.
    let mut x: u32 = 12345;
    let garbage: Vec<u8> = (0..4096)
        .map(|_| {
            x = x.wrapping_mul(1_103_515_245).wrapping_add(12345);
            (x >> 16) as u8
        })
        .collect();
    // Over the 16 MiB limit: a sparse file, so it costs no disk.
    let huge = scratch.join("huge.urdf");
    let f = std::fs::File::create(&huge).unwrap();
    f.set_len(17 * 1024 * 1024).unwrap();
    // A loadable prefix followed by a huge tail of spaces is still over the limit.
    let mut bad_utf8 = b"<robot name=\"r\"><link name=\"".to_vec();
    bad_utf8.extend_from_slice(&[0xff, 0xfe, 0xc3]);
    bad_utf8.extend_from_slice(b"\"/></robot>");
    vec![
        dir.display().to_string(),
        write(&scratch, "empty.urdf", b""),
        write(&scratch, "garbage.urdf", &garbage),
        huge.display().to_string(),
        "/dev/null".to_owned(),
        scratch.join("does_not_exist.urdf").display().to_string(),
        write(&scratch, "bad_utf8.urdf", &bad_utf8),
        write(
            &scratch,
            "truncated.urdf",
            b"<robot name=\"r\"><link name=\"a\"/><joint name=\"j\" type=\"revol",
        ),
        write(&scratch, "only_xml_decl.urdf", b"<?xml version=\"1.0\"?>"),
        "".to_owned(),
    ]
}

#[test]
fn inspect_rejects_bad_files() {
    for f in bad_files("inspect") {
        rejects(&["inspect", &f]);
    }
}

#[test]
fn kinematics_rejects_bad_files() {
    for f in bad_files("kinematics") {
        rejects(&["kinematics", &f, "--q", "0"]);
    }
}

/// A FIFO with no writer would block a plain `open` + `read` forever: `ucm` must refuse it
/// (it is not a regular file), not hang.
#[cfg(unix)]
#[test]
fn a_fifo_does_not_hang() {
    let p = scratch_for("fifo").join("fifo.urdf");
    let _ = std::fs::remove_file(&p);
    let ok = Command::new("mkfifo")
        .arg(&p)
        .status()
        .map(|s| s.success())
        .unwrap_or(false);
    if !ok {
        eprintln!("mkfifo unavailable; skipped");
        return;
    }
    let s = p.display().to_string();
    rejects(&["inspect", &s]);
    rejects(&["kinematics", &s, "--q", "0"]);
}

#[test]
fn kinematics_rejects_bad_q() {
    let p = model("planar2.urdf");
    for q in [
        "", "nan,0", "inf,0", "0,-inf", "1e999,0", "0", "0,0,0", "a,b", "0,,0", "0;0",
    ] {
        rejects(&["kinematics", &p, "--q", q]);
    }
    rejects(&["kinematics", &p, "--q", "0,0", "--qd", "nan,0"]);
    rejects(&["kinematics", &p, "--q", "0,0", "--tip", "no_such_link"]);
    rejects(&["kinematics", &p, "--q", "0,0", "--base", "no_such_link"]);
    rejects(&["kinematics", &p]);
}

#[test]
fn simulate_rejects_unknown_scenarios_and_flags() {
    rejects(&["simulate", "exp4"]);
    rejects(&["simulate", ""]);
    rejects(&["simulate"]);
    rejects(&["simulate", "exp1", "--no-such-flag"]);
    rejects(&["simulate", "exp1", "--force-source", "magic"]);
    rejects(&["simulate", "exp1", "--torque-limit", "huge"]);
}

#[test]
fn simulate_rejects_non_finite_values() {
    for flag in [
        "--inertia-scale",
        "--stiffness",
        "--damping",
        "--jitter",
        "--drop-rate",
        "--encoder-lines",
        "--ft-noise",
        "--duration",
    ] {
        for v in ["nan", "NaN", "inf", "-inf", "1e999", "abc", ""] {
            rejects(&["simulate", "exp1", flag, v]);
        }
    }
    rejects(&["simulate", "exp1", "--initial-offset", "nan", "0"]);
    rejects(&["simulate", "exp1", "--initial-offset", "0", "inf"]);
    rejects(&["simulate", "exp1", "--initial-offset", "0"]);
}

#[test]
fn simulate_rejects_out_of_range_values() {
    for (flag, v) in [
        ("--inertia-scale", "0"),
        ("--inertia-scale=-1", ""),
        ("--jitter=-0.1", ""),
        ("--jitter", "0.95"),
        ("--jitter", "5"),
        ("--drop-rate=-0.1", ""),
        ("--drop-rate", "1"),
        ("--drop-rate", "0.95"),
        ("--encoder-lines", "0"),
        ("--encoder-lines=-10", ""),
        ("--encoder-lines", "0.5"),
        ("--ft-noise=-0.05", ""),
        ("--inertia-scale", "1e-300"),
        ("--encoder-lines", "1e308"),
        ("--ft-noise", "1e308"),
        ("--friction-scale=-1", ""),
        ("--preset", "nonsense"),
        ("--duration", "0"),
        ("--duration=-1", ""),
        ("--duration", "1e9"),
        ("--delay-ticks", "-1"),
        ("--delay-ticks", "1000000"),
        ("--delay-ticks", "1.5"),
        ("--seed", "-1"),
    ] {
        // `--flag=-1` (an empty second element): the value reaches the range check instead
        // of clap's "unexpected argument '-1'".
        if v.is_empty() {
            rejects(&["simulate", "exp1", flag]);
        } else {
            rejects(&["simulate", "exp1", flag, v]);
        }
    }
    // An initial position outside the workspace.
    rejects(&["simulate", "exp1", "--initial-offset", "1", "1"]);
    // The value is echoed as the user wrote it, not as 300 digits.
    for (flag, v) in [
        ("--inertia-scale", "1e-300"),
        ("--encoder-lines", "1e308"),
        ("--ft-noise", "1e308"),
    ] {
        let err = rejects(&["simulate", "exp1", flag, v]);
        assert!(
            err.contains(&format!("got {v}")) && err.len() < 200,
            "{err}"
        );
    }
}

/// Negative stiffness and damping are not physical environments: a pulling spring or a
/// damper that injects energy.
#[test]
fn simulate_rejects_negative_environment() {
    rejects(&["simulate", "exp1", "--stiffness=-5000"]);
    rejects(&["simulate", "exp1", "--damping=-17"]);
    rejects(&["simulate", "exp1", "--stiffness", "-5000"]);
}

#[test]
fn simulate_rejects_pantograph_flags_for_arm_scenarios() {
    for s in ["planar2_wall", "panda_table", "ur5_wall"] {
        for extra in [
            &["--stiffness", "5000"][..],
            &["--inertia-scale", "2"],
            &["--delay-ticks", "1"],
            &["--jitter", "0.1"],
            &["--drop-rate", "0.1"],
            &["--torque-limit", "continuous"],
            &["--duration", "1"],
            &["--table1"],
            &["--force-source", "rfob"],
            &["--initial-offset", "0", "0"],
        ] {
            let mut args = vec!["simulate", s];
            args.extend_from_slice(extra);
            rejects(&args);
        }
    }
}

#[test]
fn simulate_out_to_an_unwritable_place_fails_cleanly() {
    let file = write(&scratch_for("out"), "not_a_dir", b"x");
    rejects(&[
        "simulate",
        "exp1",
        "--duration",
        "0.01",
        "--out",
        &Path::new(&file).join("sub").display().to_string(),
    ]);
}
