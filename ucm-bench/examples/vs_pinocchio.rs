//! ucm's side of `scripts/bench_pinocchio.sh`: reads the JSON the Pinocchio program wrote
//! (its timings, the random states it was timed on, and its results on them), checks that
//! ucm agrees on every state to 1e-9, times ucm's CRBA, RNEA and FK + Jacobian on the same
//! states in the same way (one warm-up pass, then batches of one call per state, the median
//! of the batch means), times the whole Panda tick with `A_n(q)`, and prints the ratios.
//!
//! `cargo run --release -p ucm-bench --example vs_pinocchio -- PINOCCHIO.json [BATCHES [ONLY]]`
//!
//! With `ONLY` (`crba`, `rnea`, `jacobian`, `tick` or `pantograph`) it just runs that algorithm `BATCHES`
//! times over the states (one tick per state for `tick`) and prints nothing else: for
//! callgrind instruction counts, as the Pinocchio program's own `only` argument.
//!
//! Exit status 1 if an agreement check fails.

use std::process::ExitCode;

use serde_json::Value;
use ucm_bench::{
    PandaCrba, PandaFkJacobian, PandaRnea, PandaTick, PantographTick, States, Workload, median_ns,
};

const TOL: f64 = 1e-9;

fn flat(v: &Value) -> Vec<f64> {
    match v {
        Value::Array(a) => a.iter().flat_map(flat).collect(),
        Value::Number(x) => vec![x.as_f64().expect("number")],
        _ => panic!("unexpected JSON value {v}"),
    }
}

fn max_diff(a: impl IntoIterator<Item = f64>, b: &[f64]) -> f64 {
    a.into_iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

fn main() -> ExitCode {
    let mut args = std::env::args().skip(1);
    let Some(path) = args.next() else {
        eprintln!("usage: vs_pinocchio PINOCCHIO.json [BATCHES]");
        return ExitCode::from(2);
    };
    let batches: usize = args.next().map_or(31, |b| b.parse().expect("BATCHES"));
    let only = args.next();
    let text = std::fs::read_to_string(&path).expect("read the Pinocchio JSON");
    let pin: Value = serde_json::from_str(&text).expect("Pinocchio JSON");
    let n = pin["nv"].as_u64().expect("nv") as usize;
    assert_eq!(n, 7, "the Panda chain has 7 joints");
    let samples = pin["samples"].as_array().expect("samples");
    let field = |k: &str| -> Vec<f64> { samples.iter().flat_map(|s| flat(&s[k])).collect() };
    let states = States::from_rows(n, field("q"), field("qd"), field("qdd"));
    let count = states.len();

    let mut crba = PandaCrba::new(states.clone());
    let mut rnea = PandaRnea::new(states.clone());
    let mut fkj = PandaFkJacobian::new(states);
    if let Some(only) = only {
        let mut tick = PandaTick::model();
        let mut pantograph = PantographTick::new();
        let w: &mut dyn Workload = match only.as_str() {
            "crba" => &mut crba,
            "rnea" => &mut rnea,
            "jacobian" => &mut fkj,
            "tick" => &mut tick,
            "pantograph" => &mut pantograph,
            _ => {
                eprintln!("unknown algorithm {only}");
                return ExitCode::from(2);
            }
        };
        for k in 0..batches * count {
            w.run(k);
        }
        println!("{}", crba.sink + rnea.sink + fkj.sink);
        return ExitCode::SUCCESS;
    }

    // Agreement on every state.
    let (mut e_m, mut e_tau, mut e_j, mut e_p) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for (k, s) in samples.iter().enumerate() {
        crba.run(k);
        rnea.run(k);
        fkj.run(k);
        // Pinocchio's rows are row-major; nalgebra's storage is column-major.
        let m = crba.last();
        e_m = e_m.max(max_diff(
            (0..n)
                .flat_map(|r| (0..n).map(move |c| (r, c)))
                .map(|(r, c)| m[(r, c)]),
            &flat(&s["mass_matrix"]),
        ));
        e_tau = e_tau.max(max_diff(rnea.last().iter().copied(), &flat(&s["tau"])));
        let (p, j) = fkj.last();
        e_p = e_p.max(max_diff(p, &flat(&s["position"])));
        e_j = e_j.max(max_diff(
            (0..6)
                .flat_map(|r| (0..n).map(move |c| (r, c)))
                .map(|(r, c)| j[(r, c)]),
            &flat(&s["jacobian"]),
        ));
    }
    let agree = [e_m, e_tau, e_j, e_p].iter().all(|e| *e <= TOL);

    let t_crba = median_ns(&mut crba, count, batches, count);
    let t_rnea = median_ns(&mut rnea, count, batches, count);
    let t_fkj = median_ns(&mut fkj, count, batches, count);
    let t_tick = median_ns(&mut PandaTick::model(), 2_000, batches, 2_000);
    let t_pan = median_ns(&mut PantographTick::new(), 2_000, batches, 2_000);
    std::hint::black_box((crba.sink, rnea.sink, fkj.sink));

    let p_local = pin["crba_local_ns"].as_f64().expect("crba_local_ns");
    let p_world = pin["crba_world_ns"].as_f64().expect("crba_world_ns");
    let p_crba = p_local.min(p_world);
    let p_rnea = pin["rnea_ns"].as_f64().expect("rnea_ns");
    let p_jac = pin["frame_jacobian_ns"]
        .as_f64()
        .expect("frame_jacobian_ns");
    println!(
        "Pinocchio {} vs ucm, Panda panda_link0 -> panda_link8, {count} random states, \
         median of {batches} batch means",
        pin["pinocchio"].as_str().unwrap_or("?")
    );
    println!("| | Pinocchio | ucm | ucm / Pinocchio | target |");
    println!("|---|---:|---:|---:|---|");
    println!(
        "| CRBA `A(q)` | {p_crba:.0} ns (LOCAL {p_local:.0}, WORLD {p_world:.0}) | {t_crba:.0} ns \
         | {:.2} | ≤ 1.0 |",
        t_crba / p_crba
    );
    println!(
        "| RNEA `τ(q, q̇, q̈)` | {p_rnea:.0} ns | {t_rnea:.0} ns | {:.2} | ≤ 1.0 |",
        t_rnea / p_rnea
    );
    println!(
        "| frame Jacobian (FK + J) | {p_jac:.0} ns | {t_fkj:.0} ns | {:.2} | |",
        t_fkj / p_jac
    );
    println!(
        "| whole Panda tick with `A_n(q)` vs Pinocchio CRBA + frame Jacobian | {:.0} ns | \
         {t_tick:.0} ns | {:.2} | ≤ 1.5 (moonshot 1.0) |",
        p_crba + p_jac,
        t_tick / (p_crba + p_jac)
    );
    println!("| pantograph tick | | {t_pan:.0} ns | | ≤ 200 ns |");
    println!(
        "agreement over {count} states (max |ucm − Pinocchio|): A {e_m:.1e}, τ {e_tau:.1e}, \
         J {e_j:.1e}, position {e_p:.1e} (tolerance {TOL:.0e}): {}",
        if agree { "ok" } else { "FAILED" }
    );
    if agree {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    }
}
