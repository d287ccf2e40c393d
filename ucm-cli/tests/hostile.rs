//! The hostile inputs of issue 11 through the `ucm` command: each ends in a clean one-line
//! error (or a finite answer) in bounded time, and a failed write leaves no result file.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

/// Deadline of one `ucm` run (a hang is a failure, not a slow pass).
const DEADLINE: Duration = Duration::from_secs(120);

fn scratch(test: &str) -> PathBuf {
    let d = PathBuf::from(env!("CARGO_TARGET_TMPDIR"))
        .join("ucm-cli-hostile")
        .join(test);
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn run(cmd: &mut Command) -> Output {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn");
    let start = Instant::now();
    loop {
        if child.try_wait().expect("wait").is_some() {
            return child.wait_with_output().expect("output");
        }
        if start.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{cmd:?} hung (killed after {DEADLINE:?})");
        }
        std::thread::sleep(Duration::from_millis(5));
    }
}

fn ucm(args: &[&str]) -> Output {
    run(Command::new(env!("CARGO_BIN_EXE_ucm")).args(args))
}

/// Non-zero exit (not a panic), one short `ucm: error:` line on stderr, nothing on stdout;
/// returns the line.
#[track_caller]
fn rejects(out: Output) -> String {
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        !out.status.success(),
        "succeeded: {}",
        String::from_utf8_lossy(&out.stdout)
    );
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    let lines: Vec<&str> = stderr.trim_end().lines().collect();
    assert_eq!(lines.len(), 1, "{stderr:?}");
    assert!(
        lines[0].starts_with("ucm: error:") && lines[0].len() < 600,
        "{stderr}"
    );
    assert!(out.stdout.is_empty());
    stderr
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

const LINK: &str = r#"<inertial><mass value="1"/><inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial>"#;

/// A serial chain of `n` joints of `kind`, joint `i > 1` with `<mimic>` `extra(i)`.
fn chain(n: usize, kind: &str, extra: impl Fn(usize) -> String) -> String {
    let mut s = String::from(r#"<robot name="c"><link name="l0"/>"#);
    for i in 1..=n {
        s += &format!(
            r#"<link name="l{i}">{LINK}</link><joint name="j{i}" type="{kind}"><parent link="l{}"/><child link="l{i}"/><origin xyz="0 0 0.1"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>{}</joint>"#,
            i - 1,
            extra(i)
        );
    }
    s + "</robot>"
}

/// Case 1: nesting hidden in attribute values.
#[test]
fn nesting_in_attributes_is_a_depth_error() {
    let d = scratch("nesting");
    let n = 30_000;
    let f = write(
        &d,
        "d.urdf",
        &format!(
            r#"<robot name="r"><link name="base"/>{}{}</robot>"#,
            r#"<a x="/>">"#.repeat(n),
            "</a>".repeat(n)
        ),
    );
    let e = rejects(ucm(&["inspect", &f]));
    assert!(e.contains("nested deeper than"), "{e}");
}

/// Case 2: mimic products and coordinate ranges.
#[test]
fn mimic_products_and_coordinate_ranges_are_bounded() {
    let d = scratch("mimic");
    let f = write(
        &d,
        "m.urdf",
        &chain(40, "revolute", |i| {
            if i > 1 {
                format!(r#"<mimic joint="j{}" multiplier="1e9"/>"#, i - 1)
            } else {
                String::new()
            }
        }),
    );
    let e = rejects(ucm(&["kinematics", &f, "--q", "0"]));
    assert!(e.contains("mimic.multiplier"), "{e}");
    let f = write(
        &d,
        "one.urdf",
        &chain(2, "revolute", |i| {
            if i == 2 {
                r#"<mimic joint="j1" multiplier="1000"/>"#.into()
            } else {
                String::new()
            }
        }),
    );
    let ok = ucm(&["kinematics", &f, "--q", "0.5"]);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    assert!(!String::from_utf8_lossy(&ok.stdout).contains("null"));
    let e = rejects(ucm(&["kinematics", &f, "--q", "1e300"]));
    assert!(e.contains("joint 'j1': position"), "{e}");
    let p = write(&d, "p.urdf", &chain(1, "prismatic", |_| String::new()));
    rejects(ucm(&["kinematics", &p, "--q", "1e160"]));
    let e = rejects(ucm(&["kinematics", &p, "--q", "0", "--qd", "1e200"]));
    assert!(e.contains("velocity"), "{e}");
}

/// Case 3: a 9,999-joint chain is refused at once; a wrong-length `--q` on a long chain
/// gives a short message.
#[test]
fn long_chains_are_refused_with_short_messages() {
    let d = scratch("long");
    let f = write(
        &d,
        "long.urdf",
        &chain(9_999, "revolute", |_| String::new()),
    );
    let e = rejects(ucm(&["kinematics", &f, "--q", "0"]));
    assert!(
        e.contains("9999 actuated joints in the chain") && e.len() < 300,
        "{e}"
    );
    let f = write(&d, "500.urdf", &chain(500, "revolute", |_| String::new()));
    let e = rejects(ucm(&["kinematics", &f, "--q", "0,0"]));
    assert!(e.contains("(495 more)") && e.len() < 300, "{e}");
}

/// Case 4: `ucm identify` on a FIFO and on `/dev/zero`: refused at once (not regular files).
#[cfg(unix)]
#[test]
fn identify_refuses_fifos_and_devices() {
    let d = scratch("fifo");
    let fifo = d.join("log.csv");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .map(|s| s.success());
    if made.unwrap_or(false) {
        let e = rejects(ucm(&["identify", &fifo.display().to_string()]));
        assert!(e.contains("not a regular file"), "{e}");
    }
    let e = rejects(ucm(&["identify", "/dev/zero"]));
    assert!(e.contains("not a regular file"), "{e}");
    // A line longer than 64 KiB.
    let f = write(
        &d,
        "wide.csv",
        &format!("t,q0,tau0\n0,{},0\n", "1".repeat(70_000)),
    );
    let e = rejects(ucm(&["identify", &f]));
    assert!(e.contains("longer than the limit"), "{e}");
}

/// A 2-joint log of `tau = M qdd` with the constant matrix `m` (no friction), 10 s at 1 kHz.
fn coupled_log(m: [[f64; 2]; 2]) -> String {
    let mut s = String::from("t,q0,q1,tau0,tau1\n");
    for k in 0..10_000 {
        let t = k as f64 * 1e-3;
        let (w0, w1) = (2.0 * std::f64::consts::PI, 2.0 * std::f64::consts::PI * 1.7);
        let q = [0.3 * (w0 * t).sin(), 0.2 * (w1 * t).sin()];
        let qdd = [
            -0.3 * w0 * w0 * (w0 * t).sin(),
            -0.2 * w1 * w1 * (w1 * t).sin(),
        ];
        let tau = [
            m[0][0] * qdd[0] + m[0][1] * qdd[1],
            m[1][0] * qdd[0] + m[1][1] * qdd[1],
        ];
        s += &format!("{t},{},{},{},{}\n", q[0], q[1], tau[0], tau[1]);
    }
    s
}

/// Case 5: `--coupled` with an indefinite identified matrix (eigenvalues 3 and -1) is an
/// error and saves nothing; a positive-definite one reports its true smallest eigenvalue.
#[test]
fn coupled_inertia_must_be_positive_definite() {
    let d = scratch("coupled");
    let log = write(&d, "bad.csv", &coupled_log([[1.0, 2.0], [2.0, 1.0]]));
    let out = d.join("bad.model.json");
    let e = rejects(ucm(&[
        "identify",
        &log,
        "--coupled",
        "--out",
        &out.display().to_string(),
    ]));
    assert!(e.contains("not positive definite"), "{e}");
    assert!(!out.exists());
    // M = [[1, 0.6], [0.6, 1]]: diagonal 1, eigenvalues 0.4 and 1.6.
    let log = write(&d, "good.csv", &coupled_log([[1.0, 0.6], [0.6, 1.0]]));
    let out = d.join("good.model.json");
    let ok = ucm(&[
        "identify",
        &log,
        "--coupled",
        "--out",
        &out.display().to_string(),
    ]);
    let report = String::from_utf8_lossy(&ok.stdout);
    assert!(
        ok.status.success(),
        "{}",
        String::from_utf8_lossy(&ok.stderr)
    );
    let eig: f64 = report
        .split("smallest eigenvalue of A_n ")
        .nth(1)
        .and_then(|s| s.split([' ', '\n', ';', ',']).next())
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("no eigenvalue in {report}"));
    assert!((eig - 0.4).abs() < 0.02, "{eig}");
    assert!(ucm_ident::IdentifiedModel::load(&out).is_ok());
}

/// Case 7: `ucm simulate --out` when the disk fills up (a file-size limit, `ulimit -f`, with
/// SIGXFSZ ignored so that the write fails with EFBIG): an error, and no result file left.
#[cfg(unix)]
#[test]
fn failed_writes_leave_no_result_file() {
    let d = scratch("full");
    let out = d.join("out");
    let script = format!(
        "trap '' XFSZ; ulimit -f 64; exec '{}' simulate exp1 --duration 1 --out '{}'",
        env!("CARGO_BIN_EXE_ucm"),
        out.display()
    );
    let res = run(Command::new("sh").arg("-c").arg(&script));
    let stderr = String::from_utf8_lossy(&res.stderr);
    assert!(!res.status.success(), "the write should fail: {stderr}");
    assert!(stderr.starts_with("ucm: error:"), "{stderr}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .map(|r| r.map(|e| e.unwrap().file_name()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "files left behind: {left:?}");
}

/// The policy in the CLI: warnings one per line in `ucm inspect`, `--strict` refuses them.
#[test]
fn inspect_prints_warnings_and_strict_refuses_them() {
    let d = scratch("strict");
    let f = write(
        &d,
        "w.urdf",
        &chain(2, "revolute", |_| String::new()).replace(
            r#"<limit lower="-1" upper="1" effort="1" velocity="1"/>"#,
            "",
        ),
    );
    let out = ucm(&["inspect", &f]);
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    let warnings: Vec<&str> = text
        .lines()
        .filter(|l| l.starts_with("warning: "))
        .collect();
    assert_eq!(warnings.len(), 2, "{text}");
    assert!(warnings[0].contains("joint 'j1'") && warnings[0].contains("without <limit>"));
    let e = rejects(ucm(&["inspect", &f, "--strict"]));
    assert!(
        e.contains("strict: joint 'j1'") && e.contains("1 more"),
        "{e}"
    );
    rejects(ucm(&["kinematics", &f, "--q", "0,0", "--strict"]));
    assert!(ucm(&["kinematics", &f, "--q", "0,0"]).status.success());
}
