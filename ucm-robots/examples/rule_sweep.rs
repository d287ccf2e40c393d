//! The URDF gain rule on the table task, arm by arm (issue 13): the shipped Panda and UR5 and
//! the serial arms of the pip package `example-robot-data` (Kinova Jaco 2, Unitree Z1, UR3,
//! xArm7, UR10, the package's Panda to its hand TCP, SO-100), pose task, F/T sensor, default
//! `q0`; prints per arm the rule's task inertia `Λ`, friction at the tool `F_fr`, `K` and
//! `g_σ` (`ucm_kinematics::gains`), then the metrics at each nominal-inertia scale.
//!
//! `cargo run --release -p ucm-robots --example rule_sweep -- ERD_DIR [options]`, `ERD_DIR` the
//! package's `.../share/example-robot-data/robots`. Options (for trying other settings; none
//! changes the rule):
//! - `--arms a,b` only these (names as printed); `--scales 1,0.8` the `A_n` scales;
//!   `--position` the position task; `--rfob` the RFOB instead of the sensor (the rule's RFOB
//!   route, `ucm_kinematics::rfob_route`); `--rfob-bw G` instead an RFOB at `G` rad/s as
//!   given (order 1, β 0.8, no exogenous term: `--rfob-bw 50` is the route before issue 13's
//!   RFOB work), with `--order N`, `--beta B`, `--ff` (`rfob_exogenous_acceleration`);
//!   `--rho-rot R` the rotation axes' `ρ` (and `D_en = 1/R`), overriding the route's;
//!   `--counts C` encoder counts per revolution, `--vbw W` velocity-estimate bandwidth;
//!   `--csv PREFIX` writes each run's record to `PREFIX_<arm>_<scale>.csv`;
//!   `--limit R` a torque-rate limit, N·m/s;
//! - `--no-friction`: every `friction="…"` of the URDF set to 0 (plant and rule alike);
//! - `--gs G` / `--gd G`: every σ-observer / DOB bandwidth set to `G` rad/s;
//!   `--gsax i=G,..` / `--kax i=K,..` / `--cax i=C,..`: axis `i`'s `g_σ` / `K` / `C` (`C` after the route);
//!   `--fs F`: the rule's friction term with the force scale `F` N instead of 5;
//!   `--noise N [--gsmax G]`: `g_σ,i` raised to `N / (Λ_i ρ_i) − K_i` (at most `G`), a
//!   noise-budget rule that was tried (the Λ of the friction arms is not smaller).
use ucm_robots::arm::{
    ArmGains, ArmOptions, ArmRobot, ArmScenario, ArmTask, PANDA_URDF, UR5_URDF, UrdfSource,
    run_arm_scenario,
};
use ucm_robots::sim::ForceFeed;
use ucm_robots::table::table_metrics;

fn arg(args: &[String], name: &str) -> Option<String> {
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1).cloned())
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let dir = std::path::PathBuf::from(&args[0]);
    let arms: Vec<(&str, UrdfSource, &str, &str)> = vec![
        (
            "panda",
            UrdfSource::Text(PANDA_URDF.into()),
            "panda_link0",
            "panda_link8",
        ),
        (
            "ur5",
            UrdfSource::Text(UR5_URDF.into()),
            "base_link",
            "tool0",
        ),
        (
            "jaco2",
            dir.join("kinova_description/robots/kinova.urdf")
                .as_path()
                .into(),
            "j2s6s200_link_base",
            "j2s6s200_end_effector",
        ),
        (
            "z1",
            dir.join("z1_description/urdf/z1.urdf").as_path().into(),
            "link00",
            "link06",
        ),
        (
            "ur3",
            dir.join("ur_description/urdf/ur3_robot.urdf")
                .as_path()
                .into(),
            "base_link",
            "tool0",
        ),
        (
            "xarm7",
            dir.join("xarm_description/urdf/xarm7.urdf")
                .as_path()
                .into(),
            "link_base",
            "link7",
        ),
        (
            "erd_panda",
            dir.join("panda_description/urdf/panda.urdf")
                .as_path()
                .into(),
            "panda_link0",
            "panda_hand_tcp",
        ),
        (
            "ur10",
            dir.join("ur_description/urdf/ur10_robot.urdf")
                .as_path()
                .into(),
            "base_link",
            "tool0",
        ),
        (
            "so100",
            dir.join("so_arm_description/urdf/so100.urdf")
                .as_path()
                .into(),
            "base",
            "gripper",
        ),
    ];
    let pick: Option<Vec<String>> =
        arg(&args, "--arms").map(|s| s.split(',').map(String::from).collect());
    let scales: Vec<f64> = arg(&args, "--scales")
        .unwrap_or("1,0.8".into())
        .split(',')
        .map(|s| s.parse().unwrap())
        .collect();
    let gs: Option<f64> = arg(&args, "--gs").map(|s| s.parse().unwrap());
    let gd: Option<f64> = arg(&args, "--gd").map(|s| s.parse().unwrap());
    let noise: Option<f64> = arg(&args, "--noise").map(|s| s.parse().unwrap());
    let gsmax: f64 = arg(&args, "--gsmax")
        .map(|s| s.parse().unwrap())
        .unwrap_or(1e9);
    let limit: Option<f64> = arg(&args, "--limit").map(|s| s.parse().unwrap());
    let task = if args.iter().any(|a| a == "--position") {
        ArmTask::Position
    } else {
        ArmTask::Pose
    };
    for (name, urdf, base, tip) in arms {
        if let Some(p) = &pick
            && !p.iter().any(|x| x == name)
        {
            continue;
        }
        let urdf = if args.iter().any(|a| a == "--no-friction") {
            let text = match urdf {
                UrdfSource::File(f) => std::fs::read_to_string(f)?,
                UrdfSource::Text(t) => t,
            };
            UrdfSource::Text(strip_friction(&text))
        } else {
            urdf
        };
        let mut b = ArmScenario::builder(urdf, base, tip).name(name).task(task);
        if let Some(r) = limit {
            b = b.torque_rate_limit(r);
        }
        let mut s = match b.build() {
            Ok(s) => s,
            Err(e) => {
                println!("{name}: build failed: {e}");
                continue;
            }
        };
        let robot = ArmRobot::load(&s)?;
        let rule = s.rule_gains(&robot)?;
        let mut p = s.controller_params(&robot)?;
        if let Some(g) = gs {
            p.sigma_bandwidth.fill(g);
        }
        if let Some(g) = gd {
            p.dob_bandwidth.fill(g);
        }
        if let Some(list) = arg(&args, "--gsax") {
            for kv in list.split(',') {
                let (i, v) = kv.split_once('=').unwrap();
                p.sigma_bandwidth[i.parse::<usize>().unwrap()] = v.parse().unwrap();
            }
        }
        if let Some(list) = arg(&args, "--kax") {
            for kv in list.split(',') {
                let (i, v) = kv.split_once('=').unwrap();
                let i = i.parse::<usize>().unwrap();
                p.k[i] = v.parse().unwrap();
            }
        }
        if let Some(fs) = arg(&args, "--fs") {
            // The rule's friction term with another force scale F_s (N).
            let fs: f64 = fs.parse()?;
            let g0 = (0.05 / s.dt).min(2500.0);
            let gmax = (ucm_kinematics::SIGMA_BANDWIDTH_MAX_RATE / s.dt).min(2500.0);
            for (g, f) in p.sigma_bandwidth.iter_mut().zip(&rule.friction_force) {
                *g = (g0 * (1.0 + f / fs)).min(gmax);
            }
        }
        if let Some(nn) = noise {
            // Λ_i ρ_i (K_i + g_σ,i) ≤ N
            for i in 0..p.sigma_bandwidth.len() {
                let lam = rule.task_inertia[i];
                let g = (nn / (lam * p.rho[i]) - p.k[i]).clamp(p.sigma_bandwidth[i], gsmax);
                p.sigma_bandwidth[i] = g;
            }
        }
        let lam: Vec<String> = rule
            .task_inertia
            .iter()
            .map(|v| format!("{v:.3}"))
            .collect();
        let gsv: Vec<String> = p
            .sigma_bandwidth
            .iter()
            .map(|v| format!("{v:.0}"))
            .collect();
        let kv: Vec<String> = p.k.iter().map(|v| format!("{v:.0}")).collect();
        let ff: Vec<String> = rule
            .friction_force
            .iter()
            .map(|v| format!("{v:.2}"))
            .collect();
        println!(
            "# {name}: Λ [{}] F_fr [{}] K [{}] g_σ [{}]",
            lam.join(" "),
            ff.join(" "),
            kv.join(" "),
            gsv.join(" ")
        );
        if args.iter().any(|a| a == "--rfob") && arg(&args, "--rfob-bw").is_none() {
            // The rule's RFOB route, here so that the flags below override it.
            ucm_kinematics::rfob_route(&mut p, s.task.axes());
        }
        if let Some(list) = arg(&args, "--cax") {
            // C of (27) per task axis: `--cax 3=C,4=C`, after the route.
            for kv in list.split(',') {
                let (i, v) = kv.split_once('=').unwrap();
                let i = i.parse::<usize>().unwrap();
                p.c[i] = v.parse().unwrap();
            }
        }
        if let Some(b) = arg(&args, "--rfob-bw") {
            p.force_source = ucm_core::ForceSource::ReactionObserver {
                bandwidth: b.parse()?,
            };
        }
        if let Some(o) = arg(&args, "--order") {
            p.rfob_filter_order = o.parse()?;
        }
        if let Some(r) = arg(&args, "--rho-rot") {
            // ρ (and D_en = 1/ρ, so α = ρ D_en = 1) on the rotation axes of a pose task, after
            // the route.
            let r: f64 = r.parse()?;
            for i in 3..p.rho.len() {
                p.rho[i] = r;
                p.d_en[i] = 1.0 / r;
            }
        }
        if args.iter().any(|a| a == "--ff") {
            p.rfob_exogenous_acceleration = true;
        }
        if let Some(b) = arg(&args, "--beta") {
            p.rfob_inertia_fraction = b.parse()?;
        }
        s.gains = ArmGains::Params(p);
        for &sc in &scales {
            let o = ArmOptions {
                inertia_scale: sc,
                force_source: if args.iter().any(|a| a == "--rfob") {
                    ForceFeed::Rfob
                } else {
                    ForceFeed::Sensor
                },
                encoder_counts: arg(&args, "--counts")
                    .map(|c| c.parse().unwrap())
                    .unwrap_or(ArmOptions::default().encoder_counts),
                velocity_bandwidth: arg(&args, "--vbw")
                    .map(|c| c.parse().unwrap())
                    .unwrap_or(ArmOptions::default().velocity_bandwidth),
                ..ArmOptions::default()
            };
            let mut rec = run_arm_scenario(&s, &o)?;
            table_metrics(&mut rec);
            if let Some(csv) = arg(&args, "--csv") {
                ucm_robots::output::write_csv(
                    &rec,
                    std::path::Path::new(&format!("{csv}_{name}_{sc}.csv")),
                )?;
            }
            let m = |k: &str| rec.metrics.get(k).copied().unwrap_or(f64::NAN);
            println!(
                "{name} x{sc}: force {:.2} % peak {:.2} free {:.3} mm tang {:.3} mm rate max {:.0} p99 {:.0}{}",
                m("force_rms_error_rel") * 100.0,
                m("peak_force_ratio"),
                m("free_rms_position_error_m") * 1e3,
                m("contact_rms_tangential_error_m") * 1e3,
                m("torque_rate_max_nm_s"),
                m("torque_rate_p99_nm_s"),
                if rec.flags["diverged"] {
                    " DIVERGED"
                } else {
                    ""
                }
            );
        }
    }
    Ok(())
}

/// The URDF with every `friction="…"` attribute set to 0 (the joints' Coulomb friction off,
/// in the plant and for the rule alike).
fn strip_friction(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut rest = text;
    while let Some(i) = rest.find("friction=\"") {
        let (head, tail) = rest.split_at(i + "friction=\"".len());
        out.push_str(head);
        out.push('0');
        rest = &tail[tail.find('"').unwrap_or(0)..];
    }
    out.push_str(rest);
    out
}
