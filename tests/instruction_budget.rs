//! Keeps it fast (issue 5) by the instruction count, which unlike wall time does not move with
//! a shared host's load or clock: `tests/performance_budget.rs` bounds the integrator's work
//! (substeps, evaluations, factorisations), and this test bounds what each substep costs.
//! A change that leaves the work counts alone but makes the evaluation or the substep loop
//! heavier (a copy, an allocation, a recomputation) fails here.
//!
//! valgrind's callgrind counts the instructions of the idle case (the benchmarks' case:
//! reference transaxle, 810 rpm with the default engine orders, 39.4 °C, 1e-4 s communication
//! steps) over two spans from initialisation; the difference over the difference of the
//! substeps (counted in this process: the runs are deterministic) is the marginal cost of one
//! substep, free of the set-up. The budgets are the counts this test measured in session 11
//! (README.md, "Performance"; docs/performance.md, "Session 11") plus about 10 %.
//!
//! Ignored by default (it needs valgrind, and a release build for counts that mean
//! anything); `scripts/test.sh` runs it as the check `instructions`:
//! `cargo test --release --test instruction_budget -- --ignored --nocapture --exact
//! instructions_per_substep_stay_within_budget` (by name: the workload below is an ignored
//! test too, and run without its environment variable it would only report a vacuous pass).
//! A third budget bounds what a master adds to every communication step: an `fmi2SetReal` of
//! the 5 inputs and an `fmi2GetReal` of 14 outputs through the C ABI.
//! The counts are of the AVX2 copies of the evaluation and the solver loops (valgrind does
//! not run AVX-512, and our code does not use it); a CPU without AVX2 takes the portable
//! copies, and the test then says so rather than comparing them with these budgets.

mod robustness_support;

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::fmi2::ffi::{fmi2GetReal, fmi2SetReal};
use idle_rattle::simulation::{Config, Inputs, SolverMethod};
use idle_rattle::Simulation;
use std::process::Command;

const STEP: f64 = 1e-4;
/// Environment variable that makes [`callgrind_workload`] run a workload: `MODE:SPAN:LONGEST`
/// (MODE `production` or `thesis`, SPAN the simulated time \[s\] it runs, LONGEST the span of
/// the longer of the two runs, for which the inputs are always generated so that both runs
/// do the same set-up work).
const WORKLOAD_ENV: &str = "IDLE_RATTLE_CALLGRIND_WORKLOAD";

/// Instructions per production-mode substep allowed: measured 13 110 in session 11 (15 080
/// at its start, 14 190 with the all-active copies of the step loops, 13 810 with the
/// default model's copy of the evaluation as well, 13 660 with `next_step`'s shortcut,
/// 13 350 with the slimmer per-flank diagnostics, 13 110 with the force split left to the
/// energy ledger); 13 063 from session 15, 12 806 in session 22 (the substep's bookkeeping
/// and the outputs without `f64::min`'s NaN handling, no per-substep regime flag), 12 780
/// with the copy of the loops chosen once (`src/isa.rs`); 12 668 in session 23 (the film
/// derivatives only for the Jacobian, the bearings' shorter root kernel).
const PRODUCTION_BUDGET: f64 = 14_400.0;
/// Instructions per thesis-mode step at 1 µs allowed: measured 4 690 in session 11 (5 490,
/// 5 150, 4 940, 4 940, 4 790, 4 690 as above); 4 553 and 4 525 in session 22, as above;
/// 4 471 in session 23.
const THESIS_BUDGET: f64 = 5_150.0;

/// Instructions allowed per pair of an `fmi2SetReal` of the 5 inputs and an `fmi2GetReal` of
/// the benchmarks' 14 outputs (the 7 wheel accelerations and minimum drive films) on an
/// initialised instance, what a master adds to every communication step: measured 1 167 in
/// session 22 through the packaged FMU (2 669 before its lookups and checks went inline with
/// their messages apart), about 1 180 here; budget about +10 %.
const SET_GET_BUDGET: f64 = 1_300.0;

#[derive(Debug, Clone, Copy, PartialEq)]
enum Mode {
    Production,
    Thesis,
    /// `fmi2SetReal` + `fmi2GetReal` pairs (SPAN is their number, not a time).
    SetGet,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::Production => "production",
            Mode::Thesis => "thesis",
            Mode::SetGet => "setget",
        }
    }

    fn config(self) -> Config {
        let mut cfg = Config::reference().expect("reference configuration");
        if self == Mode::Thesis {
            cfg.solver.method = SolverMethod::ThesisFixed;
            cfg.solver.fixed_step = 1e-6;
        }
        cfg
    }
}

/// `pairs` calls of `fmi2SetReal` (the 5 inputs) and `fmi2GetReal` (14 outputs) on an instance
/// initialised and stepped once, through the C ABI as a master makes them; returns `pairs`.
fn set_get_workload(pairs: u64) -> u64 {
    use robustness_support::{input_vrs, vr, Fmu, OK};
    let x = IdleExcitation::thesis_case_1();
    let fmu = Fmu::new("set_get", false);
    assert_eq!(fmu.init(0.0, &x.at(0.0)), OK);
    assert_eq!(fmu.step(0.0, STEP, &x.at(0.0)), OK);
    let inputs = input_vrs();
    let outputs: Vec<u32> = (1..=7)
        .map(|i| vr(&format!("wheel[{i}].acceleration")))
        .chain((1..=7).map(|i| vr(&format!("mesh[{i}].min_film_thickness"))))
        .collect();
    let i = x.at(STEP);
    let values = [i.angle, i.speed, i.acceleration, i.jerk, i.oil_temperature];
    let mut out = [0.0; 14];
    for _ in 0..pairs {
        // SAFETY: valid component and arrays of the given lengths (FMI 2.0 contract).
        unsafe {
            assert_eq!(fmi2SetReal(fmu.c, inputs.as_ptr(), 5, values.as_ptr()), OK);
            assert_eq!(
                fmi2GetReal(fmu.c, outputs.as_ptr(), 14, out.as_mut_ptr()),
                OK
            );
        }
    }
    assert!(out.iter().all(|v| v.is_finite()));
    pairs
}

/// Runs the idle case in `mode` for `span` seconds from initialisation, the inputs of
/// `longest` seconds generated first; returns the accepted substeps (for [`Mode::SetGet`]:
/// `span` set/get pairs, their number).
fn workload(mode: Mode, span: f64, longest: f64) -> u64 {
    if mode == Mode::SetGet {
        return set_get_workload(span as u64);
    }
    let x = IdleExcitation::thesis_case_1();
    let inputs: Vec<Inputs> = (0..=(longest / STEP).round() as usize)
        .map(|k| x.at(k as f64 * STEP))
        .collect();
    let mut sim = Simulation::new(mode.config()).expect("simulation");
    sim.initialize(0.0, &inputs[0]).expect("initialize");
    let mut substeps = 0;
    let steps = (span / STEP).round() as usize;
    for (k, input) in inputs.iter().enumerate().take(steps) {
        sim.advance((k + 1) as f64 * STEP, input).expect("advance");
        substeps += sim.stats().accepted;
    }
    substeps
}

/// The workload that [`instructions_per_substep_stay_within_budget`] runs under callgrind;
/// without [`WORKLOAD_ENV`] it does nothing.
#[test]
#[ignore = "run under callgrind by instructions_per_substep_stay_within_budget"]
fn callgrind_workload() {
    let Ok(spec) = std::env::var(WORKLOAD_ENV) else {
        return;
    };
    let parts: Vec<&str> = spec.split(':').collect();
    let [mode, span, longest] = parts[..] else {
        panic!("{WORKLOAD_ENV} = {spec:?}: must be MODE:SPAN:LONGEST");
    };
    let mode = match mode {
        "production" => Mode::Production,
        "thesis" => Mode::Thesis,
        "setget" => Mode::SetGet,
        other => panic!("{WORKLOAD_ENV}: mode {other:?} must be production, thesis or setget"),
    };
    let span: f64 = span.parse().expect("SPAN in seconds");
    let longest: f64 = longest.parse().expect("LONGEST in seconds");
    workload(mode, span, longest);
}

/// Instructions callgrind counts for the workload `mode` over `span` (of `longest`).
fn instructions(mode: Mode, span: f64, longest: f64) -> u64 {
    let exe = std::env::current_exe().expect("the test executable");
    let output = Command::new("valgrind")
        .args(["--tool=callgrind", "--callgrind-out-file=/dev/null"])
        .arg(&exe)
        .args([
            "--exact",
            "callgrind_workload",
            "--ignored",
            "--test-threads=1",
        ])
        .env(WORKLOAD_ENV, format!("{}:{span}:{longest}", mode.name()))
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "could not run valgrind ({e}): install it (SETUP_VALGRIND=1 bash scripts/setup.sh, \
                 which scripts/test.sh does)"
            )
        });
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(
        output.status.success(),
        "valgrind --tool=callgrind on the workload failed ({}):\n{stderr}",
        output.status
    );
    // "==PID== Collected : N"
    stderr
        .lines()
        .find_map(|line| {
            let (_, rest) = line.split_once("Collected :")?;
            rest.trim().parse().ok()
        })
        .unwrap_or_else(|| panic!("no 'Collected :' line in callgrind's output:\n{stderr}"))
}

/// Marginal instructions per substep of `mode` between two spans.
fn marginal(mode: Mode, short: f64, long: f64) -> (f64, u64) {
    let substeps = workload(mode, long, long) - workload(mode, short, long);
    let extra = instructions(mode, long, long) as f64 - instructions(mode, short, long) as f64;
    (extra / substeps as f64, substeps)
}

#[test]
#[ignore = "needs valgrind and a release build: scripts/test.sh runs it (check `instructions`)"]
fn instructions_per_substep_stay_within_budget() {
    #[cfg(target_arch = "x86_64")]
    assert!(
        std::arch::is_x86_feature_detected!("avx2"),
        "this CPU has no AVX2: the evaluation and the solver take their portable copies, whose \
         instruction counts these budgets (measured on the AVX2 copies) do not describe"
    );
    let mut failures = Vec::new();
    for (mode, short, long, budget) in [
        (Mode::Production, 0.05, 0.15, PRODUCTION_BUDGET),
        (Mode::Thesis, 0.002, 0.006, THESIS_BUDGET),
        (Mode::SetGet, 1_000.0, 11_000.0, SET_GET_BUDGET),
    ] {
        let (per_substep, substeps) = marginal(mode, short, long);
        let line = if mode == Mode::SetGet {
            format!(
                "setget: {per_substep:.0} instructions per fmi2SetReal (5 inputs) + fmi2GetReal \
                 (14 outputs) (marginal over {substeps} pairs), budget {budget:.0}"
            )
        } else {
            format!(
                "{}: {per_substep:.0} instructions per substep (marginal over {substeps} \
                 substeps from {short} to {long} s), budget {budget:.0}",
                mode.name()
            )
        };
        eprintln!("{line}");
        if !(per_substep > 0.0 && per_substep <= budget) {
            failures.push(line);
        }
    }
    assert!(
        failures.is_empty(),
        "over budget (or no count):\n{}",
        failures.join("\n")
    );
}
