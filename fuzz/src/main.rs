//! `ucm-fuzz`: a deterministic mutation fuzzer for `UrdfModel::from_str`, `SerialChain`,
//! FK + Jacobian and `ChainDynamics` (the mass matrix), on the stable toolchain.
//!
//! ```text
//! cargo run --release -- [--seconds N] [--seed S] [--timeout-ms T] [--corpus DIR]... [--out DIR]
//! cargo run --release -- --replay FILE...
//! ```
//!
//! The seed corpus is every file in the directories given (default: the malformed corpus
//! of `ucm-kinematics/tests/malformed/` with its `generated/` folder and the shipped models
//! of `ucm-robots/models/`). Each iteration picks a corpus entry, applies 1-8 byte or
//! token mutations (or splices two entries) and runs the target. A panic is caught
//! (`catch_unwind`), its input saved to `OUT/crash-N.urdf` and counted; an input that
//! runs longer than the time limit is saved to `OUT/hang.urdf` by a watchdog thread, which
//! then ends the process (a stuck call cannot be interrupted). Inputs that reach a new
//! outcome (the error variant, or the number of chains and DOF of an accepted model) join
//! the corpus, so the run drifts towards the validator's less-visited branches. Same seed,
//! same inputs.

use std::collections::HashSet;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use nalgebra::DMatrix;
use ucm_kinematics::{ChainDynamics, SerialChain, UrdfModel};

/// A small PCG32 (O'Neill), so that a run is reproducible from its seed.
struct Rng(u64);

impl Rng {
    fn next_u32(&mut self) -> u32 {
        let old = self.0;
        self.0 = old
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        let xorshifted = (((old >> 18) ^ old) >> 27) as u32;
        let rot = (old >> 59) as u32;
        xorshifted.rotate_right(rot)
    }
    fn below(&mut self, n: usize) -> usize {
        if n == 0 {
            0
        } else {
            (self.next_u32() as usize) % n
        }
    }
    fn f64(&mut self) -> f64 {
        self.next_u32() as f64 / u32::MAX as f64
    }
}

/// Tokens a URDF mutation inserts or substitutes: tags, attributes, and numbers at the
/// edges of what the validator checks.
const TOKENS: &[&str] = &[
    "<robot name=\"r\">",
    "</robot>",
    "<link name=\"",
    "\"/>",
    "</link>",
    "<joint name=\"",
    "\" type=\"",
    "revolute",
    "continuous",
    "prismatic",
    "fixed",
    "floating",
    "planar",
    "spherical",
    "</joint>",
    "<parent link=\"",
    "<child link=\"",
    "<origin xyz=\"",
    "\" rpy=\"",
    "<axis xyz=\"",
    "<limit lower=\"",
    "\" upper=\"",
    "\" effort=\"",
    "\" velocity=\"",
    "<inertial>",
    "</inertial>",
    "<mass value=\"",
    "<inertia ixx=\"",
    "\" ixy=\"",
    "\" ixz=\"",
    "\" iyy=\"",
    "\" iyz=\"",
    "\" izz=\"",
    "<mimic joint=\"",
    "\" multiplier=\"",
    "\" offset=\"",
    "<dynamics damping=\"",
    "\" friction=\"",
    "<safety_controller k_velocity=\"",
    "<visual>",
    "</visual>",
    "<collision>",
    "<geometry><box size=\"1 1 1\"/></geometry>",
    "<![CDATA[",
    "]]>",
    "<!--",
    "-->",
    "<!DOCTYPE r [<!ENTITY a \"b\">]>",
    "&amp;",
    "&a;",
    "<?xml version=\"1.0\"?>",
    "0",
    "1",
    "-1",
    "0.0",
    "1e308",
    "-1e308",
    "1e-320",
    "NaN",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "0 0 1",
    "0 0 0",
    "1 0",
    "1 2 3 4",
    "3.14159",
    "-0",
    "+1",
    "1.",
    ".5",
    "18446744073709551616",
    " ",
    "\"",
    "<",
    ">",
    "/",
    "=",
    "base",
    "tip",
    "link1",
    "j1",
    "\u{0}",
    "\u{feff}",
    "é",
    "\u{1F600}",
];

/// Byte values worth inserting.
const BYTES: &[u8] = b"<>/=\"' \n\t\r&;!?-.0123456789eE+abcxyz\0\xff";

fn mutate(rng: &mut Rng, corpus: &[Vec<u8>], input: &mut Vec<u8>) {
    let rounds = 1 + rng.below(8);
    for _ in 0..rounds {
        let len = input.len();
        let pos = rng.below(len + 1);
        match rng.below(10) {
            // Flip a bit.
            0 if len > 0 => {
                let i = rng.below(len);
                input[i] ^= 1 << rng.below(8);
            }
            // Replace a byte.
            1 if len > 0 => {
                let i = rng.below(len);
                input[i] = BYTES[rng.below(BYTES.len())];
            }
            // Insert a byte.
            2 => input.insert(pos, BYTES[rng.below(BYTES.len())]),
            // Delete a range.
            3 if len > 0 => {
                let n = 1 + rng.below(16.min(len - pos.min(len - 1)));
                let start = pos.min(len - 1);
                let end = (start + n).min(len);
                input.drain(start..end);
            }
            // Insert a token.
            4 | 5 => {
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                input.splice(pos..pos, t.iter().copied());
            }
            // Replace a number or word (a run of non-delimiters) by a token.
            6 if len > 0 => {
                let i = rng.below(len);
                let delim = |b: u8| b" \"<>=/\n\t".contains(&b);
                let mut s = i;
                while s > 0 && !delim(input[s - 1]) {
                    s -= 1;
                }
                let mut e = i;
                while e < len && !delim(input[e]) {
                    e += 1;
                }
                let t = TOKENS[rng.below(TOKENS.len())].as_bytes();
                input.splice(s..e, t.iter().copied());
            }
            // Duplicate a range (repeats elements: duplicate names, deep nesting).
            7 if len > 0 => {
                let start = rng.below(len);
                let n = 1 + rng.below((len - start).min(256));
                let chunk: Vec<u8> = input[start..start + n].to_vec();
                let at = rng.below(input.len() + 1);
                input.splice(at..at, chunk);
            }
            // Splice a range of another corpus entry.
            8 => {
                let other = &corpus[rng.below(corpus.len())];
                if !other.is_empty() {
                    let start = rng.below(other.len());
                    let n = 1 + rng.below((other.len() - start).min(512));
                    input.splice(pos..pos, other[start..start + n].iter().copied());
                }
            }
            // Truncate.
            _ if len > 0 => input.truncate(pos),
            _ => {}
        }
    }
    input.truncate(1 << 20);
}

/// The target. Returns a label of the outcome (for corpus growth).
fn target(data: &[u8], rng_seed: u64) -> String {
    let Ok(text) = std::str::from_utf8(data) else {
        // The loader takes `&str`; the CLI reads bytes and rejects non-UTF-8 first. Run the
        // lossy text too so that byte mutations still reach the parser.
        let lossy = String::from_utf8_lossy(data).into_owned();
        return format!("utf8:{}", target(lossy.as_bytes(), rng_seed));
    };
    let model = match UrdfModel::from_str(text) {
        Ok(m) => m,
        Err(e) => {
            let s = format!("{e:?}");
            return format!("err:{}", s.split(['(', ' ', '{']).next().unwrap_or(""));
        }
    };
    let mut rng = Rng(rng_seed | 1);
    let root = model.links()[model.root()].name.clone();
    let mut label = format!("ok:{}", model.joints().len().min(8));
    for leaf in model.leaves() {
        let tip = model.links()[leaf].name.clone();
        let chain = match SerialChain::new(&model, &root, &tip) {
            Ok(c) => c,
            Err(e) => {
                label.push_str(&format!(
                    ":chainerr:{}",
                    format!("{e:?}").split(['(', ' ', '{']).next().unwrap_or("")
                ));
                continue;
            }
        };
        let n = chain.dof();
        label.push_str(&format!(":dof{}", n.min(8)));
        let mut jac = DMatrix::zeros(6, n);
        let mut q = vec![0.0; n];
        let _ = chain.forward(&q, &mut jac);
        for v in q.iter_mut() {
            *v = (rng.f64() * 2.0 - 1.0) * 4.0;
        }
        let f = chain.forward(&q, &mut jac);
        let _ = chain.pose(&q);
        // A finite q and a model validated as finite should give finite output.
        if !f.translation.vector.iter().all(|v| v.is_finite()) || !jac.iter().all(|v| v.is_finite())
        {
            label.push_str(":nonfinite-fk");
        }
        match ChainDynamics::new(&model, &chain) {
            Ok(dynamics) => {
                let mut dynamics_data = dynamics.new_data();
                let mut a = DMatrix::zeros(n, n);
                dynamics.mass_matrix(&mut dynamics_data, &q, &mut a);
                let mut tau = vec![0.0; n];
                dynamics.gravity_torque(&mut dynamics_data, &q, &mut tau);
                let qd = vec![0.5; n];
                dynamics.bias(&mut dynamics_data, &q, &qd, &mut tau);
                if !a.iter().all(|v| v.is_finite()) {
                    label.push_str(":nonfinite-m");
                }
            }
            Err(e) => label.push_str(&format!(
                ":dynerr:{}",
                format!("{e:?}").split(['(', ' ', '{']).next().unwrap_or("")
            )),
        }
    }
    label
}

fn read_corpus(dirs: &[PathBuf]) -> Vec<Vec<u8>> {
    let mut out = Vec::new();
    for d in dirs {
        let mut entries: Vec<PathBuf> = match std::fs::read_dir(d) {
            Ok(r) => r.filter_map(|e| e.ok().map(|e| e.path())).collect(),
            Err(e) => {
                eprintln!("ucm-fuzz: cannot read {}: {e}", d.display());
                continue;
            }
        };
        entries.sort();
        for p in entries {
            if p.is_file()
                && p.extension().is_some_and(|e| e == "urdf")
                && let Ok(b) = std::fs::read(&p)
            {
                out.push(b);
            }
        }
    }
    out
}

fn main() {
    let mut args = std::env::args().skip(1);
    let here = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut seconds = 60u64;
    let mut seed = 1u64;
    let mut timeout_ms = 2000u64;
    let mut dirs: Vec<PathBuf> = Vec::new();
    let mut out = here.join("artifacts");
    let mut replay: Vec<PathBuf> = Vec::new();
    while let Some(a) = args.next() {
        let mut val = || args.next().expect("option needs a value");
        match a.as_str() {
            "--seconds" => seconds = val().parse().expect("seconds"),
            "--seed" => seed = val().parse().expect("seed"),
            "--timeout-ms" => timeout_ms = val().parse().expect("timeout"),
            "--corpus" => dirs.push(PathBuf::from(val())),
            "--out" => out = PathBuf::from(val()),
            "--replay" => replay.push(PathBuf::from(val())),
            other => {
                eprintln!("ucm-fuzz: unknown option {other}");
                std::process::exit(2);
            }
        }
    }
    if !replay.is_empty() {
        for p in replay {
            let data = std::fs::read(&p).expect("read");
            let t0 = Instant::now();
            let r = catch_unwind(|| target(&data, 1));
            println!(
                "{}: {:?} in {:?}",
                p.display(),
                r.map_err(|_| "PANIC"),
                t0.elapsed()
            );
        }
        return;
    }
    if dirs.is_empty() {
        dirs.push(here.join("../ucm-kinematics/tests/malformed"));
        dirs.push(here.join("../ucm-kinematics/tests/malformed/generated"));
        dirs.push(here.join("../ucm-robots/models"));
    }
    let all = read_corpus(&dirs);
    assert!(!all.is_empty(), "empty seed corpus");
    let seeds = all.len();
    // Every seed runs once as it is; the multi-megabyte ones (size-limit tests) are not
    // mutated, so that an execution stays in the millisecond range.
    let mut corpus: Vec<Vec<u8>> = all
        .iter()
        .filter(|s| s.len() < 256 * 1024)
        .cloned()
        .collect();
    std::fs::create_dir_all(&out).expect("create output directory");
    std::panic::set_hook(Box::new(|_| {}));

    // Watchdog: the main loop bumps `beat` after each input and keeps the current input in
    // `current`; if `beat` stalls for the time limit, the input is saved and the run ends.
    let beat = Arc::new(AtomicU64::new(0));
    let current: Arc<Mutex<Vec<u8>>> = Arc::new(Mutex::new(Vec::new()));
    {
        let (beat, current, out) = (beat.clone(), current.clone(), out.clone());
        std::thread::spawn(move || {
            let mut last = u64::MAX;
            let mut since = Instant::now();
            loop {
                std::thread::sleep(Duration::from_millis(50));
                let b = beat.load(Ordering::Relaxed);
                if b != last {
                    last = b;
                    since = Instant::now();
                } else if since.elapsed() > Duration::from_millis(timeout_ms) {
                    let data = current.lock().map(|g| g.clone()).unwrap_or_default();
                    let p = out.join("hang.urdf");
                    let _ = std::fs::write(&p, &data);
                    eprintln!(
                        "ucm-fuzz: HANG (> {timeout_ms} ms) after {b} execs; input in {}",
                        p.display()
                    );
                    std::process::exit(3);
                }
            }
        });
    }

    let mut rng = Rng(seed.wrapping_mul(0x9E3779B97F4A7C15) | 1);
    let mut seen: HashSet<String> = HashSet::new();
    let mut crashes = 0u64;
    let mut nonfinite = 0u64;
    let mut nonfinite_kinds: std::collections::BTreeMap<String, u64> = Default::default();
    let mut slowest = Duration::ZERO;
    let start = Instant::now();
    let deadline = Duration::from_secs(seconds);
    let mut execs = 0u64;
    let mut next_report = Duration::from_secs(30);
    // Seeds first, unmutated.
    let mut queue: Vec<Vec<u8>> = all;
    while start.elapsed() < deadline {
        let input = if let Some(s) = queue.pop() {
            s
        } else {
            let mut x = if rng.below(20) == 0 {
                Vec::new()
            } else {
                corpus[rng.below(corpus.len())].clone()
            };
            mutate(&mut rng, &corpus, &mut x);
            x
        };
        if let Ok(mut g) = current.lock() {
            g.clear();
            g.extend_from_slice(&input);
        }
        let t0 = Instant::now();
        let r = catch_unwind(AssertUnwindSafe(|| target(&input, execs)));
        slowest = slowest.max(t0.elapsed());
        execs += 1;
        beat.store(execs, Ordering::Relaxed);
        match r {
            Ok(label) => {
                if label.contains("nonfinite") {
                    // Finite, validated input with non-finite output: saved (the first few of
                    // each kind) and counted, not fed back into the corpus.
                    nonfinite += 1;
                    let kind = if label.contains("nonfinite-fk") {
                        "nonfinite-fk"
                    } else {
                        "nonfinite-m"
                    }
                    .to_owned();
                    let n = nonfinite_kinds.entry(kind.clone()).or_insert(0);
                    *n += 1;
                    if *n <= 5 {
                        let p = out.join(format!("{kind}-{n}.urdf"));
                        let _ = std::fs::write(&p, &input);
                        eprintln!(
                            "ucm-fuzz: non-finite output ({label}); input in {}",
                            p.display()
                        );
                    }
                } else if seen.insert(label) && corpus.len() < 4096 && input.len() < 64 * 1024 {
                    corpus.push(input);
                }
            }
            Err(_) => {
                let p = out.join(format!("crash-{crashes}.urdf"));
                let _ = std::fs::write(&p, &input);
                eprintln!("ucm-fuzz: PANIC; input in {}", p.display());
                crashes += 1;
            }
        }
        if start.elapsed() > next_report {
            next_report += Duration::from_secs(30);
            eprintln!(
                "ucm-fuzz: {:>4.0} s {execs} execs ({:.0}/s) corpus {} outcomes {} panics {crashes} non-finite {nonfinite}",
                start.elapsed().as_secs_f64(),
                execs as f64 / start.elapsed().as_secs_f64(),
                corpus.len(),
                seen.len()
            );
        }
    }
    let secs = start.elapsed().as_secs_f64();
    println!(
        "ucm-fuzz: seed {seed}, {secs:.0} s, {execs} execs ({:.0}/s), {seeds} seeds, corpus {}, {} distinct outcomes, slowest input {:.1} ms, panics {crashes}, hangs 0, non-finite outputs {nonfinite} {nonfinite_kinds:?}",
        execs as f64 / secs,
        corpus.len(),
        seen.len(),
        slowest.as_secs_f64() * 1e3
    );
    if crashes > 0 {
        std::process::exit(1);
    }
}
