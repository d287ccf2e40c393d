//! Fair tuning of the four baselines (`ucm_robots::baseline_tuning`): every point of each
//! stated grid run on the nominal case, the scores printed, the choice marked. Pantograph:
//! the worst of Exp-1..3 with the F/T sensor model; Panda: the `panda_table` task.
//!
//! ```text
//! cargo run --release -p ucm-robots --example tune_baselines [-- --robot pantograph|panda]
//! ```

use ucm_robots::arm::{ArmOptions, ArmScenario, run_arm_scenario, run_arm_with};
use ucm_robots::baseline_tuning::{Criteria, Robot, Score, grid, select};
use ucm_robots::baselines::{
    BaselineKind, ModelError, arm_baseline_with, pantograph_baseline_with,
};
use ucm_robots::scenario::{Scenario, ScenarioOptions, run_scenario, run_with};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut robots = vec![Robot::Pantograph, Robot::Panda];
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--robot" => {
                robots = match args.next().as_deref() {
                    Some("pantograph") => vec![Robot::Pantograph],
                    Some("panda") => vec![Robot::Panda],
                    other => return Err(format!("--robot pantograph|panda, got {other:?}").into()),
                }
            }
            other => return Err(format!("unknown argument `{other}` (expected --robot)").into()),
        }
    }
    let mut summary = Vec::new();
    for robot in robots {
        let exps = [Scenario::exp1(), Scenario::exp2(), Scenario::exp3()];
        let panda = ArmScenario::panda_table();
        let (sopts, aopts) = (ScenarioOptions::default(), ArmOptions::default());
        let umc = match robot {
            Robot::Pantograph => {
                let runs: Result<Vec<Score>, _> = exps
                    .iter()
                    .map(|e| run_scenario(e, &sopts).map(|r| Score::of(&r)))
                    .collect();
                Score::worst(&runs?)
            }
            Robot::Panda => Score::of(&run_arm_scenario(&panda, &aopts)?),
        };
        let criteria = Criteria::with_umc_chatter(umc.chatter);
        println!(
            "## {robot:?} (pantograph: worst of Exp-1..3): UMC (sensor) force {:.4}, free {:.3e} m, chatter {:.0} N·m/s; \
             admissible: free ≤ {:.0e} m, chatter ≤ {:.0} N·m/s\n",
            umc.force, umc.free, umc.chatter, criteria.max_free_m, criteria.max_chatter
        );
        for kind in BaselineKind::all() {
            let points = grid(kind, robot);
            let mut scores = Vec::with_capacity(points.len());
            for c in &points {
                let score = match robot {
                    Robot::Pantograph => {
                        let mut runs = Vec::with_capacity(exps.len());
                        for e in &exps {
                            let (mut ctrl, lim) =
                                pantograph_baseline_with(kind, e, &ModelError::default(), |p| {
                                    (c.edit)(p)
                                });
                            runs.push(Score::of(&run_with(e, &sopts, &mut ctrl, &lim)?));
                        }
                        Score::worst(&runs)
                    }
                    Robot::Panda => {
                        let mut ctrl = arm_baseline_with(kind, &panda, |p| (c.edit)(p))?;
                        Score::of(&run_arm_with(&panda, &aopts, ctrl.as_mut())?)
                    }
                };
                scores.push(score);
            }
            let chosen = select(&scores, &criteria);
            println!("### {robot:?} {}\n", kind.name());
            println!(
                "| point | `force_rms_error_rel` | `peak_force_ratio` | \
                 `free_rms_position_error_m` | `chatter_tv_per_s` | diverged | admissible |"
            );
            println!("|---|---:|---:|---:|---:|---|---|");
            for (i, (c, s)) in points.iter().zip(&scores).enumerate() {
                let mark = if Some(i) == chosen { " **chosen**" } else { "" };
                println!(
                    "| {}{mark} | {:.4} | {:.3} | {:.3e} | {:.0} | {} | {} |",
                    c.label,
                    s.force,
                    s.peak,
                    s.free,
                    s.chatter,
                    if s.diverged { "yes" } else { "no" },
                    if s.admissible(&criteria) { "yes" } else { "no" },
                );
            }
            println!();
            summary.push((
                robot,
                kind,
                chosen.map(|i| points[i].label.clone()),
                { chosen.map(|i| scores[i]) },
                scores[0],
            ));
        }
    }
    println!("## Chosen\n");
    println!(
        "| robot | baseline | chosen point | force | free (m) | current default: force | free (m) |"
    );
    println!("|---|---|---|---:|---:|---:|---:|");
    for (robot, kind, label, s, d) in summary {
        let (f, x) = s.map_or((f64::NAN, f64::NAN), |s| (s.force, s.free));
        println!(
            "| {robot:?} | {} | {} | {f:.4} | {x:.3e} | {:.4} | {:.3e} |",
            kind.name(),
            label.unwrap_or_else(|| "none admissible".into()),
            d.force,
            d.free
        );
    }
    Ok(())
}
