//! A long run in one instance through the C ABI (issue 6): the idle excitation of the
//! thesis's first vehicle case, communication step 1 ms, and at every communication point
//! - the status is fmi2OK;
//! - time is exact: fmi2LastSuccessfulTime is bit for bit (k+1)·h, the product the master
//!   computes itself (the FMU counts steps, it does not add them up: see `Clock`), so the
//!   master's communication points never drift away from the FMU's;
//!
//! and every 1000 points
//! - every output is finite, every film in (0, backlash];
//! - the 1st wheel still follows its pinion: |φ_w − (z_p / z_w) φ_in| stays below the
//!   backlash over the wheel's operating pitch radius (0.15 mm / 63.03 mm = 2.4 mrad) plus 1 mrad of
//!   margin, with φ_in the master's own input angle (no secular drift in 600 s);
//! - memory is flat: no heap allocation at all inside fmi2SetReal / fmi2DoStep after the
//!   first second (counted by this test's global allocator), the live heap is the same at the
//!   end as after the first tenth of the run, and the resident set grows by less than 1 MiB.
//!
//! Length: `IDLE_RATTLE_LONG_RUN_S` simulated seconds; default 25 s in release (under 1 s of
//! wall time; 2 s in a debug build). The full run by hand:
//! `IDLE_RATTLE_LONG_RUN_S=600 cargo test --release --test robustness_long -- --nocapture`
//! (about 20 s: 18.9 s in session 20; it prints the numbers).

mod robustness_support;

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicI64, AtomicU64, Ordering};

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::fmi2::ffi::fmi2DoStep;
use idle_rattle::fmi2::types::fmi2False;
use robustness_support::*;

/// Counts allocations and live heap bytes.
struct Counting;

static ALLOCATIONS: AtomicU64 = AtomicU64::new(0);
static LIVE_BYTES: AtomicI64 = AtomicI64::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        LIVE_BYTES.fetch_add(layout.size() as i64, Ordering::Relaxed);
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        LIVE_BYTES.fetch_sub(layout.size() as i64, Ordering::Relaxed);
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::Relaxed);
        LIVE_BYTES.fetch_add(new_size as i64 - layout.size() as i64, Ordering::Relaxed);
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Resident set size [bytes] from /proc/self/statm (pages × 4096; Linux). Panics where it
/// cannot be read, rather than return 0 and pass the memory check on nothing.
fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| {
            s.split_whitespace()
                .nth(1)
                .and_then(|p| p.parse::<u64>().ok())
        })
        .map(|pages| pages * 4096)
        .expect("/proc/self/statm gives the resident set size (Linux); without it the memory check would be vacuous")
}

#[test]
fn long_run_time_exact_memory_flat_results_finite() {
    let default_s = if cfg!(debug_assertions) { 2.0 } else { 25.0 };
    let seconds: f64 = std::env::var("IDLE_RATTLE_LONG_RUN_S")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default_s);
    let h = 1e-3;
    let steps = (seconds / h).round() as u64;
    assert!(steps >= 2000, "run at least 2 s");
    let excitation = IdleExcitation::thesis_case_1();
    // 1st pair: z_p / z_w = 13 / 48; wheel pitch radius at the operating centre distance
    // a z_w / (z_p + z_w) = 80.1 × 48 / 61 = 63.03 mm; backlash 150 µm (reference file).
    let ratio = 13.0 / 48.0;
    let follow_bound = 150e-6 / (80.1e-3 * 48.0 / 61.0) + 1e-3;

    let f = Fmu::new("long-run", false);
    assert_eq!(f.init(0.0, &excitation.at(0.0)), OK, "{:?}", f.messages());
    let wall = std::time::Instant::now();
    let mut rss_after_tenth = 0;
    let mut heap_after_tenth = 0;
    let mut allocations_in_steps = 0u64;
    let mut max_lag: f64 = 0.0;
    let rss_start = resident_bytes();
    for k in 0..steps {
        let t = k as f64 * h;
        let before = ALLOCATIONS.load(Ordering::Relaxed);
        let inputs = excitation.at(t);
        let s = f.set_inputs(&inputs);
        let status = if s == OK {
            unsafe { fmi2DoStep(f.c, t, h, fmi2False) }
        } else {
            s
        };
        let after = ALLOCATIONS.load(Ordering::Relaxed);
        assert_eq!(status, OK, "t = {t}: {:?}", f.messages());
        if t >= 1.0 {
            allocations_in_steps += after - before;
        }
        let t_next = (k + 1) as f64 * h;
        let last = f.last_successful_time();
        assert_eq!(
            last.to_bits(),
            t_next.to_bits(),
            "step {k}: fmi2LastSuccessfulTime {last:?} is not (k+1)·h = {t_next:?}"
        );
        if (k + 1) % 1000 == 0 {
            for (name, value) in f.outputs() {
                assert!(value.is_finite(), "t = {t_next}: `{name}` = {value}");
            }
            for i in 1..=7 {
                let film = f.get_real(&format!("mesh[{i}].film_thickness"));
                let backlash = f.get_real(&format!("mesh[{i}].effective_backlash"));
                assert!(film > 0.0 && film <= backlash, "mesh[{i}]: film {film} m");
            }
            let lag = f.get_real("wheel[1].angle") - ratio * excitation.at(t_next).angle;
            max_lag = max_lag.max(lag.abs());
            assert!(
                lag.abs() < follow_bound,
                "t = {t_next}: the 1st wheel is {lag} rad off its pinion (bound {follow_bound})"
            );
        }
        if k + 1 == steps / 10 {
            rss_after_tenth = resident_bytes();
            heap_after_tenth = LIVE_BYTES.load(Ordering::Relaxed);
        }
    }
    let elapsed = wall.elapsed().as_secs_f64();
    let rss_end = resident_bytes();
    let heap_end = LIVE_BYTES.load(Ordering::Relaxed);
    eprintln!(
        "long run: {seconds} s simulated in {elapsed:.1} s wall ({steps} steps of {h} s); RSS \
         {:.1} MiB at start, {:.1} MiB after a tenth, {:.1} MiB at the end; live heap {} B \
         after a tenth, {} B at the end; {allocations_in_steps} allocations inside \
         fmi2SetReal/fmi2DoStep after 1 s; largest 1st-wheel lag {max_lag:.3e} rad",
        rss_start as f64 / 1048576.0,
        rss_after_tenth as f64 / 1048576.0,
        rss_end as f64 / 1048576.0,
        heap_after_tenth,
        heap_end
    );
    assert_eq!(
        allocations_in_steps, 0,
        "fmi2SetReal/fmi2DoStep allocate on the hot path"
    );
    assert_eq!(
        heap_end, heap_after_tenth,
        "the live heap changed during the run"
    );
    assert!(
        rss_end <= rss_after_tenth + 1024 * 1024,
        "RSS grew from {rss_after_tenth} to {rss_end} bytes"
    );
}
