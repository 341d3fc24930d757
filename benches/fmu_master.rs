//! The packaged FMU driven by a compiled master (issue 5): the same loop as
//! scripts/bench_fmu.py — per communication step `fmi2SetReal` (input-shaft angle, speed,
//! acceleration, jerk, oil temperature), `fmi2DoStep`, `fmi2GetReal` (the 7 wheel
//! accelerations and the 7 minimum drive films) — but from Rust through the `fmi` importer
//! crate (unzip, fmi-schema model description, the FMU's shared library loaded with its C
//! ABI), as a C/C++ master such as OMSimulator or libcosim would call it.
//!
//! It separates what the FMU costs outside `fmi2DoStep` (its setReal/getReal and the FMI
//! layer's checks) from what a Python master adds: fmpy's share outside doStep is measured by
//! scripts/bench_fmu.py in the same `scripts/bench.sh` run.
//!
//! Case: reference transaxle, `IdleExcitation::thesis_case_1()` (810 rpm, default engine
//! orders, 39.4 °C), inputs sampled at each step's start, 0.2 s settling then a 0.5 s window,
//! communication steps 1e-4 s and 1e-3 s. Each doStep is timed with `Instant`; the rest of
//! the loop (set/get, the timer) is "outside". Accuracy beside each timing: RMS wheel
//! accelerations (at the communication points of the window) and minimum drive films (over
//! the window) against a converged reference computed in the same run with the library
//! (production mode at a tolerance 100× tighter, 1e-11 m, step cap 2e-6 s, 1e-4 s steps), as the other
//! benches do. Median of `--repeats` runs (default 5).
//!
//! Run: `cargo run --release -p fmu-build && cargo bench --bench fmu_master`
//! (`-- --json FILE` writes the results; `-- --quick` shortens the window).

mod support;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use support::median;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::{Config, PAIRS};
use idle_rattle::Simulation;

fn fmu_path() -> PathBuf {
    std::env::var_os("IDLE_RATTLE_FMU")
        .map(PathBuf::from)
        .unwrap_or_else(|| {
            std::env::var_os("CARGO_TARGET_DIR")
                .map(PathBuf::from)
                .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
                .join("fmu")
                .join("IdleRattle.fmu")
        })
}

fn vr(name: &str) -> u32 {
    idle_rattle::fmi2::variables::by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// RMS wheel acceleration over the window's communication points, minimum drive film over
/// the window, per pair.
#[derive(Debug, Clone, Copy)]
struct Statistics {
    rms: [f64; PAIRS],
    min_film: [f64; PAIRS],
}

/// Accumulates [`Statistics`] from the outputs at each communication point of the window.
#[derive(Debug, Clone, Copy)]
struct Accumulator {
    sum_sq: [f64; PAIRS],
    samples: usize,
    min_film: [f64; PAIRS],
}

impl Accumulator {
    fn new() -> Self {
        Self {
            sum_sq: [0.0; PAIRS],
            samples: 0,
            min_film: [f64::INFINITY; PAIRS],
        }
    }
    fn add(&mut self, acceleration: &[f64], min_film: &[f64]) {
        for i in 0..PAIRS {
            self.sum_sq[i] += acceleration[i] * acceleration[i];
            self.min_film[i] = self.min_film[i].min(min_film[i]);
        }
        self.samples += 1;
    }
    fn finish(&self) -> Statistics {
        Statistics {
            rms: std::array::from_fn(|i| (self.sum_sq[i] / self.samples as f64).sqrt()),
            min_film: self.min_film,
        }
    }
}

/// The converged reference: the library in production mode at 1e-11 m with a 2e-6 s step cap
/// (at the default cap most substeps sit at the cap, which then sets the accuracy), 1e-4 s
/// steps, with
/// the plain trapezoidal rule (no jump correction, which the FMU's default uses); statistics
/// sampled every `stride` steps (to compare with a run at stride × 1e-4 s).
fn reference(settle: f64, window: f64, strides: &[usize]) -> Vec<Statistics> {
    let x = IdleExcitation::thesis_case_1();
    let mut cfg = Config::reference().expect("reference transaxle");
    cfg.solver.tolerance = 1e-11;
    cfg.solver.max_step = 2e-6;
    cfg.solver.jump_correction = false;
    let mut sim = Simulation::new(cfg).expect("simulation");
    sim.initialize(0.0, &x.at(0.0)).expect("initialize");
    let dt = 1e-4;
    let first = (settle / dt).round() as usize;
    let n = ((settle + window) / dt).round() as usize;
    let mut acc: Vec<Accumulator> = strides.iter().map(|_| Accumulator::new()).collect();
    let mut min_since = [[f64::INFINITY; PAIRS]; 8];
    for k in 0..n {
        sim.advance((k + 1) as f64 * dt, &x.at(k as f64 * dt))
            .expect("advance");
        let o = sim.outputs();
        for (j, &stride) in strides.iter().enumerate() {
            for (m, &film) in min_since[j].iter_mut().zip(&o.min_drive_film) {
                *m = m.min(film);
            }
            // Row k is the state at (k + 1) dt: a communication point of the coarser grid
            // when (k + 1) is a multiple of the stride; its minimum covers the stride.
            if k >= first && (k + 1) % stride == 0 {
                acc[j].add(&o.wheel_acceleration, &min_since[j]);
            }
            if (k + 1) % stride == 0 {
                min_since[j] = [f64::INFINITY; PAIRS];
            }
        }
    }
    acc.iter().map(Accumulator::finish).collect()
}

/// Timings of one run of the master loop (after initialisation).
#[derive(Debug, Clone, Copy)]
struct Timing {
    wall: Duration,
    do_step: Duration,
    set_real: Duration,
    get_real: Duration,
    steps: usize,
}

/// One run of the FMU: timings of the loop and statistics. The inputs are computed before the
/// loop (as scripts/bench_fmu.py does), so the loop holds only the three FMI calls.
fn run_fmu(import: &Fmi2Import, step: f64, settle: f64, window: f64) -> (Timing, Statistics) {
    let x = IdleExcitation::thesis_case_1();
    let mut inst = import
        .instantiate_cs("bench", false, false)
        .expect("instantiate");
    let inputs = [
        vr("input_shaft.angle"),
        vr("input_shaft.speed"),
        vr("input_shaft.acceleration"),
        vr("input_shaft.jerk"),
        vr("oil_temperature"),
    ];
    let mut outputs: Vec<u32> = (1..=PAIRS)
        .map(|i| vr(&format!("wheel[{i}].acceleration")))
        .collect();
    outputs.extend((1..=PAIRS).map(|i| vr(&format!("mesh[{i}].min_film_thickness"))));
    let mut values = vec![0.0; outputs.len()];
    let n = ((settle + window) / step).round() as usize;
    let first = (settle / step).round() as usize;
    let mut acc = Accumulator::new();
    let rows: Vec<[f64; 5]> = (0..n)
        .map(|k| {
            let u = x.at(k as f64 * step);
            [u.angle, u.speed, u.acceleration, u.jerk, u.oil_temperature]
        })
        .collect();
    let i0 = x.at(0.0);
    inst.set_real(
        &inputs,
        &[
            i0.angle,
            i0.speed,
            i0.acceleration,
            i0.jerk,
            i0.oil_temperature,
        ],
    )
    .expect("set initial inputs");
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");
    let (mut in_do_step, mut in_set, mut in_get) = (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    let start = Instant::now();
    for (k, row) in rows.iter().enumerate() {
        let t = k as f64 * step;
        let ts = Instant::now();
        inst.set_real(&inputs, row).expect("set inputs");
        let t0 = Instant::now();
        in_set += t0 - ts;
        inst.do_step(t, step, true)
            .unwrap_or_else(|e| panic!("doStep at {t}: {e:?}"));
        let t1 = Instant::now();
        in_do_step += t1 - t0;
        inst.get_real(&outputs, &mut values).expect("get outputs");
        in_get += t1.elapsed();
        if k >= first {
            acc.add(&values[..PAIRS], &values[PAIRS..]);
        }
    }
    let wall = start.elapsed();
    inst.terminate().expect("terminate");
    let timing = Timing {
        wall,
        do_step: in_do_step,
        set_real: in_set,
        get_real: in_get,
        steps: n,
    };
    (timing, acc.finish())
}

/// The largest relative deviation over the pairs; NaN when any pair's is.
fn max_relative_deviation(a: &[f64; PAIRS], b: &[f64; PAIRS]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x / y - 1.0).abs())
        .fold(0.0, support::worse)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let quick = args.iter().any(|a| a == "--quick");
    let json = args
        .iter()
        .position(|a| a == "--json")
        .and_then(|i| args.get(i + 1).cloned());
    let repeats: usize = args
        .iter()
        .position(|a| a == "--repeats")
        .and_then(|i| args.get(i + 1))
        .and_then(|s| s.parse().ok())
        .unwrap_or(if quick { 1 } else { 5 });
    let (settle, window) = if quick { (0.05, 0.1) } else { (0.2, 0.5) };
    let path = fmu_path();
    if !path.is_file() {
        eprintln!(
            "fmu_master: {} is missing (build it: cargo run --release -p fmu-build)",
            path.display()
        );
        std::process::exit(1);
    }
    let import: Fmi2Import = fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("importing {}: {e}", path.display()));
    assert_eq!(
        import.model_description().guid,
        idle_rattle::fmi2::guid(),
        "{} is stale (built from another variable table): run `cargo run --release -p fmu-build`",
        path.display()
    );
    let steps = [1e-4, 1e-3];
    let strides: Vec<usize> = steps
        .iter()
        .map(|s| (s / 1e-4_f64).round() as usize)
        .collect();
    let references = reference(settle, window, &strides);
    println!(
        "FMU through a compiled master (fmi importer crate), 11-DOF idle case, {settle} s settle + \
         {window} s window, median of {repeats}; accuracy against production at 1e-11 m, max_step 2e-6 s"
    );
    println!(
        "{:<12} {:>14} {:>15} {:>23} {:>10} {:>9} {:>9}",
        "comm. step",
        "ms/sim-second",
        "doStep µs/call",
        "setReal+getReal µs/step",
        "outside",
        "ΔRMS",
        "Δmin h"
    );
    let mut rows = Vec::new();
    for (&step, reference) in steps.iter().zip(&references) {
        let mut walls = Vec::new();
        let mut shares = Vec::new();
        let mut per_call = Vec::new();
        let mut set_get = Vec::new();
        let mut stats = None;
        for _ in 0..repeats {
            let (timing, s) = run_fmu(&import, step, settle, window);
            let wall = timing.wall.as_secs_f64();
            walls.push(wall / (settle + window) * 1e3);
            shares.push(1.0 - timing.do_step.as_secs_f64() / wall);
            per_call.push(timing.do_step.as_secs_f64() / timing.steps as f64 * 1e6);
            set_get.push(
                (timing.set_real + timing.get_real).as_secs_f64() / timing.steps as f64 * 1e6,
            );
            stats = Some(s);
        }
        let s = stats.expect("at least one run");
        let d_rms = max_relative_deviation(&s.rms, &reference.rms);
        let d_min = max_relative_deviation(&s.min_film, &reference.min_film);
        let (ms, share, call, sg) = (
            median(walls),
            median(shares),
            median(per_call),
            median(set_get),
        );
        println!(
            "{:<12} {:>14.1} {:>15.2} {:>23.3} {:>9.2}% {:>8.3}% {:>8.3}%",
            format!("{step:e} s"),
            ms,
            call,
            sg,
            100.0 * share,
            100.0 * d_rms,
            100.0 * d_min
        );
        rows.push(format!(
            "{{\"step\": {step:e}, \"ms_per_simulated_second\": {ms}, \"do_step_us\": {call}, \
             \"set_get_us\": {sg}, \"outside_do_step_share\": {share}, \
             \"max_rel_dev_rms\": {d_rms}, \"max_rel_dev_min_film\": {d_min}}}"
        ));
    }
    if let Some(file) = json {
        let text = format!(
            "{{\"settle_s\": {settle}, \"window_s\": {window}, \"repeats\": {repeats}, \"results\": [{}]}}\n",
            rows.join(", ")
        );
        std::fs::write(&file, text).unwrap_or_else(|e| panic!("writing {file}: {e}"));
    }
}
