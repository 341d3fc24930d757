//! Tests of the Newmark integrators (src/solver/newmark.rs) on small test systems with
//! closed-form or independently known solutions. Every system has N = 11 coordinates; the ones
//! a test does not use are held.

use std::alloc::{GlobalAlloc, Layout, System as SystemAllocator};
use std::cell::Cell;
use std::f64::consts::PI;

use idle_rattle::solver::newmark::{
    advance_adaptive, advance_thesis, initial_state, AdaptiveSettings, ThesisSettings, THESIS_BETA,
    TRAPEZOIDAL_BETA,
};
use idle_rattle::solver::{
    Evaluation, Jumps, Matrix, NewmarkState, Rejection, StepStats, System, Vector, N,
};

// ---------------------------------------------------------------------------------------------
// Counting allocator: counts heap allocations made by the current thread while counting is on
// (per thread, so tests running in parallel do not disturb each other).

struct CountingAllocator;

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
    static ALLOCATIONS: Cell<u64> = const { Cell::new(0) };
}

fn note_allocation() {
    let counting = COUNTING.try_with(|c| c.get()).unwrap_or(false);
    if counting {
        let _ = ALLOCATIONS.try_with(|n| n.set(n.get() + 1));
    }
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        SystemAllocator.alloc(layout)
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        note_allocation();
        SystemAllocator.alloc_zeroed(layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note_allocation();
        SystemAllocator.realloc(ptr, layout, new_size)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        SystemAllocator.dealloc(ptr, layout)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Heap allocations made by `f` on this thread.
fn allocations_during(f: impl FnOnce()) -> u64 {
    ALLOCATIONS.with(|n| n.set(0));
    COUNTING.with(|c| c.set(true));
    f();
    COUNTING.with(|c| c.set(false));
    ALLOCATIONS.with(|n| n.get())
}

// ---------------------------------------------------------------------------------------------
// Test systems.

/// `active[i]` true only for the listed coordinates.
fn active_only(list: &[usize]) -> [bool; N] {
    let mut active = [false; N];
    for &i in list {
        active[i] = true;
    }
    active
}

/// M q̈ = F(t) − K q − C q̇, optionally refusing states with q[coordinate] > limit.
struct LinearSystem {
    mass: Vector,
    active: [bool; N],
    weights: Vector,
    stiffness: Matrix,
    damping: Matrix,
    forcing: fn(f64) -> Vector,
    /// (coordinate, limit, mesh index reported).
    reject_above: Option<(usize, f64, usize)>,
    /// (t, q[0]) of every accepted step, when recording.
    record: Option<Vec<(f64, f64)>>,
    accepted_h_min: f64,
}

fn no_forcing(_t: f64) -> Vector {
    Vector::zeros()
}

impl LinearSystem {
    /// One active coordinate (0): m q̈ + c q̇ + k q = F(t).
    fn oscillator(m: f64, c: f64, k: f64) -> Self {
        let mut stiffness = Matrix::zeros();
        let mut damping = Matrix::zeros();
        stiffness[(0, 0)] = k;
        damping[(0, 0)] = c;
        let mut mass = Vector::repeat(1.0);
        mass[0] = m;
        Self {
            mass,
            active: active_only(&[0]),
            weights: Vector::repeat(1.0),
            stiffness,
            damping,
            forcing: no_forcing,
            reject_above: None,
            record: None,
            accepted_h_min: f64::INFINITY,
        }
    }
}

impl System for LinearSystem {
    fn mass(&self) -> &Vector {
        &self.mass
    }
    fn active(&self) -> &[bool; N] {
        &self.active
    }
    fn error_weights(&self) -> &Vector {
        &self.weights
    }
    fn evaluate(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        if let Some((i, limit, mesh)) = self.reject_above {
            if q[i] > limit {
                return Err(Rejection {
                    mesh: Some(mesh),
                    cause: "test wall passed",
                });
            }
        }
        out.force = (self.forcing)(t) - self.stiffness * q - self.damping * v;
        if jacobian {
            out.d_force_dq = -self.stiffness;
            out.d_force_dv = -self.damping;
        }
        Ok(())
    }
    fn on_accept(&mut self, t: f64, h: f64, q: &Vector, _v: &Vector, _a: &Vector) {
        self.accepted_h_min = self.accepted_h_min.min(h);
        if let Some(record) = self.record.as_mut() {
            record.push((t, q[0]));
        }
    }
}

/// A film-like 1-DOF system in the gap g = q[0] [m]: a mass pushed shut by a constant load
/// against a hydrodynamic film whose force ∝ 1/g with squeeze damping ∝ −ġ/g^{1.5}:
/// m g̈ = A/g − B ġ/g^{1.5} − F. Refuses g ≤ 0 (film closed, mesh 0).
struct FilmSystem {
    mass: Vector,
    active: [bool; N],
    weights: Vector,
    film: f64,
    squeeze: f64,
    load: f64,
    min_gap: f64,
    /// Evaluations refused because the film was closed (g ≤ 0).
    refusals: u64,
}

/// Equilibrium gap 10 µm, stiffness F/g* = 1e5 N/m on 1 g (ω = 1e4 rad/s), damping ratio
/// 0.1 at equilibrium.
const FILM_GAP: f64 = 1e-5;

impl FilmSystem {
    fn new() -> Self {
        let m = 1e-3;
        let load = 1.0;
        let omega = (load / FILM_GAP / m).sqrt();
        let damping = 2.0 * 0.1 * m * omega;
        let mut mass = Vector::repeat(1.0);
        mass[0] = m;
        Self {
            mass,
            active: active_only(&[0]),
            weights: Vector::repeat(1.0),
            film: load * FILM_GAP,
            squeeze: damping * FILM_GAP.powf(1.5),
            load,
            min_gap: f64::INFINITY,
            refusals: 0,
        }
    }
}

impl System for FilmSystem {
    fn mass(&self) -> &Vector {
        &self.mass
    }
    fn active(&self) -> &[bool; N] {
        &self.active
    }
    fn error_weights(&self) -> &Vector {
        &self.weights
    }
    fn evaluate(
        &mut self,
        _t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        let g = q[0];
        let g_dot = v[0];
        if g <= 0.0 {
            self.refusals += 1;
            return Err(Rejection {
                mesh: Some(0),
                cause: "test film closed",
            });
        }
        out.force = Vector::zeros();
        out.force[0] = self.film / g - self.squeeze * g_dot / g.powf(1.5) - self.load;
        if jacobian {
            out.d_force_dq = Matrix::zeros();
            out.d_force_dv = Matrix::zeros();
            out.d_force_dq[(0, 0)] =
                -self.film / (g * g) + 1.5 * self.squeeze * g_dot / g.powf(2.5);
            out.d_force_dv[(0, 0)] = -self.squeeze / g.powf(1.5);
        }
        Ok(())
    }
    fn on_accept(&mut self, _t: f64, _h: f64, q: &Vector, _v: &Vector, _a: &Vector) {
        self.min_gap = self.min_gap.min(q[0]);
    }
}

fn thesis(step: f64) -> ThesisSettings {
    ThesisSettings {
        step,
        xi: 1e-15,
        max_iterations: 60,
    }
}

/// Production mode forced to the fixed step h (no error control: huge tolerance).
fn trapezoidal_fixed(h: f64) -> AdaptiveSettings {
    AdaptiveSettings {
        tolerance: 1e9,
        min_step: h,
        max_step: h,
        initial_step: h,
        max_newton: 10,
        jump_correction: true,
    }
}

fn adaptive(tolerance: f64) -> AdaptiveSettings {
    AdaptiveSettings {
        tolerance,
        min_step: 1e-12,
        max_step: 0.1,
        initial_step: 1e-4,
        max_newton: 10,
        jump_correction: true,
    }
}

fn state(sys: &mut impl System, t0: f64, q0: f64, v0: f64) -> NewmarkState {
    let mut q = Vector::zeros();
    let mut v = Vector::zeros();
    q[0] = q0;
    v[0] = v0;
    match initial_state(sys, t0, q, v) {
        Ok(st) => st,
        Err(e) => panic!("initial state: {e}"),
    }
}

#[derive(Clone, Copy)]
enum Scheme {
    Thesis(ThesisSettings),
    Adaptive(AdaptiveSettings),
}

fn advance(
    sys: &mut impl System,
    st: &mut NewmarkState,
    t_end: f64,
    scheme: Scheme,
    stats: &mut StepStats,
) {
    let result = match scheme {
        Scheme::Thesis(set) => advance_thesis(sys, st, t_end, &set, stats),
        Scheme::Adaptive(set) => advance_adaptive(sys, st, t_end, &set, stats),
    };
    if let Err(e) = result {
        panic!("advance to {t_end}: {e}");
    }
}

/// Damped free oscillator m q̈ + c q̇ + k q = 0, q(0) = 1, q̇(0) = 0: closed form (q, q̇).
fn damped_closed_form(omega: f64, zeta: f64, t: f64) -> (f64, f64) {
    let omega_d = omega * (1.0 - zeta * zeta).sqrt();
    let decay = (-zeta * omega * t).exp();
    let (s, c) = (omega_d * t).sin_cos();
    let q = decay * (c + zeta * omega / omega_d * s);
    let v = -decay * omega * omega / omega_d * s;
    (q, v)
}

const OMEGA: f64 = 2.0 * PI;
const ZETA: f64 = 0.05;
const MASS: f64 = 2.0;

fn damped_oscillator() -> LinearSystem {
    LinearSystem::oscillator(MASS, 2.0 * ZETA * MASS * OMEGA, MASS * OMEGA * OMEGA)
}

/// Error at t = 1 in the energy-like norm sqrt(Δq² + (Δq̇/ω)²), and the stats.
fn damped_error_at_one(scheme: Scheme) -> (f64, StepStats) {
    let mut sys = damped_oscillator();
    let mut st = state(&mut sys, 0.0, 1.0, 0.0);
    let mut stats = StepStats::default();
    advance(&mut sys, &mut st, 1.0, scheme, &mut stats);
    assert_eq!(st.t, 1.0);
    let (q, v) = damped_closed_form(OMEGA, ZETA, 1.0);
    let error = ((st.q[0] - q).powi(2) + ((st.v[0] - v) / OMEGA).powi(2)).sqrt();
    (error, stats)
}

fn observed_orders(errors: &[f64]) -> Vec<f64> {
    errors.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

// ---------------------------------------------------------------------------------------------

/// Both schemes are second order (γ = ½): the error at t = 1 against the closed form falls
/// by 4 per halving of h (observed order 2 ± 0.2).
#[test]
fn both_schemes_converge_with_order_two() {
    let steps = [0.01, 0.005, 0.0025];
    let thesis_errors: Vec<f64> = steps
        .iter()
        .map(|&h| damped_error_at_one(Scheme::Thesis(thesis(h))).0)
        .collect();
    let trapezoidal_errors: Vec<f64> = steps
        .iter()
        .map(|&h| {
            let (e, stats) = damped_error_at_one(Scheme::Adaptive(trapezoidal_fixed(h)));
            assert_eq!(stats.accepted, (1.0 / h).round() as u64);
            assert_eq!(stats.rejected, 0);
            e
        })
        .collect();
    let thesis_orders = observed_orders(&thesis_errors);
    let trapezoidal_orders = observed_orders(&trapezoidal_errors);
    eprintln!("thesis errors {thesis_errors:?} orders {thesis_orders:.3?}");
    eprintln!("trapezoidal errors {trapezoidal_errors:?} orders {trapezoidal_orders:.3?}");
    for p in thesis_orders.iter().chain(&trapezoidal_orders) {
        assert!((p - 2.0).abs() <= 0.2, "observed order {p}");
    }
}

/// Upward zero crossings of a recorded (t, q) history, linearly interpolated.
fn upward_crossings(record: &[(f64, f64)]) -> Vec<f64> {
    record
        .windows(2)
        .filter(|w| w[0].1 < 0.0 && w[1].1 >= 0.0)
        .map(|w| w[0].0 + (w[1].0 - w[0].0) * (-w[0].1) / (w[1].1 - w[0].1))
        .collect()
}

/// Relative period elongation of an undamped oscillator (T = 1 s) at h = 0.01, measured over
/// ten periods from the zero crossings.
fn measured_elongation(scheme: Scheme) -> f64 {
    let mut sys = LinearSystem::oscillator(1.0, 0.0, OMEGA * OMEGA);
    sys.record = Some(Vec::with_capacity(1200));
    let mut st = state(&mut sys, 0.0, 1.0, 0.0);
    advance(&mut sys, &mut st, 10.5, scheme, &mut StepStats::default());
    let crossings = upward_crossings(sys.record.as_deref().unwrap_or(&[]));
    assert_eq!(crossings.len(), 10);
    let period = (crossings[9] - crossings[0]) / 9.0;
    period / (2.0 * PI / OMEGA) - 1.0
}

/// Newmark with γ = ½ on an undamped oscillator has |λ| = 1 and the phase per step
/// Ω̄ = arccos(1 − ½Ω²/(1 + βΩ²)), Ω = ωh, so T̄/T = Ω/Ω̄ ≈ 1 + (β − 1/12) Ω²/2
/// (Hughes, The Finite Element Method, 9.3: Ω²/12 for the trapezoidal rule). The measured
/// elongation matches the exact form, the asymptotic one, and β = ⅙ has half the
/// elongation of β = ¼.
#[test]
fn period_elongation_matches_newmark_closed_form() {
    let h = 0.01;
    let big_omega = OMEGA * h;
    let exact = |beta: f64| {
        let phase =
            (1.0 - 0.5 * big_omega * big_omega / (1.0 + beta * big_omega * big_omega)).acos();
        big_omega / phase - 1.0
    };
    let asymptotic = |beta: f64| (beta - 1.0 / 12.0) * big_omega * big_omega / 2.0;
    let thesis_elongation = measured_elongation(Scheme::Thesis(thesis(h)));
    let trapezoidal_elongation = measured_elongation(Scheme::Adaptive(trapezoidal_fixed(h)));
    eprintln!(
        "period elongation: thesis {thesis_elongation:.4e} (closed form {:.4e}), trapezoidal \
         {trapezoidal_elongation:.4e} (closed form {:.4e})",
        exact(THESIS_BETA),
        exact(TRAPEZOIDAL_BETA)
    );
    for (measured, beta) in [
        (thesis_elongation, THESIS_BETA),
        (trapezoidal_elongation, TRAPEZOIDAL_BETA),
    ] {
        assert!(
            (measured / exact(beta) - 1.0).abs() < 0.01,
            "{measured} vs {}",
            exact(beta)
        );
        assert!((measured / asymptotic(beta) - 1.0).abs() < 0.02);
    }
    assert!(thesis_elongation > 0.0 && thesis_elongation < trapezoidal_elongation);
    assert!((thesis_elongation / trapezoidal_elongation - 0.5).abs() < 0.01);
}

/// Adaptive mode: the global error at t = 1 stays below the sum of the local tolerances
/// (10 × tol × steps) and falls with tol at about tol^{2/3} (local error ∝ h³, steps ∝ 1/h).
#[test]
fn adaptive_error_follows_the_tolerance() {
    let tolerances = [1e-6, 1e-7, 1e-8, 1e-9];
    let mut errors = Vec::new();
    for &tol in &tolerances {
        let (error, stats) = damped_error_at_one(Scheme::Adaptive(adaptive(tol)));
        eprintln!(
            "tol {tol:.0e}: error {error:.3e}, accepted {}, rejected {}, evaluations/step {:.2}, \
             factorizations/step {:.2}",
            stats.accepted,
            stats.rejected,
            stats.evaluations as f64 / stats.accepted as f64,
            stats.factorizations as f64 / stats.accepted as f64
        );
        assert!(
            error <= 10.0 * tol * stats.accepted as f64,
            "error {error} at tol {tol}"
        );
        errors.push(error);
    }
    for w in errors.windows(2) {
        assert!(w[1] < w[0]);
    }
    let slope = (errors[0] / errors[3]).log10() / (tolerances[0] / tolerances[3]).log10();
    eprintln!("global error ∝ tol^{slope:.3}");
    assert!((0.55..=0.8).contains(&slope), "slope {slope}");
}

/// q_e(t) = cos 3t + ½ sin 7t + 0.2 t solves m q̈ + c q̇ + k q = F(t) for F built from it.
const FORCED_M: f64 = 1.5;
const FORCED_C: f64 = 0.4;
const FORCED_K: f64 = 25.0;

fn forced_exact(t: f64) -> (f64, f64, f64) {
    let q = (3.0 * t).cos() + 0.5 * (7.0 * t).sin() + 0.2 * t;
    let v = -3.0 * (3.0 * t).sin() + 3.5 * (7.0 * t).cos() + 0.2;
    let a = -9.0 * (3.0 * t).cos() - 24.5 * (7.0 * t).sin();
    (q, v, a)
}

fn forced_forcing(t: f64) -> Vector {
    let (q, v, a) = forced_exact(t);
    let mut f = Vector::zeros();
    f[0] = FORCED_M * a + FORCED_C * v + FORCED_K * q;
    f
}

fn forced_error(scheme: Scheme, t0: f64) -> (f64, StepStats) {
    let mut sys = LinearSystem::oscillator(FORCED_M, FORCED_C, FORCED_K);
    sys.forcing = forced_forcing;
    let (q0, v0, a0) = forced_exact(t0);
    let mut st = state(&mut sys, t0, q0, v0);
    assert!((st.a[0] - a0).abs() < 1e-12 * a0.abs().max(1.0));
    let t_end = t0 + 1.0;
    let mut stats = StepStats::default();
    advance(&mut sys, &mut st, t_end, scheme, &mut stats);
    assert_eq!(st.t, t_end);
    let (q, _, _) = forced_exact(t_end);
    ((st.q[0] - q).abs(), stats)
}

/// A time-dependent Q started at t0 = 3.7: both fixed-step schemes follow the particular
/// solution with order 2 (forces taken at the wrong time would give order 1), and adaptive
/// mode at tol 1e-9 ends within 10 × tol × steps.
#[test]
fn forced_oscillator_follows_the_particular_solution() {
    let t0 = 3.7;
    for make in [(|h| Scheme::Thesis(thesis(h))) as fn(f64) -> Scheme, |h| {
        Scheme::Adaptive(trapezoidal_fixed(h))
    }] {
        let errors = [
            forced_error(make(0.01), t0).0,
            forced_error(make(0.005), t0).0,
        ];
        let order = (errors[0] / errors[1]).log2();
        eprintln!("forced: errors {errors:?}, order {order:.3}");
        assert!((order - 2.0).abs() < 0.2, "order {order}");
        assert!(errors[1] < 1e-3);
    }
    let tol = 1e-9;
    let (error, stats) = forced_error(Scheme::Adaptive(adaptive(tol)), t0);
    eprintln!(
        "forced adaptive tol {tol:e}: error {error:.3e}, {} steps",
        stats.accepted
    );
    assert!(
        error < 10.0 * tol * stats.accepted as f64,
        "adaptive error {error}"
    );
}

/// Communication intervals of odd sizes: st.t lands on every t_end exactly (bit for bit).
#[test]
fn lands_exactly_on_interval_ends() {
    let intervals = [1e-6, 3.3e-6, 1.7e-5, 2.9e-5, 7.77e-4, 1.23e-2, 0.1, 4.1e-3];
    for scheme in [
        Scheme::Thesis(thesis(1e-4)),
        Scheme::Adaptive(AdaptiveSettings {
            max_step: 3e-3,
            ..adaptive(1e-9)
        }),
    ] {
        let mut sys = damped_oscillator();
        let mut st = state(&mut sys, 0.3, 1.0, 0.0);
        let mut stats = StepStats::default();
        for round in 0..3 {
            for (k, dt) in intervals.iter().enumerate() {
                let t_end = st.t + dt * (1.0 + 0.1 * (round * intervals.len() + k) as f64);
                advance(&mut sys, &mut st, t_end, scheme, &mut stats);
                assert_eq!(st.t, t_end);
            }
        }
        // Still accurate after all the interval boundaries, within what the scheme's own error
        // allows (shortened or stretched steps at the boundaries must not add to it).
        let span = st.t - 0.3;
        let (q, _) = damped_closed_form(OMEGA, ZETA, span);
        let error = (st.q[0] - q).abs();
        let bound = match scheme {
            // The trapezoidal rule lengthens the period by (ωh)²/12, a phase lag of
            // ω T (ωh)²/12 after T on a unit amplitude: 1.7e-7 here (measured: 4.9e-8); steps shortened at the
            // boundaries only make it smaller. Three times that, and no other error.
            Scheme::Thesis(settings) => 3.0 * OMEGA * span * (OMEGA * settings.step).powi(2) / 12.0,
            // The local error control's rule, as in
            // `forced_oscillator_follows_the_particular_solution`.
            Scheme::Adaptive(settings) => 10.0 * settings.tolerance * stats.accepted as f64,
        };
        eprintln!(
            "interval ends: error {error:.3e} against {bound:.3e} after {span:.3} s, {} steps",
            stats.accepted
        );
        assert!(
            error < bound,
            "{} vs {q}: error {error:e}, bound {bound:e}",
            st.q[0]
        );
    }
}

/// The 1 % rule: 10.005 steps of h are taken as 10 steps (the last stretched), 10.5 as 11;
/// thesis mode shortens its last step instead (11 steps for 10.005 h).
#[test]
fn no_sliver_step_before_the_interval_end() {
    let h = 1e-3;
    let count = |scheme: Scheme, interval: f64| {
        let mut sys = damped_oscillator();
        let mut st = state(&mut sys, 0.0, 1.0, 0.0);
        let mut stats = StepStats::default();
        advance(&mut sys, &mut st, interval, scheme, &mut stats);
        assert_eq!(st.t, interval);
        (stats.accepted, sys.accepted_h_min)
    };
    let fixed = Scheme::Adaptive(trapezoidal_fixed(h));
    assert_eq!(count(fixed, 10.005 * h).0, 10);
    let (steps, h_min) = count(fixed, 10.5 * h);
    assert_eq!(steps, 11);
    assert!((h_min - 0.5 * h).abs() < 1e-12);
    let (steps, h_min) = count(Scheme::Thesis(thesis(h)), 10.005 * h);
    assert_eq!(steps, 11);
    assert!((h_min - 0.005 * h).abs() < 1e-12);
    // An interval that is a whole number of steps up to rounding gives no extra step.
    assert_eq!(count(Scheme::Thesis(thesis(h)), 0.01).0, 10);
}

/// A free particle q = t moving into a wall at q = 0.5 that the system refuses: adaptive mode
/// shortens its steps up to the wall, then fails below min_step with the mesh and the last
/// accepted time; the state is the last accepted one.
#[test]
fn adaptive_fails_at_a_refusing_wall_with_mesh_and_time() {
    let mut sys = LinearSystem::oscillator(1.0, 0.0, 0.0);
    sys.reject_above = Some((0, 0.5, 3));
    let mut st = state(&mut sys, 0.0, 0.0, 1.0);
    let set = AdaptiveSettings {
        tolerance: 1e-6,
        min_step: 1e-9,
        max_step: 0.01,
        initial_step: 0.01,
        max_newton: 10,
        jump_correction: true,
    };
    let mut stats = StepStats::default();
    let result = advance_adaptive(&mut sys, &mut st, 1.0, &set, &mut stats);
    let Err(error) = result else {
        panic!("passing the wall must fail");
    };
    eprintln!("{error}");
    assert_eq!(error.mesh, Some(3));
    assert_eq!(error.time, st.t);
    assert!(
        (0.0..1e-7).contains(&(0.5 - error.time)),
        "time {}",
        error.time
    );
    assert!((st.q[0] - st.t).abs() < 1e-12);
    assert!(
        error.cause.contains("below the solver's smallest substep")
            && error.cause.contains("test wall passed")
    );
    assert!(stats.rejected > 0);
}

/// The film system approached fast with a large first step: the first trial closes the film
/// (Rejection), adaptive mode shortens the step and completes with the film open.
#[test]
fn adaptive_recovers_from_a_closed_film() {
    let mut sys = FilmSystem::new();
    let mut st = state(&mut sys, 0.0, 3.0 * FILM_GAP, -1.0);
    let set = AdaptiveSettings {
        tolerance: 1e-11,
        min_step: 1e-14,
        max_step: 1e-4,
        initial_step: 1e-4,
        max_newton: 10,
        jump_correction: true,
    };
    let mut stats = StepStats::default();
    let result = advance_adaptive(&mut sys, &mut st, 2e-3, &set, &mut stats);
    assert!(result.is_ok(), "{result:?}");
    assert_eq!(st.t, 2e-3);
    // The closed film itself was met (not only the error test's rejections) and recovered
    // from.
    assert!(sys.refusals > 0, "no trial closed the film");
    assert!(stats.rejected >= sys.refusals);
    assert!(sys.min_gap > 0.0 && sys.min_gap < FILM_GAP);
}

/// Thesis mode cannot shorten its step: the refused state is a SolverError with the mesh and
/// the time of the last accepted step (q = t = 0.50 for a wall at 0.505, h = 0.01).
#[test]
fn thesis_mode_reports_a_refused_state() {
    let mut sys = LinearSystem::oscillator(1.0, 0.0, 0.0);
    sys.reject_above = Some((0, 0.505, 5));
    let mut st = state(&mut sys, 0.0, 0.0, 1.0);
    let result = advance_thesis(
        &mut sys,
        &mut st,
        1.0,
        &thesis(0.01),
        &mut StepStats::default(),
    );
    let Err(error) = result else {
        panic!("passing the wall must fail");
    };
    eprintln!("{error}");
    assert_eq!(error.mesh, Some(5));
    assert!((error.time - 0.5).abs() < 1e-12, "time {}", error.time);
    assert_eq!(st.t, error.time);
    assert!((st.q[0] - 0.5).abs() < 1e-12);
}

/// All 11 coordinates coupled, five active: the six held ones keep q and q̇ bit for bit
/// (−0.0 included) and have q̈ = 0, although their forces are non-zero; the active ones move.
#[test]
fn held_coordinates_stay_exactly_unchanged() {
    let active_list = [0, 3, 7, 8, 10];
    let mut stiffness = Matrix::from_fn(|i, j| {
        if i == j {
            40.0
        } else {
            1.0 + 0.1 * (i + j) as f64
        }
    });
    stiffness = (stiffness + stiffness.transpose()) * 0.5;
    let damping = Matrix::from_fn(|i, j| if i == j { 0.3 } else { 0.01 });
    fn forcing(t: f64) -> Vector {
        Vector::from_fn(|i, _| (1.0 + i as f64) * (t * (1.0 + i as f64)).sin())
    }
    let mut q0 = Vector::from_fn(|i, _| 0.1 * i as f64 - 0.3);
    let mut v0 = Vector::from_fn(|i, _| 0.05 * (i as f64 + 1.0));
    // A held −0.0 must stay −0.0 (x + 0.0 would turn it into +0.0).
    q0[1] = -0.0;
    v0[2] = -0.0;
    for scheme in [
        Scheme::Thesis(thesis(1e-3)),
        Scheme::Adaptive(adaptive(1e-8)),
    ] {
        let mut sys = LinearSystem {
            mass: Vector::from_fn(|i, _| 1.0 + 0.2 * i as f64),
            active: active_only(&active_list),
            weights: Vector::repeat(1.0),
            stiffness,
            damping,
            forcing,
            reject_above: None,
            record: None,
            accepted_h_min: f64::INFINITY,
        };
        let mut st = match initial_state(&mut sys, 0.0, q0, v0) {
            Ok(st) => st,
            Err(e) => panic!("{e}"),
        };
        for t_end in [0.1, 0.25, 0.5] {
            advance(&mut sys, &mut st, t_end, scheme, &mut StepStats::default());
            for i in 0..N {
                if active_list.contains(&i) {
                    assert!(st.q[i] != q0[i]);
                } else {
                    assert_eq!(st.q[i].to_bits(), q0[i].to_bits());
                    assert_eq!(st.v[i].to_bits(), v0[i].to_bits());
                    assert_eq!(st.a[i], 0.0);
                }
            }
        }
    }
}

/// The film system (force ∝ 1/g, squeeze damping ∝ −ġ/g^{1.5}) released at 3 g* closing at
/// 0.3 m/s: adaptive mode (tol 1e-16 m) and thesis mode at h = 2e-8 s give the same gap and
/// speed to 1e-6 relative at 10 interval ends over 2 ms (about three periods).
#[test]
fn film_system_adaptive_agrees_with_fine_thesis_mode() {
    let mut thesis_sys = FilmSystem::new();
    let mut adaptive_sys = FilmSystem::new();
    let mut thesis_state = state(&mut thesis_sys, 0.0, 3.0 * FILM_GAP, -0.3);
    let mut adaptive_state = thesis_state;
    let thesis_set = ThesisSettings {
        step: 2e-8,
        xi: 1e-20,
        max_iterations: 50,
    };
    let adaptive_set = AdaptiveSettings {
        tolerance: 1e-16,
        min_step: 1e-14,
        max_step: 1e-5,
        initial_step: 1e-8,
        max_newton: 10,
        jump_correction: true,
    };
    let mut thesis_stats = StepStats::default();
    let mut adaptive_stats = StepStats::default();
    let speed_scale = 0.3;
    let mut worst = 0.0_f64;
    for k in 1..=10 {
        let t_end = 2e-4 * k as f64;
        advance(
            &mut thesis_sys,
            &mut thesis_state,
            t_end,
            Scheme::Thesis(thesis_set),
            &mut thesis_stats,
        );
        advance(
            &mut adaptive_sys,
            &mut adaptive_state,
            t_end,
            Scheme::Adaptive(adaptive_set),
            &mut adaptive_stats,
        );
        let gap_error = (adaptive_state.q[0] - thesis_state.q[0]).abs() / thesis_state.q[0];
        let speed_error = (adaptive_state.v[0] - thesis_state.v[0]).abs() / speed_scale;
        worst = worst.max(gap_error).max(speed_error);
        assert!(
            gap_error < 1e-6 && speed_error < 1e-6,
            "t {t_end}: gap {gap_error:.2e} speed {speed_error:.2e}"
        );
    }
    eprintln!(
        "film: worst relative difference {worst:.2e}; min gap {:.3e} m; thesis {} steps, {:.2} \
         evaluations/step; adaptive {} steps ({} rejected), {:.2} evaluations/step, {:.2} \
         factorizations/step",
        thesis_sys.min_gap,
        thesis_stats.accepted,
        thesis_stats.evaluations as f64 / thesis_stats.accepted as f64,
        adaptive_stats.accepted,
        adaptive_stats.rejected,
        adaptive_stats.evaluations as f64 / adaptive_stats.accepted as f64,
        adaptive_stats.factorizations as f64 / adaptive_stats.accepted as f64
    );
    // The gap really oscillates about g* (not a comparison of two equilibria).
    assert!(thesis_sys.min_gap < 0.8 * FILM_GAP);
}

/// No heap allocation inside advance_adaptive or advance_thesis (the counter itself is shown
/// to count).
#[test]
fn no_heap_allocation_while_stepping() {
    assert!(allocations_during(|| drop(std::hint::black_box(vec![1u8; 16]))) > 0);
    let mut film = FilmSystem::new();
    let mut st = state(&mut film, 0.0, 3.0 * FILM_GAP, -1.0);
    let mut stats = StepStats::default();
    let set = AdaptiveSettings {
        tolerance: 1e-11,
        min_step: 1e-14,
        max_step: 1e-4,
        initial_step: 1e-4,
        max_newton: 10,
        jump_correction: true,
    };
    let mut ok = true;
    let n = allocations_during(|| {
        ok &= advance_adaptive(&mut film, &mut st, 1e-3, &set, &mut stats).is_ok();
    });
    assert!(ok);
    // The refused-state path (a closed film) ran too.
    assert!(film.refusals > 0 && stats.rejected > 0 && stats.factorizations > 0);
    assert_eq!(n, 0, "advance_adaptive allocated {n} times");
    let n = allocations_during(|| {
        ok &= advance_thesis(&mut film, &mut st, 1.5e-3, &thesis(1e-7), &mut stats).is_ok();
    });
    assert!(ok);
    assert_eq!(n, 0, "advance_thesis allocated {n} times");
    let mut oscillator = damped_oscillator();
    let mut st = state(&mut oscillator, 0.0, 1.0, 0.0);
    let n = allocations_during(|| {
        ok &= advance_adaptive(&mut oscillator, &mut st, 0.5, &adaptive(1e-8), &mut stats).is_ok();
        ok &= advance_thesis(&mut oscillator, &mut st, 1.0, &thesis(1e-3), &mut stats).is_ok();
    });
    assert!(ok);
    assert_eq!(n, 0);
}

/// Invalid settings and intervals are errors naming the field, the value and the rule.
#[test]
fn invalid_settings_are_reported() {
    let mut sys = damped_oscillator();
    let mut st = state(&mut sys, 0.0, 1.0, 0.0);
    let mut stats = StepStats::default();
    let bad = AdaptiveSettings {
        tolerance: -1.0,
        ..adaptive(1e-9)
    };
    let Err(e) = advance_adaptive(&mut sys, &mut st, 1.0, &bad, &mut stats) else {
        panic!("negative tolerance accepted");
    };
    assert_eq!(
        e.cause,
        "`AdaptiveSettings.tolerance` = -1: must be finite and > 0"
    );
    let bad = AdaptiveSettings {
        min_step: 1.0,
        max_step: 0.1,
        ..adaptive(1e-9)
    };
    let Err(e) = advance_adaptive(&mut sys, &mut st, 1.0, &bad, &mut stats) else {
        panic!("max_step below min_step accepted");
    };
    assert_eq!(
        e.cause,
        "`AdaptiveSettings.max_step` = 0.1: must be at least AdaptiveSettings.min_step"
    );
    let Err(e) = advance_thesis(&mut sys, &mut st, -1.0, &thesis(1e-3), &mut stats) else {
        panic!("t_end before t accepted");
    };
    assert_eq!(
        e.cause,
        "`t_end` = -1: must be finite and not before the current time"
    );
    let Err(e) = advance_thesis(&mut sys, &mut st, 1.0, &thesis(f64::NAN), &mut stats) else {
        panic!("NaN step accepted");
    };
    assert_eq!(
        e.cause,
        "`ThesisSettings.step` = NaN: must be finite and > 0"
    );
    assert_eq!(st.t, 0.0);
    // t_end == t is a no-op.
    assert!(advance_adaptive(&mut sys, &mut st, 0.0, &adaptive(1e-9), &mut stats).is_ok());
    assert_eq!(stats, StepStats::default());
}

/// An undamped oscillator m q̈ = −k q + F(t) under a square-wave force (F0 on the first half
/// of each period P, 0 on the second): a force that jumps at known times, as the film force
/// of a tooth entering or leaving contact. Reports its jumps to the solver when `report`.
struct SquareWave {
    mass: Vector,
    active: [bool; N],
    weights: Vector,
    stiffness: f64,
    amplitude: f64,
    period: f64,
    report: bool,
    /// ΔQ of the jump found by the last `jump_times`.
    pending: f64,
}

impl SquareWave {
    /// ω = 1000 rad/s (period 6.3 ms), force period 1 ms: jumps every 0.5 ms.
    fn new(report: bool) -> Self {
        let mut mass = Vector::repeat(1.0);
        mass[0] = 1.0;
        Self {
            mass,
            active: active_only(&[0]),
            weights: Vector::repeat(1.0),
            stiffness: 1e6,
            amplitude: 1e3,
            period: 1e-3,
            report,
            pending: 0.0,
        }
    }

    fn force(&self, t: f64) -> f64 {
        let phase = (t / self.period).rem_euclid(1.0);
        if phase < 0.5 {
            self.amplitude
        } else {
            0.0
        }
    }

    /// Exact q(t) from q(0) = v(0) = 0, piece by piece: on a piece with constant F,
    /// q = F/k + (q0 − F/k) cos ωτ + v0/ω sin ωτ.
    fn exact(&self, t: f64) -> f64 {
        let omega = (self.stiffness / self.mass[0]).sqrt();
        let (mut q, mut v, mut t0) = (0.0_f64, 0.0_f64, 0.0_f64);
        let half = 0.5 * self.period;
        while t0 < t {
            let t1 = ((t0 / half).round() + 1.0) * half;
            let end = t1.min(t);
            let f = self.force(t0 + 1e-3 * half) / self.stiffness;
            let tau = end - t0;
            let (s, c) = (omega * tau).sin_cos();
            let q1 = f + (q - f) * c + v / omega * s;
            let v1 = -(q - f) * omega * s + v * c;
            (q, v, t0) = (q1, v1, end);
        }
        q
    }
}

impl System for SquareWave {
    fn mass(&self) -> &Vector {
        &self.mass
    }
    fn active(&self) -> &[bool; N] {
        &self.active
    }
    fn error_weights(&self) -> &Vector {
        &self.weights
    }
    fn evaluate(
        &mut self,
        t: f64,
        q: &Vector,
        _v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        out.force = Vector::zeros();
        out.force[0] = self.force(t) - self.stiffness * q[0];
        if jacobian {
            out.d_force_dq = Matrix::zeros();
            out.d_force_dv = Matrix::zeros();
            out.d_force_dq[(0, 0)] = -self.stiffness;
        }
        Ok(())
    }
    fn on_accept(&mut self, _t: f64, _h: f64, _q: &Vector, _v: &Vector, _a: &Vector) {}
    fn jump_times(&mut self, t0: f64, t1: f64, jumps: &mut Jumps) -> bool {
        jumps.count = 0;
        if !self.report {
            return false;
        }
        // Jumps at multiples of P/2 inside (t0, t1] (one at most for the steps used here).
        let half = 0.5 * self.period;
        let k = (t1 / half).floor();
        let tau = k * half;
        if tau > t0 && tau <= t1 {
            jumps.after[0] = (t1 - tau) / (t1 - t0);
            jumps.count = 1;
            // ΔQ = F(τ⁺) − F(τ⁻): +F0 at the start of a period, −F0 at its middle.
            self.pending = if (k as i64) % 2 == 0 {
                self.amplitude
            } else {
                -self.amplitude
            };
        }
        jumps.count > 0
    }
    fn jump_forces(&mut self, _q: &Vector, _v: &Vector, jumps: &mut Jumps) {
        jumps.force[0] = Vector::zeros();
        jumps.force[0][0] = self.pending;
    }
}

/// The jump correction integrates a force that jumps at known times exactly: against the
/// closed-form solution of the square-wave-forced oscillator, production mode with the jumps
/// reported is more accurate than without (and within its tolerances' sum) with fewer
/// substeps and under a quarter of the rejected trials (13 against 72 when written; the test
/// does not tell where in the run a rejection fell); and at a fixed step the corrected trapezoidal
/// rule keeps its second order across the jumps (the plain rule drops to first order).
#[test]
fn jump_correction_integrates_known_force_jumps_exactly() {
    let t_end = 0.02;
    let tolerance = 1e-9;
    let set = AdaptiveSettings {
        tolerance,
        min_step: 1e-12,
        max_step: 1e-3,
        initial_step: 1e-6,
        max_newton: 10,
        jump_correction: true,
    };
    let mut results = Vec::new();
    for report in [true, false] {
        let mut sys = SquareWave::new(report);
        let mut st = state(&mut sys, 0.0, 0.0, 0.0);
        let mut stats = StepStats::default();
        let mut worst = 0.0_f64;
        // 1e-4 s communication steps, error checked at each.
        for k in 1..=200 {
            let t = k as f64 * 1e-4;
            advance(&mut sys, &mut st, t, Scheme::Adaptive(set), &mut stats);
            worst = worst.max((st.q[0] - sys.exact(t)).abs());
        }
        assert!((st.t - t_end).abs() < 1e-15);
        results.push((worst, stats));
    }
    let (corrected, plain) = (results[0], results[1]);
    let scale = 2.0 * 1e3 / 1e6; // the largest excursion, 2 F0/k
    eprintln!(
        "corrected: max error {:.3e} m, {} substeps, {} rejected; plain: {:.3e} m, {} substeps, \
         {} rejected (excursion {scale:.1e} m)",
        corrected.0,
        corrected.1.accepted,
        corrected.1.rejected,
        plain.0,
        plain.1.accepted,
        plain.1.rejected
    );
    // The corrected run stays within the sum of its local tolerances (the global error of a
    // run whose every step meets the tolerance), and is more accurate than the plain one,
    // whose error estimate misjudges the steps with a jump (it exceeds that sum).
    let budget = 2.0 * tolerance * corrected.1.accepted as f64;
    assert!(
        corrected.0 < budget,
        "corrected error {:.3e} > {budget:.3e}",
        corrected.0
    );
    assert!(corrected.0 < plain.0);
    // The plain rule resolves each of the 40 jumps with small substeps and rejections; the
    // corrected one steps across them.
    assert!(
        (corrected.1.accepted as f64) < 0.9 * plain.1.accepted as f64,
        "{} against {} substeps",
        corrected.1.accepted,
        plain.1.accepted
    );
    assert!(
        corrected.1.rejected * 4 < plain.1.rejected,
        "{} against {} rejections",
        corrected.1.rejected,
        plain.1.rejected
    );

    // Order at a fixed step that does not land on the jumps (h = P/2 / 7.3): halving h cuts
    // the corrected error by about 4 (second order); the plain one's does not fall as h².
    let fixed_error = |h: f64, report: bool| {
        let mut sys = SquareWave::new(report);
        let mut st = state(&mut sys, 0.0, 0.0, 0.0);
        let mut stats = StepStats::default();
        advance(
            &mut sys,
            &mut st,
            0.01,
            Scheme::Adaptive(trapezoidal_fixed(h)),
            &mut stats,
        );
        (st.q[0] - sys.exact(st.t)).abs()
    };
    let h = 0.5e-3 / 7.3;
    let corrected_ratio = fixed_error(h, true) / fixed_error(h / 2.0, true);
    let plain_ratio = fixed_error(h, false) / fixed_error(h / 2.0, false);
    eprintln!("error ratio on halving h: corrected {corrected_ratio:.2}, plain {plain_ratio:.2}");
    assert!(
        corrected_ratio > 3.0,
        "corrected ratio {corrected_ratio:.2}"
    );
    // The plain rule is not second order across the jumps: its error (θ − ½) h ΔQ/m per jump
    // depends on where each jump falls in its step, so halving h does not cut it by 4 (it
    // was measured at 0.74, the error growing: the jumps fell less favourably).
    assert!(plain_ratio < 3.0, "plain ratio {plain_ratio:.2}");
    assert!(fixed_error(h, true) < 0.2 * fixed_error(h, false));
}
