//! Keeps it fast (issue 5) without timing anything: wall time on a shared CI machine moves by
//! ±10 % and more, but the work the integrator does on the idle case is deterministic. These
//! budgets fail when a change makes the solver take more substeps, more evaluations or more
//! factorisations than the performance table of README.md / docs/performance.md was measured
//! with. Measured (session 20, printed by each test): with the jump correction (the default)
//! 21 020 substeps per simulated second, 2.164 evaluations, 0.0490 factorisations and 0.0119
//! rejected trials per substep; without it 25 640 substeps, 2.473 evaluations, no
//! factorisation in the window (the kept matrix serves it all) and 0.184 rejections; one
//! evaluation per thesis-mode step. The budgets: substeps +9 % / +11 %, evaluations +6 % /
//! +7 %, factorisations 0.055 (+12 %) / 0.01, rejections 0.015 / 0.21 (+26 % / +14 %: they
//! are few, 25 and 470 in the window, so a margin of a few counts is a wider fraction). (Session 5's refresh
//! threshold took the evaluations from 2.27 and 2.55 to 2.24 and 2.50. Session 8 keeps the
//! iteration matrix from one communication step to the next and extrapolates the predictor:
//! 0.50 → 0.07 and 0.41 → 0.05 factorisations for 2.24 → 2.48 and 2.50 → 2.83 evaluations,
//! 11 % and 3.5 % fewer instructions; docs/performance.md, "Session 8". Session 9's Newton
//! test — 10 % of the tolerance with the Aitken tail added; a first correction alone only
//! below 1 %, and never with a kept matrix — took them to 2.17 and 2.50 evaluations, 0.05
//! and 0.03 factorisations; docs/performance.md, "Session 9".)
//! The independent floor of the substep count is the 20 000 per second of a frozen mesh (two
//! per communication step, the `max_step` cap; docs/performance.md).
//!
//! Case: the benchmarks' 11-DOF idle case (reference transaxle, 810 rpm with the default engine
//! orders, 39.4 °C), 1e-4 s communication steps, counted over 0.1 s after 0.05 s of settling.

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::{Config, SolverMethod};
use idle_rattle::solver::StepStats;
use idle_rattle::Simulation;

const STEP: f64 = 1e-4;

/// Counters summed over the window, and the number of communication steps.
fn counts(cfg: Config, settle: f64, window: f64) -> (StepStats, u64) {
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(cfg).expect("simulation");
    sim.initialize(0.0, &x.at(0.0)).expect("initialize");
    let first = (settle / STEP).round() as usize;
    let n = ((settle + window) / STEP).round() as usize;
    let mut total = StepStats::default();
    for k in 0..n {
        sim.advance((k + 1) as f64 * STEP, &x.at(k as f64 * STEP))
            .expect("advance");
        if k >= first {
            total += *sim.stats();
        }
    }
    (total, (n - first) as u64)
}

/// Checks one production-mode configuration against its budget (per simulated second and
/// per substep), and that there are at most 0.2 factorisations per communication step (the
/// iteration matrix is kept from step to step and rebuilt about every tenth step with the jump
/// correction: 0.10 per step measured).
fn check_budget(cfg: Config, substeps: f64, evaluations: f64, factorizations: f64, rejected: f64) {
    let cfg_max_step = cfg.solver.max_step;
    let window = 0.1;
    let (s, steps) = counts(cfg, 0.05, window);
    let substeps_per_second = s.accepted as f64 / window;
    let per_substep = |x: u64| x as f64 / s.accepted as f64;
    let summary = format!(
        "{substeps_per_second:.0} substeps/s, {:.3} evaluations, {:.4} factorisations and {:.4} \
         rejections per substep",
        per_substep(s.evaluations),
        per_substep(s.factorizations),
        per_substep(s.rejected)
    );
    eprintln!("{summary}");
    assert!(substeps_per_second <= substeps, "{summary}");
    // The floor: the default `max_step` of 5e-5 s allows no fewer than two substeps per
    // 1e-4 s communication step.
    assert_eq!(
        cfg_max_step, 5e-5,
        "the floor below assumes the default cap"
    );
    assert!(
        s.accepted >= 2 * steps,
        "{summary}: below the cap's floor of two per step"
    );
    assert!(per_substep(s.evaluations) <= evaluations, "{summary}");
    assert!(per_substep(s.factorizations) <= factorizations, "{summary}");
    assert!(per_substep(s.rejected) <= rejected, "{summary}");
    assert!(s.factorizations <= steps / 5, "{summary}");
}

#[test]
fn production_mode_stays_within_its_work_budget() {
    check_budget(Config::reference().unwrap(), 23_000.0, 2.3, 0.055, 0.015);
}

#[test]
fn production_mode_without_the_jump_correction_stays_within_its_work_budget() {
    let mut cfg = Config::reference().unwrap();
    cfg.solver.jump_correction = false;
    check_budget(cfg, 28_500.0, 2.65, 0.01, 0.21);
}

#[test]
fn thesis_mode_takes_one_evaluation_per_step() {
    let mut cfg = Config::reference().unwrap();
    cfg.solver.method = SolverMethod::ThesisFixed;
    cfg.solver.fixed_step = 1e-6;
    let window = 0.01;
    let (s, steps) = counts(cfg, 0.01, window);
    // 1e-4 s / 1 µs = 100 fixed steps per communication step, none rejected.
    assert_eq!(s.accepted, 100 * steps);
    assert_eq!(s.rejected, 0);
    // Eq. 3.41 converges in one substitution at 1 µs on this case (the thesis's step was
    // chosen for that); allow a few steps with a second one.
    let per_step = s.evaluations as f64 / s.accepted as f64;
    assert!(
        (1.0..=1.05).contains(&per_step),
        "{per_step:.3} evaluations per thesis-mode step"
    );
}
