//! Wall time per simulated second of the 11-DOF idle case with the accuracy beside it
//! (issue 5): RMS wheel accelerations and minimum drive films of each mode against a
//! converged reference computed in the same run.
//!
//! Case: reference transaxle, `IdleExcitation::thesis_case_1()` (810 rpm, default engine
//! orders, 39.4 °C), communication step 1e-4 s with the inputs sampled at each step's start,
//! statistics over a window after a settling transient (as `rms_and_min` of tests/physics.rs).
//! Reference: production mode at a tolerance 100× tighter than the default (1e-11 m) and a step
//! cap of 2e-6 s, as
//! scripts/bench_fmu.py uses; the full run also compares thesis mode at 0.25 µs with it (the
//! two kinds of converged reference of issue 5 agree). Two more rows run above idle (1500 rpm,
//! 60 °C: the default, whose substep cap follows the speed, and the fixed 5e-5 s cap it
//! replaced), each against the same kind of reference at that point. Each run is timed from
//! initialisation to the end of the window; the reported time is the median of `--repeats`
//! runs.
//!
//! Run: `cargo bench --bench accuracy` (prints a table; `-- --json FILE` also writes JSON;
//! `-- --quick` shortens the window and skips the 0.25 µs check; `-- --sweep` adds a
//! tolerance / max_step sweep; `-- --caps` a sweep of max_step at the default tolerance with
//! and without the jump correction; `-- --per-pair` prints each pair's deviations under its
//! row; `-- --events` prints only where the substeps come from: the
//! work of production mode with the real mesh (with the jump correction, and "plain"
//! without it) and a frozen mesh, at two `max_step` and two communication steps — a frozen
//! mesh is another model, so that table has no accuracy). The reference steps without the
//! jump correction, so the default case is checked against a run that does not use it.

mod support;
use std::time::Instant;
use support::median;

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::{Config, SolverMethod, PAIRS};
use idle_rattle::Simulation;

const COMMUNICATION_STEP: f64 = 1e-4;

/// One run's statistics: RMS wheel acceleration and minimum drive film per pair, wall time,
/// substeps.
#[derive(Debug, Clone)]
struct RunStats {
    rms: [f64; PAIRS],
    min_film: [f64; PAIRS],
    wall_per_simulated_second: f64,
    substeps_per_simulated_second: f64,
    evaluations_per_substep: f64,
    factorizations_per_substep: f64,
}

fn run(cfg: &Config, settle: f64, window: f64) -> RunStats {
    run_at(cfg, &IdleExcitation::thesis_case_1(), settle, window)
}

/// [`run`] at excitation `x`.
fn run_at(cfg: &Config, x: &IdleExcitation, settle: f64, window: f64) -> RunStats {
    let start = Instant::now();
    let mut sim = Simulation::new(cfg.clone()).expect("simulation");
    sim.initialize(0.0, &x.at(0.0)).expect("initialize");
    let dt = COMMUNICATION_STEP;
    let n = ((settle + window) / dt).round() as usize;
    let ns = (settle / dt).round() as usize;
    let mut sq = [0.0; PAIRS];
    let mut min_film = [f64::INFINITY; PAIRS];
    let mut substeps = 0u64;
    let (mut evaluations, mut factorizations) = (0u64, 0u64);
    for k in 0..n {
        sim.advance((k + 1) as f64 * dt, &x.at(k as f64 * dt))
            .expect("advance");
        substeps += sim.stats().accepted;
        evaluations += sim.stats().evaluations;
        factorizations += sim.stats().factorizations;
        if k >= ns {
            let o = sim.outputs();
            for i in 0..PAIRS {
                sq[i] += o.wheel_acceleration[i].powi(2);
                min_film[i] = min_film[i].min(o.min_drive_film[i]);
            }
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let simulated = settle + window;
    RunStats {
        rms: sq.map(|s| (s / (n - ns) as f64).sqrt()),
        min_film,
        wall_per_simulated_second: wall / simulated,
        substeps_per_simulated_second: substeps as f64 / simulated,
        evaluations_per_substep: evaluations as f64 / substeps as f64,
        factorizations_per_substep: factorizations as f64 / substeps as f64,
    }
}

/// The relative deviation of each pair's RMS wheel acceleration and minimum drive film from the
/// reference, in % (for `--per-pair`).
fn deviations_per_pair(run: &RunStats, reference: &RunStats) -> String {
    let percent = |x: f64, r: f64| format!("{:+.3}", (x / r - 1.0) * 100.0);
    let rms: Vec<String> = (0..PAIRS)
        .map(|i| percent(run.rms[i], reference.rms[i]))
        .collect();
    let film: Vec<String> = (0..PAIRS)
        .map(|i| percent(run.min_film[i], reference.min_film[i]))
        .collect();
    format!(
        "    per pair (1st..6th, reverse), ΔRMS %: {}; Δmin h %: {}",
        rms.join(" "),
        film.join(" ")
    )
}

/// Largest relative deviation over the pairs of (RMS acceleration, minimum film); NaN when
/// any pair's is.
fn deviation(run: &RunStats, reference: &RunStats) -> (f64, f64) {
    let mut d = (0.0f64, 0.0f64);
    for i in 0..PAIRS {
        d.0 = support::worse(d.0, (run.rms[i] / reference.rms[i] - 1.0).abs());
        d.1 = support::worse(d.1, (run.min_film[i] / reference.min_film[i] - 1.0).abs());
    }
    d
}

/// The reference's step cap [s]: 25× below the default, where halving it again moves the
/// statistics by under 0.13 % (session 10; README "Choosing the production settings").
const REFERENCE_MAX_STEP: f64 = 2e-6;

fn production(tolerance: f64, max_step: f64) -> Config {
    let mut cfg = Config::reference().expect("reference transaxle");
    cfg.solver.method = SolverMethod::Adaptive;
    cfg.solver.tolerance = tolerance;
    cfg.solver.max_step = max_step;
    cfg
}

fn thesis(step: f64, xi: f64) -> Config {
    let mut cfg = Config::reference().expect("reference transaxle");
    cfg.solver.method = SolverMethod::ThesisFixed;
    cfg.solver.fixed_step = step;
    cfg.solver.tolerance = xi;
    cfg
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let has = |flag: &str| args.iter().any(|a| a == flag);
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let quick = has("--quick");
    let (settle, window) = if quick { (0.05, 0.1) } else { (0.2, 0.5) };
    let repeats: usize = value("--repeats")
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 1 } else { 3 });
    let defaults = Config::reference().expect("reference transaxle").solver;
    if has("--events") {
        events_table(settle, window);
        return;
    }

    // The reference steps the film-force jumps with substeps (no jump correction), so that the
    // correction is checked against a reference that does not use it, and with a step cap of
    // REFERENCE_MAX_STEP: at the default cap most substeps sit at the cap, which then sets the
    // accuracy whatever the tolerance (up to 0.6–1 % on the minimum films at 1500 rpm).
    let mut reference_cfg = production(defaults.tolerance / 100.0, REFERENCE_MAX_STEP);
    reference_cfg.solver.jump_correction = false;
    let reference = run(&reference_cfg, settle, window);

    let mut cases: Vec<(String, Config)> = vec![
        (
            format!(
                "production (default: tol {:e} m, max_step {:e} s)",
                defaults.tolerance, defaults.max_step
            ),
            Config::reference().expect("reference transaxle"),
        ),
        ("production, jump correction off".to_string(), {
            let mut cfg = Config::reference().expect("reference transaxle");
            cfg.solver.jump_correction = false;
            cfg
        }),
        ("thesis mode, h = 1 µs".to_string(), thesis(1e-6, 1e-9)),
    ];
    if !quick {
        cases.push((
            "thesis mode, h = 0.25 µs, xi 1e-12 m (reference check)".to_string(),
            thesis(0.25e-6, 1e-12),
        ));
    }
    // Above idle (1500 rpm, 60 °C), each against a reference of its own at that point: the
    // default, whose substep cap follows the speed, and the fixed cap it replaced.
    let above_idle = IdleExcitation::new(1500.0, 60.0);
    let above_idle_reference = run_at(&reference_cfg, &above_idle, settle, window);
    let above_idle_cases: Vec<(String, Config)> = vec![
        (
            "1500 rpm, 60 °C: production (default, speed-scaled cap)".to_string(),
            Config::reference().expect("reference transaxle"),
        ),
        (
            "1500 rpm, 60 °C: production, fixed 5e-5 s cap".to_string(),
            {
                let mut cfg = Config::reference().expect("reference transaxle");
                cfg.solver.speed_scaled_max_step = false;
                cfg
            },
        ),
    ];
    if has("--caps") {
        // The step cap at the default tolerance, with and without the jump correction: 8, 4, 3
        // and 2 substeps per communication interval (with 3.34e-5 s the third substep lands,
        // slightly shortened; 3.3e-5 s would leave a remainder and take four). Shows how each
        // rule's deviation from the reference falls with h.
        for jump_correction in [true, false] {
            for max_step in [1.25e-5, 2.5e-5, 3.34e-5, 5e-5] {
                let mut cfg = production(defaults.tolerance, max_step);
                cfg.solver.jump_correction = jump_correction;
                cases.push((
                    format!(
                        "max_step {max_step:e} s, jump correction {}",
                        if jump_correction { "on" } else { "off" }
                    ),
                    cfg,
                ));
            }
        }
    }
    if has("--sweep") {
        for tol in [1e-9, 1.5e-9, 2e-9, 3e-9, 5e-9] {
            for max_step in [5e-5, 1e-4] {
                cases.push((
                    format!("production tol {tol:e} m, max_step {max_step:e} s"),
                    production(tol, max_step),
                ));
            }
        }
    }
    println!(
        "11-DOF idle case, reference transaxle, 810 rpm, 39.4 °C, comm. step 1e-4 s; \
         window {window} s after {settle} s; reference = production tol {:.3e} m, max_step {:e} s \
         ({:.0} substeps/s); median of {repeats} runs; the 1500 rpm rows against the same kind \
         of reference at 1500 rpm, 60 °C",
        defaults.tolerance / 100.0,
        REFERENCE_MAX_STEP,
        reference.substeps_per_simulated_second
    );
    println!(
        "{:<58} {:>14} {:>12} {:>7} {:>7} {:>12} {:>12}",
        "case", "ms/sim-second", "substeps/s", "eval/st", "LU/st", "max ΔRMS", "max Δmin h"
    );
    let mut json = Vec::new();
    let idle = IdleExcitation::thesis_case_1();
    let all = cases
        .iter()
        .map(|(label, cfg)| (label, cfg, &idle, &reference))
        .chain(
            above_idle_cases
                .iter()
                .map(|(label, cfg)| (label, cfg, &above_idle, &above_idle_reference)),
        );
    for (label, cfg, x, reference) in all {
        let runs: Vec<RunStats> = (0..repeats)
            .map(|_| run_at(cfg, x, settle, window))
            .collect();
        let wall = median(runs.iter().map(|r| r.wall_per_simulated_second).collect());
        let (d_rms, d_min) = deviation(&runs[0], reference);
        println!(
            "{label:<58} {:>14.2} {:>12.0} {:>7.2} {:>7.2} {:>11.3}% {:>11.3}%",
            wall * 1e3,
            runs[0].substeps_per_simulated_second,
            runs[0].evaluations_per_substep,
            runs[0].factorizations_per_substep,
            d_rms * 100.0,
            d_min * 100.0
        );
        if has("--per-pair") {
            println!("{}", deviations_per_pair(&runs[0], reference));
        }
        json.push(format!(
            "{{\"case\": \"{label}\", \"ms_per_simulated_second\": {:.4}, \"substeps_per_simulated_second\": {:.0}, \"evaluations_per_substep\": {:.3}, \"factorizations_per_substep\": {:.3}, \"max_rel_dev_rms\": {:e}, \"max_rel_dev_min_film\": {:e}}}",
            wall * 1e3,
            runs[0].substeps_per_simulated_second,
            runs[0].evaluations_per_substep,
            runs[0].factorizations_per_substep,
            d_rms,
            d_min
        ));
    }
    if let Some(path) = value("--json") {
        let text = format!("[\n  {}\n]\n", json.join(",\n  "));
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("could not write {path}: {e}");
        }
    }
}

/// Where the substeps come from (`--events`): production mode at the default tolerance with
/// the real mesh (with the jump correction, and without it: "plain") and with the mesh frozen (`FilmOptions::frozen_mesh_angle`: no tooth enters or
/// leaves contact, so the film force has no jumps), `max_step` 5e-5 s and 1e-4 s,
/// communication steps 1e-4 s and 1e-3 s. Counts over the window; wall time from
/// initialisation per simulated second.
fn events_table(settle: f64, window: f64) {
    println!(
        "production mode, tol 1e-9 m; counts over {window} s after {settle} s; wall time from \
         initialisation"
    );
    println!(
        "{:<8} {:>9} {:>10} {:>11} {:>17} {:>19} {:>8}",
        "mesh",
        "max_step",
        "comm.",
        "substeps/s",
        "rejected/accepted",
        "evaluations/substep",
        "ms/s"
    );
    let x = IdleExcitation::thesis_case_1();
    // The real mesh with and without the jump correction, and the frozen one (no jumps).
    for (mesh, frozen, jump_correction) in [
        ("real", false, true),
        ("plain", false, false),
        ("frozen", true, true),
    ] {
        for (max_step, comm) in [(5e-5, 1e-4), (1e-4, 1e-4), (5e-5, 1e-3), (1e-4, 1e-3)] {
            let mut cfg = Config::reference().expect("reference transaxle");
            cfg.solver.max_step = max_step;
            cfg.solver.jump_correction = jump_correction;
            if frozen {
                cfg.film.frozen_mesh_angle = Some(0.3);
            }
            let start = Instant::now();
            let mut sim = Simulation::new(cfg).expect("simulation");
            sim.initialize(0.0, &x.at(0.0)).expect("initialize");
            let n = ((settle + window) / comm).round() as usize;
            let ns = (settle / comm).round() as usize;
            let (mut accepted, mut rejected, mut evaluations) = (0u64, 0u64, 0u64);
            for k in 0..n {
                let t = k as f64 * comm;
                sim.advance((k + 1) as f64 * comm, &x.at(t))
                    .expect("advance");
                if k >= ns {
                    let st = sim.stats();
                    accepted += st.accepted;
                    rejected += st.rejected;
                    evaluations += st.evaluations;
                }
            }
            let wall = start.elapsed().as_secs_f64() / (settle + window);
            println!(
                "{:<8} {:>9.0e} {:>10.0e} {:>11.0} {:>17.3} {:>19.2} {:>8.1}",
                mesh,
                max_step,
                comm,
                accepted as f64 / window,
                rejected as f64 / accepted as f64,
                evaluations as f64 / accepted as f64,
                wall * 1e3
            );
        }
    }
}
