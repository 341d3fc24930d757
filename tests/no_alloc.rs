//! Issue 5: the hot path does not allocate, and its cost is linear in the simulated time.
//!
//! - A counting `#[global_allocator]` (per thread, so the test harness's other threads do not
//!   count) shows zero heap allocations inside `Simulation::advance` after the first call, in
//!   both solver modes, and inside `fmi2DoStep` (the exported C functions of
//!   `idle_rattle::fmi2::ffi` called directly as Rust functions, with a logger that records
//!   nothing).
//! - Linear cost: the CPU time of this thread per simulated second of the 11-DOF idle case
//!   over 10 s of simulated time (after a 0.2 s settling transient, untimed), timed in 1 s
//!   pieces, agrees within 10 % with that of fresh 1 s runs timed beside each piece (paired,
//!   so that a drifting host moves both alike; three measurements before failing, see
//!   `check_linear`), and the work per simulated second (substeps, evaluations) of both
//!   within 2 %, with no retry; `linear_cost_up_to_60_s` adds the 60 s case (`#[ignore]`,
//!   run by hand with `cargo test --release --test no_alloc -- --ignored`). Memory stays
//!   flat: the resident set size (/proc/self/statm) after each run is within 1 MiB of the
//!   one before it.
//!
//! The tests take one lock each, so that the timing and the RSS are not disturbed by the
//! other tests of this file. Run with `--release`: the timing test is skipped in debug builds
//! (the numbers would say nothing about the product).

use std::alloc::{GlobalAlloc, Layout, System as SystemAllocator};
use std::cell::Cell;
use std::ffi::{c_void, CString};
use std::ptr::null_mut;
use std::sync::Mutex;

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::fmi2::ffi::{
    fmi2DoStep, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2FreeInstance,
    fmi2GetReal, fmi2Instantiate, fmi2SetBoolean, fmi2SetReal, fmi2SetupExperiment,
};
use idle_rattle::fmi2::types::{
    fmi2Boolean, fmi2CallbackFunctions, fmi2CallbackLogger, fmi2ComponentEnvironment, fmi2False,
    fmi2Status, fmi2Status_fmi2OK, fmi2String, fmi2True, fmi2Type_fmi2CoSimulation,
    fmi2ValueReference,
};
use idle_rattle::fmi2::variables;
use idle_rattle::simulation::{Config, SolverMethod};
use idle_rattle::Simulation;

// ---------------------------------------------------------------------------------------------
// Counting allocator (per thread).

struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    if COUNTING.try_with(|c| c.get()).unwrap_or(false) {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { SystemAllocator.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        unsafe { SystemAllocator.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        unsafe { SystemAllocator.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { SystemAllocator.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Heap allocations (alloc, alloc_zeroed, realloc) made by `f` on this thread.
fn allocations_during(f: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get())
}

/// The counter counts: an allocation inside the closure is seen (guards the tests below
/// against a counter that never fires).
#[test]
fn the_counter_sees_an_allocation() {
    let _guard = serial();
    let n = allocations_during(|| {
        let v: Vec<u64> = std::hint::black_box(vec![1, 2, 3]);
        drop(v);
    });
    assert_eq!(n, 1);
}

/// One test at a time in this file (timing and RSS are process-wide).
fn serial() -> std::sync::MutexGuard<'static, ()> {
    static LOCK: Mutex<()> = Mutex::new(());
    LOCK.lock().unwrap_or_else(|poisoned| poisoned.into_inner())
}

// ---------------------------------------------------------------------------------------------
// Simulation::advance.

const DT: f64 = 1e-4;

fn idle_simulation(method: SolverMethod) -> (Simulation, IdleExcitation) {
    let mut cfg = Config::reference().unwrap();
    cfg.solver.method = method;
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(cfg).unwrap();
    sim.initialize(0.0, &x.at(0.0)).unwrap();
    (sim, x)
}

/// Advance over communication steps `first..last` (step k covers [k DT, (k + 1) DT]).
fn advance_steps(sim: &mut Simulation, x: &IdleExcitation, first: usize, last: usize) {
    advance_counting(sim, x, first, last);
}

#[test]
fn advance_allocates_nothing_after_the_first_call() {
    let _guard = serial();
    for method in [SolverMethod::Adaptive, SolverMethod::ThesisFixed] {
        let (mut sim, x) = idle_simulation(method);
        advance_steps(&mut sim, &x, 0, 1);
        let steps = if method == SolverMethod::Adaptive {
            500
        } else {
            50
        };
        let mut substeps = 0;
        let n = allocations_during(|| {
            for k in 1..=steps {
                sim.advance((k + 1) as f64 * DT, &x.at(k as f64 * DT))
                    .unwrap();
                substeps += sim.stats().accepted;
            }
        });
        assert!(substeps > 0);
        assert_eq!(
            n, 0,
            "{method:?}: {n} heap allocations in {steps} calls of advance ({substeps} substeps)"
        );
    }
}

// ---------------------------------------------------------------------------------------------
// fmi2DoStep, called directly.

/// Messages the counting logger has received.
static MESSAGES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);

/// A logger that counts the messages it receives (allocating nothing). FMI's logger is
/// variadic and Rust cannot define a variadic function; one with the five fixed arguments is
/// called correctly by a variadic call on the x86-64 System V and AArch64 Linux ABIs (extra
/// arguments are ignored), as in tests/fmi_abi.rs.
extern "C" fn counting_logger(
    _env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    _status: fmi2Status,
    _category: fmi2String,
    _message: fmi2String,
) {
    MESSAGES.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
}

type FixedLogger =
    extern "C" fn(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String);

fn counting() -> fmi2CallbackLogger {
    as_variadic(counting_logger)
}

fn as_variadic(logger: FixedLogger) -> fmi2CallbackLogger {
    // SAFETY: see `counting_logger`.
    Some(unsafe {
        std::mem::transmute::<
            FixedLogger,
            unsafe extern "C" fn(
                fmi2ComponentEnvironment,
                fmi2String,
                fmi2Status,
                fmi2String,
                fmi2String,
                ...
            ),
        >(logger)
    })
}

fn vr(name: &str) -> fmi2ValueReference {
    variables::by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// `file://` URI of the repository's resources directory (no characters to escape there
/// except those percent-encoded here).
fn resources_uri() -> String {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("resources");
    let mut s = String::from("file://");
    for b in dir.to_string_lossy().as_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(b) {
            s.push(*b as char);
        } else {
            s.push_str(&format!("%{b:02X}"));
        }
    }
    s
}

#[test]
fn do_step_allocates_nothing() {
    let _guard = serial();
    // Logging off (the status categories only, which send nothing here), and all categories
    // on: the trace of every call and logSolver's line of every step are sent from buffers the
    // logger keeps, so they allocate nothing either (logEvents' lines are formatted the same
    // way, through `log_args`; this 30 ms window has no impact or regime change to send).
    for logging_on in [false, true] {
        do_step_allocates_nothing_with(logging_on);
    }
}

fn do_step_allocates_nothing_with(logging_on: bool) {
    let functions = fmi2CallbackFunctions {
        logger: counting(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut::<c_void>(),
    };
    let name = CString::new("no_alloc").unwrap();
    let guid = CString::new(variables::guid()).unwrap();
    let location = CString::new(resources_uri()).unwrap();
    let ok = fmi2Status_fmi2OK;
    let inputs = [
        vr("input_shaft.angle"),
        vr("input_shaft.speed"),
        vr("input_shaft.acceleration"),
        vr("input_shaft.jerk"),
        vr("oil_temperature"),
    ];
    let outputs: Vec<fmi2ValueReference> = (1..=7)
        .flat_map(|i| {
            [
                vr(&format!("wheel[{i}].acceleration")),
                vr(&format!("mesh[{i}].min_film_thickness")),
            ]
        })
        .collect();
    let mut values = vec![0.0; outputs.len()];
    let x = IdleExcitation::thesis_case_1();
    let builtin_excitation = vr("excitation.enabled");
    // Driven by the master's inputs, and by the FMU's built-in excitation (the inputs are then
    // ignored, the same calls made).
    for builtin in [false, true] {
        // SAFETY: every pointer is valid for the call (FMI 2.0 contract); the component is freed
        // at the end.
        unsafe {
            let c = fmi2Instantiate(
                name.as_ptr(),
                fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                location.as_ptr(),
                &functions,
                fmi2False,
                fmi2Boolean::from(logging_on),
            );
            assert!(!c.is_null(), "fmi2Instantiate failed");
            let on = fmi2Boolean::from(builtin);
            assert_eq!(fmi2SetBoolean(c, &builtin_excitation, 1, &on), ok);
            assert_eq!(
                fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                ok
            );
            assert_eq!(fmi2EnterInitializationMode(c), ok);
            let i0 = x.at(0.0);
            let start = [
                i0.angle,
                i0.speed,
                i0.acceleration,
                i0.jerk,
                i0.oil_temperature,
            ];
            assert_eq!(
                fmi2SetReal(c, inputs.as_ptr(), inputs.len(), start.as_ptr()),
                ok
            );
            assert_eq!(fmi2ExitInitializationMode(c), ok);
            // One master step: set inputs, do the step, get outputs.
            let step = |k: usize, values: &mut [f64]| {
                let t = k as f64 * DT;
                let i = x.at(t);
                let u = [i.angle, i.speed, i.acceleration, i.jerk, i.oil_temperature];
                assert_eq!(
                    fmi2SetReal(c, inputs.as_ptr(), inputs.len(), u.as_ptr()),
                    ok
                );
                let mut status = ok;
                let in_do_step = allocations_during(|| status = fmi2DoStep(c, t, DT, fmi2True));
                assert_eq!(status, ok);
                assert_eq!(
                    fmi2GetReal(c, outputs.as_ptr(), outputs.len(), values.as_mut_ptr()),
                    ok
                );
                in_do_step
            };
            step(0, &mut values);
            let mut total = 0;
            let messages_before = MESSAGES.load(std::sync::atomic::Ordering::Relaxed);
            for k in 1..300 {
                total += step(k, &mut values);
            }
            let messages = MESSAGES.load(std::sync::atomic::Ordering::Relaxed) - messages_before;
            assert!(values.iter().all(|v| v.is_finite()));
            assert_eq!(
                total, 0,
                "{total} heap allocations in 299 calls of fmi2DoStep (built-in excitation: \
                 {builtin}, logging on: {logging_on}; {messages} messages)"
            );
            // The control: with logging on, the calls did send messages (at least the trace
            // and logSolver's line of each fmi2DoStep, and the traces of the set/get calls).
            if logging_on {
                assert!(messages >= 4 * 299, "{messages} messages in 299 steps");
            } else {
                assert_eq!(messages, 0, "{messages} messages with logging off");
            }
            fmi2FreeInstance(c);
        }
    }
}

// ---------------------------------------------------------------------------------------------
// Linear cost and flat memory.

#[repr(C)]
struct Timespec {
    seconds: i64,
    nanoseconds: i64,
}

extern "C" {
    fn clock_gettime(clock: i32, time: *mut Timespec) -> i32;
}

/// CPU time of the calling thread [s] (CLOCK_THREAD_CPUTIME_ID): less disturbed than wall
/// time by the other processes on a shared machine.
fn thread_cpu_time() -> f64 {
    const CLOCK_THREAD_CPUTIME_ID: i32 = 3;
    let mut t = Timespec {
        seconds: 0,
        nanoseconds: 0,
    };
    // SAFETY: a valid pointer to a timespec-layout struct (x86-64 / AArch64 Linux).
    let rc = unsafe { clock_gettime(CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0, "clock_gettime(CLOCK_THREAD_CPUTIME_ID) failed");
    t.seconds as f64 + t.nanoseconds as f64 * 1e-9
}

/// Resident set size [bytes] from /proc/self/statm (second field, in pages of 4 KiB).
fn resident_bytes() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm
        .split_whitespace()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .expect("statm resident field");
    pages * 4096
}

/// Length of the pieces a long run is timed in, and of each short run beside it \[s\].
const PIECE: f64 = 1.0;

/// A fresh simulation settled for 0.2 s (untimed), at communication step `settle_steps`.
fn settled_simulation() -> (Simulation, IdleExcitation, usize) {
    let settle_steps = (0.2 / DT).round() as usize;
    let (mut sim, x) = idle_simulation(SolverMethod::Adaptive);
    advance_steps(&mut sim, &x, 0, settle_steps);
    (sim, x, settle_steps)
}

/// [`advance_steps`], returning the accepted substeps and evaluations taken.
fn advance_counting(
    sim: &mut Simulation,
    x: &IdleExcitation,
    first: usize,
    last: usize,
) -> (u64, u64) {
    let mut work = (0, 0);
    for k in first..last {
        sim.advance((k + 1) as f64 * DT, &x.at(k as f64 * DT))
            .unwrap();
        work.0 += sim.stats().accepted;
        work.1 += sim.stats().evaluations;
    }
    work
}

/// One run of `span` s, timed in pieces of [`PIECE`] s, each piece followed by a fresh,
/// settled run of [`PIECE`] s timed the same way (a paired measurement: the long run and the
/// short runs are timed at the same moments, so a host whose speed drifts over the minutes of
/// the measurement moves both alike). Returns the long run's and the short runs' CPU seconds
/// per simulated second, the long run's and one short run's substeps and evaluations per
/// simulated second, and the long run's RSS growth \[bytes\].
/// The span's and the 1 s runs' cost per simulated second in thread CPU time, the same in wall
/// time (`.5`), their work per simulated second, and the resident memory's growth.
#[allow(clippy::type_complexity)]
fn paired_cost(span: f64) -> (f64, f64, (f64, f64), (f64, f64), i64, (f64, f64)) {
    let (mut sim, x, mut step) = settled_simulation();
    let rss_before = resident_bytes() as i64;
    let piece_steps = (PIECE / DT).round() as usize;
    let pieces = (span / PIECE).round() as usize;
    let (mut long_cpu, mut short_cpu) = (0.0, 0.0);
    let (mut long_wall, mut short_wall) = (0.0, 0.0);
    let (mut work, mut short_work) = ((0, 0), (0, 0));
    for _ in 0..pieces {
        let (start, wall) = (thread_cpu_time(), std::time::Instant::now());
        let piece = advance_counting(&mut sim, &x, step, step + piece_steps);
        long_cpu += thread_cpu_time() - start;
        long_wall += wall.elapsed().as_secs_f64();
        work = (work.0 + piece.0, work.1 + piece.1);
        step += piece_steps;
        let (mut short, x_short, first) = settled_simulation();
        let (start, wall) = (thread_cpu_time(), std::time::Instant::now());
        // Every short run is the same deterministic run: its work is the 1 s reference.
        short_work = advance_counting(&mut short, &x_short, first, first + piece_steps);
        short_cpu += thread_cpu_time() - start;
        short_wall += wall.elapsed().as_secs_f64();
    }
    let simulated = pieces as f64 * PIECE;
    let grew = resident_bytes() as i64 - rss_before;
    let per_second = |w: (u64, u64), s: f64| (w.0 as f64 / s, w.1 as f64 / s);
    (
        long_cpu / simulated,
        short_cpu / simulated,
        per_second(work, simulated),
        per_second(short_work, PIECE),
        grew,
        (long_wall / simulated, short_wall / simulated),
    )
}

/// Largest over smallest, minus 1.
fn spread(values: &[f64]) -> f64 {
    let lo = values.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = values.iter().copied().fold(0.0, f64::max);
    hi / lo - 1.0
}

/// The cost per simulated second of a run of each of `spans`, over that of the fresh 1 s runs
/// timed beside it, and 1 (the 1 s runs) are all within 10 % of each other, the work (substeps and evaluations per simulated
/// second) of every span and of the 1 s runs within 2 %, and no run grows the RSS by 1 MiB.
///
/// The timing is paired ([`paired_cost`]) because the host's speed drifts: session 14 saw
/// the unpaired version (each span's runs timed at their own moments) measure the 60 s span
/// 8–18 % cheaper than the 1 s span three times in a row, with the work per second of every
/// 5 s window of the 60 s run equal to 0.5 %, while the host's speed moved from 39 to 64 ms
/// per simulated second within the hour. A spread above 10 % is measured again, and only a
/// third failure (which a cost growing with the simulated time always gives) fails the test.
fn check_linear(spans: &[f64]) {
    let mut attempts = Vec::new();
    for _ in 0..3 {
        let mut ratios = Vec::new();
        let (mut substeps, mut evaluations) = (Vec::new(), Vec::new());
        let mut costs = Vec::new();
        let mut growths_kib = Vec::new();
        let mut wall_ratios = Vec::new();
        for &span in spans {
            let (long, short, work, short_work, growth, wall) = paired_cost(span);
            wall_ratios.push(wall.0 / wall.1);
            if substeps.is_empty() {
                substeps.push(short_work.0);
                evaluations.push(short_work.1);
            }
            assert!(
                growth < 1 << 20,
                "resident memory grew by {growth} bytes during a {span} s run"
            );
            growths_kib.push(growth / 1024);
            ratios.push(long / short);
            costs.push(((long * 1e5).round() / 1e2, (short * 1e5).round() / 1e2));
            substeps.push(work.0);
            evaluations.push(work.1);
        }
        eprintln!(
            "spans {spans:?} s: CPU time per simulated second (span, the 1 s runs beside it) \
             {costs:?} ms, ratios {ratios:.3?}; substeps per s (1 s, spans) {substeps:?}, \
             evaluations per s {evaluations:?}; resident memory growth {growths_kib:?} KiB; \
             the same ratios in wall time (not judged: the guest can be descheduled) \
             {wall_ratios:.3?}"
        );
        // The work is deterministic: no retry.
        assert!(
            spread(&substeps) < 0.02 && spread(&evaluations) < 0.02,
            "work per simulated second grows with the span: substeps {substeps:?}, \
             evaluations {evaluations:?}"
        );
        // Within 10 % of each other, the 1 s runs (ratio 1) included: 0.91 and 1.09 are each
        // within 10 % of the 1 s runs but 20 % apart, and fail.
        let mut all = vec![1.0];
        all.extend(&ratios);
        let ok = spread(&all) < 0.10;
        attempts.push(ratios);
        if ok {
            return;
        }
    }
    panic!(
        "cost per simulated second of runs of {spans:?} s over that of the 1 s runs timed \
         beside them: these ratios and 1 are not within 10 % of each other in three \
         measurements: {attempts:?}"
    );
}

#[test]
#[cfg_attr(debug_assertions, ignore = "a timing check: run with --release")]
fn linear_cost_and_flat_memory() {
    let _guard = serial();
    check_linear(&[10.0]);
}

#[test]
#[ignore = "slow (about 160 s simulated, 8 s of CPU): run by hand with --release -- --ignored"]
fn linear_cost_up_to_60_s() {
    let _guard = serial();
    check_linear(&[10.0, 60.0]);
}
