//! Criterion benches of the hot path (issue 5), all on the 11-DOF idle case: reference
//! transaxle, `IdleExcitation::thesis_case_1()` (810 rpm, default engine orders, 39.4 °C),
//! single thread, communication step 1e-4 s, started from a state settled for 50 ms.
//!
//! - `evaluate/*`: one force evaluation of the 11-DOF model at a new mesh position, with and
//!   without the Jacobian, and one at the time of the previous evaluation (the contact sets
//!   of the input-driven pairs are then memoised, as for the later Newton iterates).
//! - `substep/*`: one accepted substep in each solver mode (the cost of advancing over many
//!   substeps divided by the number of accepted substeps, rejected trials included).
//! - `per_simulated_second/*`: wall time per simulated second, measured over 20 ms of
//!   simulated time through `Simulation::advance` and scaled by 50 (the cost is linear in the
//!   simulated time, see tests/no_alloc.rs). Successive iterations take successive 20 ms
//!   windows of 50–550 ms in turn (the settled states at their starts are kept), so the
//!   figure is that of the case's half second rather than of one window: windows differ in
//!   their substeps and their cost per substep (the one at 50–70 ms, repeated, measured 10–12 %
//!   below the median of 13 other windows per simulated second in session 27).
//!
//! Run: `cargo bench --bench hot_path` (about a minute).

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};
use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::{Config, SolverMethod};
use idle_rattle::solver::Evaluation;
use idle_rattle::Simulation;

/// Communication step of the benchmarks [s].
const COMMUNICATION_STEP: f64 = 1e-4;
/// Simulated time before measuring [s] (past the start-up transient of the films).
const SETTLE: f64 = 0.05;
/// Simulated time per measured iteration of the per-simulated-second benches [s].
const WINDOW: f64 = 0.02;
/// Windows of [`WINDOW`] after [`SETTLE`] that the per-simulated-second benches take in turn.
const WINDOWS: usize = 25;

fn config(method: SolverMethod) -> Config {
    let mut cfg = Config::reference().expect("reference transaxle");
    cfg.solver.method = method;
    if method == SolverMethod::ThesisFixed {
        cfg.solver.fixed_step = 1e-6;
    }
    cfg
}

/// A simulation of the idle case advanced to `SETTLE` with communication steps of 1e-4 s.
fn settled(method: SolverMethod) -> (Simulation, IdleExcitation) {
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(config(method)).expect("simulation");
    sim.initialize(0.0, &x.at(0.0)).expect("initialize");
    advance_by(&mut sim, &x, SETTLE);
    (sim, x)
}

/// Advance by `span` seconds in communication steps, inputs sampled at each step's start.
fn advance_by(sim: &mut Simulation, x: &IdleExcitation, span: f64) -> u64 {
    let t0 = sim.time();
    let steps = (span / COMMUNICATION_STEP).round() as usize;
    let mut substeps = 0;
    for k in 0..steps {
        let t = t0 + k as f64 * COMMUNICATION_STEP;
        sim.advance(t0 + (k + 1) as f64 * COMMUNICATION_STEP, &x.at(t))
            .expect("advance");
        substeps += sim.stats().accepted;
    }
    substeps
}

fn evaluate(c: &mut Criterion) {
    let (sim, _) = settled(SolverMethod::Adaptive);
    let st = *sim.state();
    let mut dynamics = sim.dynamics().clone();
    let mut out = Evaluation::default();
    // Two states 1 µs apart on the trajectory: alternating between them, every evaluation
    // meets a new mesh position (the contact sets are recomputed, as at the first iterate of
    // a substep and at every thesis-mode step).
    let dt = 1e-6;
    let states = [
        (st.t, st.q, st.v),
        (st.t + dt, st.q + st.v * dt, st.v + st.a * dt),
    ];
    let mut group = c.benchmark_group("evaluate");
    group
        .sample_size(30)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(2));
    for (name, jacobian) in [
        ("force_and_jacobian_11dof", true),
        ("force_only_11dof", false),
    ] {
        let mut k = 0usize;
        group.bench_function(name, |b| {
            b.iter(|| {
                let (t, q, v) = &states[k & 1];
                k += 1;
                dynamics
                    .evaluate(black_box(*t), black_box(q), v, jacobian, &mut out)
                    .expect("evaluate");
                black_box(&out);
            })
        });
    }
    // The same state again: the later Newton iterates of a production substep, which find
    // the contact sets of the input-driven pairs memoised.
    group.bench_function("force_only_11dof_same_time", |b| {
        b.iter(|| {
            dynamics
                .evaluate(black_box(st.t), black_box(&st.q), &st.v, false, &mut out)
                .expect("evaluate");
            black_box(&out);
        })
    });
    group.finish();
}

/// Time per accepted substep: advance a copy of the settled simulation until `iters`
/// substeps have been accepted (whole communication steps; the surplus is counted).
fn substep(c: &mut Criterion) {
    let mut group = c.benchmark_group("substep");
    group
        .sample_size(20)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(3));
    for (name, method) in [
        ("production", SolverMethod::Adaptive),
        ("thesis_1us", SolverMethod::ThesisFixed),
    ] {
        let (base, x) = settled(method);
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut sim = base.clone();
                let mut substeps = 0u64;
                let mut k = 0usize;
                let t0 = sim.time();
                let start = Instant::now();
                while substeps < iters {
                    let t = t0 + k as f64 * COMMUNICATION_STEP;
                    sim.advance(t + COMMUNICATION_STEP, &x.at(t))
                        .expect("advance");
                    substeps += sim.stats().accepted;
                    k += 1;
                }
                let elapsed = start.elapsed();
                // Scale to exactly `iters` substeps.
                elapsed.mul_f64(iters as f64 / substeps as f64)
            })
        });
    }
    group.finish();
}

/// Wall time per simulated second (each iteration simulates `WINDOW` and is scaled).
fn per_simulated_second(c: &mut Criterion) {
    let mut group = c.benchmark_group("per_simulated_second");
    group
        .sample_size(10)
        .warm_up_time(Duration::from_millis(500))
        .measurement_time(Duration::from_secs(5));
    for (name, method) in [
        ("production", SolverMethod::Adaptive),
        ("thesis_1us", SolverMethod::ThesisFixed),
    ] {
        let (mut sim, x) = settled(method);
        let mut bases = Vec::with_capacity(WINDOWS);
        for _ in 0..WINDOWS {
            bases.push(sim.clone());
            advance_by(&mut sim, &x, WINDOW);
        }
        let mut next = 0usize;
        group.bench_function(name, |b| {
            b.iter_custom(|iters| {
                let mut total = Duration::ZERO;
                for _ in 0..iters {
                    let mut sim = bases[next].clone();
                    next = (next + 1) % WINDOWS;
                    let start = Instant::now();
                    black_box(advance_by(&mut sim, &x, WINDOW));
                    total += start.elapsed();
                }
                total.mul_f64(1.0 / WINDOW)
            })
        });
    }
    group.finish();
}

criterion_group!(benches, evaluate, substep, per_simulated_second);
criterion_main!(benches);
