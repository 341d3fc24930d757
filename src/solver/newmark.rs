//! The two Newmark integrators of M q̈ = Q(t, q, q̇) (thesis section 3.7 and a production
//! variant), written over the [`System`] trait.
//!
//! Both use the Newmark update (Newmark 1959; Timoshenko et al. 1974, as cited in section 3.7)
//!
//! ```text
//! q_{n+1} = q_n + h v_n + h² [(½ − β) a_n + β a_{n+1}]
//! v_{n+1} = v_n + h [(1 − γ) a_n + γ a_{n+1}]
//! ```
//!
//! - **Thesis mode** ([`advance_thesis`]): Newmark's *linear acceleration method*, γ = ½,
//!   β = ⅙ (section 3.7: γ = ½ for no numerical damping, β = ⅙ for accuracy, conditionally
//!   stable), fixed step, each step iterated by substitution a^{k+1} = M⁻¹ Q(t+h, q^k, v^k)
//!   until the displacement change satisfies the convergence criterion eq. 3.41,
//!   max_i w_i |q^{k+1}_i − q^k_i| ≤ ξ. The print tests the angle change itself,
//!   |φ^{k+1} − φ^k| ≤ ξ in radians; here each coordinate is weighted to metres of normal gap
//!   ([`System::error_weights`]: r_w m for a wheel, 1 for a shaft translation), so that one ξ
//!   serves angles and translations alike (README departure 16).
//! - **Production mode** ([`advance_adaptive`]): the implicit *trapezoidal rule* (Newmark's
//!   average acceleration method, γ = ½, β = ¼: unconditionally stable, no numerical damping),
//!   solved by modified Newton on the analytic Jacobian, with the Zienkiewicz–Xie local error
//!   estimate e = (β − ⅙) h² (a_{n+1} − a_n) and step-size control; force jumps at known times
//!   (teeth entering and leaving contact) are integrated exactly (the jump correction, see
//!   [`advance_adaptive`]).
//!
//! Held coordinates (`active = false`) keep q and v bit for bit and have a = 0. Nothing here
//! allocates on the heap while stepping (the LU factorisation is nalgebra's fixed-size one);
//! only the error paths build a `String`.

use super::{Evaluation, Jumps, NewmarkState, Rejection, StepStats, System, Vector, N};
use crate::error::SolverError;
use crate::isa::Isa;

/// γ of both schemes (section 3.7: γ = ½ minimises numerical damping).
pub const GAMMA: f64 = 0.5;
/// β of the thesis's linear acceleration method (section 3.7).
pub const THESIS_BETA: f64 = 1.0 / 6.0;
/// β of the production scheme (trapezoidal rule / average acceleration).
pub const TRAPEZOIDAL_BETA: f64 = 0.25;

/// From the second correction on, Newton stops when the remaining displacement error that the
/// observed contraction rate ρ predicts, ρ/(1 − ρ) ‖Δq‖, is below this fraction of the local
/// error tolerance (weighted metric); the geometric tail it predicts is then added to the
/// iterate (Aitken's Δ² extrapolation, see [`advance_adaptive`]). 0.1, the coefficient of
/// CVODE's nonlinear convergence test: with the extrapolation the loose-settings guard holds
/// up to 0.3 (docs/performance.md, "Session 9").
const NEWTON_TOLERANCE_FRACTION: f64 = 0.1;
/// A trial stops after its first correction (no contraction rate observed yet) only when that
/// correction is below this fraction of the local error tolerance, and with a kept matrix
/// only at a step of at least [`FIRST_CORRECTION_STEP_RATIO`] times the one it was built for
/// (see `trapezoidal_step`; docs/performance.md, "Session 9").
const FIRST_CORRECTION_FRACTION: f64 = 0.01;
/// See [`FIRST_CORRECTION_FRACTION`]: a kept matrix built for a step h_m is too stiff by up
/// to a factor (h_m/h)² for a shorter step h, which slows its corrections (ratio up to
/// 1 − (h/h_m)², 0.19 at 0.9), so that a small first correction no longer means a small error.
const FIRST_CORRECTION_STEP_RATIO: f64 = 0.9;
/// Modified Newton refreshes the Jacobian and refactors when the observed contraction rate of
/// the corrections exceeds this. 0.25 with the matrix kept between calls and the
/// extrapolating predictor: the fewest instructions of 0.15, 0.2, 0.25 and 0.3 at 1e-4 and
/// 1e-3 s communication steps (docs/performance.md, "Session 8").
const NEWTON_SLOW_RATE: f64 = 0.25;
/// Safety factor of the step-size controller.
const STEP_SAFETY: f64 = 0.9;
/// Bounds of the step-size ratio h_new / h after an accepted or error-rejected step.
const STEP_MIN_RATIO: f64 = 0.2;
const STEP_MAX_RATIO: f64 = 2.0;
/// Step ratio after the physics refused a trial state (a film closed).
const REJECTION_RATIO: f64 = 0.25;
/// Step ratio after Newton failed.
const NEWTON_FAILURE_RATIO: f64 = 0.5;
/// Production mode stretches a step by up to this fraction rather than leave a remainder
/// below this fraction of the step before t_end.
const SLIVER_FRACTION: f64 = 0.01;
/// Thesis mode: a remainder below this fraction of the fixed step is floating-point rounding
/// of the step count, not a real remainder, and is absorbed into the last step.
const THESIS_ROUNDING_FRACTION: f64 = 1e-6;

/// Settings of thesis mode (section 3.7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ThesisSettings {
    /// Fixed step h \[s\] (the thesis uses 1 µs). The last step of an interval is shortened to
    /// land on its end.
    pub step: f64,
    /// ξ of the convergence criterion eq. 3.41, in the weighted metric of
    /// [`System::error_weights`] (metres of gap).
    pub xi: f64,
    /// Iterations of eq. 3.41 per step before the step is declared failed.
    pub max_iterations: u32,
}

/// Settings of production mode.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveSettings {
    /// Local error tolerance, weighted max norm of the Zienkiewicz–Xie estimate (metres).
    pub tolerance: f64,
    /// Smallest substep before the integrator gives up \[s\].
    pub min_step: f64,
    /// Largest substep \[s\].
    pub max_step: f64,
    /// First substep when the state has no proposal yet (`h_next == 0`) \[s\].
    pub initial_step: f64,
    /// Newton iterations per trial step before the step is rejected.
    pub max_newton: u32,
    /// Integrate the force jumps the system reports ([`System::jump_times`]) exactly instead
    /// of resolving them with substeps (see [`advance_adaptive`]).
    pub jump_correction: bool,
}

/// Compute a₀ = M⁻¹ Q(t₀, q₀, v₀) (held coordinates: a = 0) and return a ready
/// [`NewmarkState`] with no step proposal (`h_next = 0`).
///
/// Fails (with `time = t0`) when the physics rejects the initial state or returns a
/// non-finite force.
pub fn initial_state<S: System>(
    sys: &mut S,
    t0: f64,
    q0: Vector,
    v0: Vector,
) -> Result<NewmarkState, SolverError> {
    if !t0.is_finite() {
        return Err(setting_error(t0, "t0", t0, "must be finite"));
    }
    for i in 0..N {
        if !q0[i].is_finite() {
            return Err(setting_error(
                t0,
                &format!("q0[{i}]"),
                q0[i],
                "must be finite",
            ));
        }
        if !v0[i].is_finite() {
            return Err(setting_error(
                t0,
                &format!("v0[{i}]"),
                v0[i],
                "must be finite",
            ));
        }
    }
    let model = Model::of(sys);
    let mut eval = Evaluation::default();
    let mut stats = StepStats::default();
    evaluate(sys, t0, &q0, &v0, false, &mut eval, &mut stats).map_err(|r| SolverError {
        time: t0,
        mesh: r.mesh,
        cause: format!("the initial state was rejected: {}", r.cause),
    })?;
    Ok(NewmarkState {
        t: t0,
        q: q0,
        v: v0,
        a: model.acceleration(&eval.force),
        h_next: 0.0,
    })
}

/// Thesis mode (section 3.7): Newmark's linear acceleration method (γ = ½, β = ⅙) with the
/// fixed step `set.step`, from `st.t` to `t_end` (the last step is shortened to land exactly
/// on `t_end`; step times are `t_start + k h`, so time does not accumulate rounding).
///
/// Each step starts from the predictor a⁰ = a_n and iterates
/// q^k = q_n + h v_n + h²[(½ − β) a_n + β a^k], v^k = v_n + h[(1 − γ) a_n + γ a^k],
/// a^{k+1} = M⁻¹ Q(t + h, q^k, v^k) until eq. 3.41, max_i w_i |q^{k+1}_i − q^k_i| ≤ ξ, holds;
/// the step is then accepted with (q^{k+1}, v^{k+1}, a^{k+1}) and [`System::on_accept`] is
/// called. A fixed-step method cannot shorten its step, so a [`Rejection`] from the physics,
/// a non-finite force, or no convergence within `max_iterations` is a [`SolverError`] with the
/// time of the last accepted step (`st` is then that step's state). Counters are added to
/// `stats`.
pub fn advance_thesis<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    check_interval(st, t_end)?;
    check_positive(st.t, "ThesisSettings.step", set.step)?;
    check_positive(st.t, "ThesisSettings.xi", set.xi)?;
    if set.max_iterations == 0 {
        return Err(setting_error(
            st.t,
            "ThesisSettings.max_iterations",
            0,
            "must be at least 1",
        ));
    }
    thesis_steps_with(sys, st, t_end, set, stats, Isa::best())
}

/// The steps of [`advance_thesis`] (settings checked), on the copy `isa` of the loop (or the
/// next narrower one the CPU has; [`Isa::Portable`] for the test that all give the same bits).
fn thesis_steps_with<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
    isa: Isa,
) -> Result<(), SolverError> {
    #[cfg(target_arch = "x86_64")]
    match isa.usable() {
        // SAFETY: the CPU has the copy's instruction set (`usable` checked it at run time).
        Isa::Avx512 => return unsafe { thesis_steps_avx512(sys, st, t_end, set, stats) },
        Isa::Avx2 => return unsafe { thesis_steps_avx2(sys, st, t_end, set, stats) },
        Isa::Portable => {}
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
    thesis_steps(sys, st, t_end, set, stats)
}

/// [`thesis_steps`] compiled with AVX2 (no FMA: the same bits as the portable copy).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn thesis_steps_avx2<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    thesis_steps(sys, st, t_end, set, stats)
}

/// [`thesis_steps`] compiled with AVX-512 (F, DQ, VL; no FMA: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512dq,avx512vl")]
unsafe fn thesis_steps_avx512<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    thesis_steps(sys, st, t_end, set, stats)
}

/// The fixed steps of [`advance_thesis`] (settings checked).
#[inline(always)]
fn thesis_steps<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    let model = Model::of(sys);
    if all_active(&model) {
        thesis_steps_for::<S, true>(sys, &model, st, t_end, set, stats)
    } else {
        thesis_steps_for::<S, false>(sys, &model, st, t_end, set, stats)
    }
}

/// [`thesis_steps`] for a model whose coordinates are all active (`ALL`) or not.
#[inline(always)]
fn thesis_steps_for<S: System, const ALL: bool>(
    sys: &mut S,
    model: &Model,
    st: &mut NewmarkState,
    t_end: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    let mut eval = Evaluation::default();
    let t_start = st.t;
    let mut step_index: f64 = 0.0;
    while st.t < t_end {
        step_index += 1.0;
        let mut t_new = t_start + step_index * set.step;
        if t_new >= t_end - THESIS_ROUNDING_FRACTION * set.step {
            t_new = t_end;
        }
        let h = t_new - st.t;
        if h <= 0.0 {
            return Err(resolution_error(st.t, set.step));
        }
        thesis_step::<S, ALL>(sys, model, st, t_new, h, set, stats, &mut eval)?;
        stats.accepted += 1;
        sys.on_accept(st.t, h, &st.q, &st.v, &st.a);
    }
    Ok(())
}

/// Production mode: the implicit trapezoidal rule (Newmark γ = ½, β = ¼; unconditionally
/// stable, no numerical damping) with adaptive substeps, from `st.t` to exactly `t_end`.
///
/// Each trial step of size h solves M a_{n+1} = Q(t+h, q_{n+1}, v_{n+1}) (q_{n+1}, v_{n+1}
/// from the Newmark relations) by modified Newton on the iteration matrix
/// S = M/(β h²) − ∂Q/∂q − (γ/(β h)) ∂Q/∂q̇ (held coordinates: identity rows and columns;
/// applied as β h² S with the acceleration as unknown), starting from the predictor
/// a = a_n + min(h / h_n, 2) (ã_n − a_{n−1}): the last accepted step's smooth change of a (its
/// jumps left out), extrapolated (a = a_n at the first step; see [`SolverMemory`]).
/// The factorised matrix is kept from trial to trial (it was built for an earlier h and
/// state: modified Newton only needs it to be close) and rebuilt from a fresh Jacobian when
/// the corrections contract slower than 0.25, after a Newton failure, and when there is none:
/// here at the first trial of the call; [`advance_adaptive_in`] keeps it from call to call in
/// the caller's [`SolverMemory`]. The iteration has converged when, with the contraction
/// rate ρ of the last two corrections, the predicted remaining displacement error
/// ρ/(1 − ρ) ‖Δq_k‖ is below 10 % of the tolerance (weighted metric); the iterate then gets
/// the geometric tail of the corrections to come added, a_{n+1} = a_k + r/(1 − r) Δa_k with
/// r = ±ρ, negative when the last two corrections point against each other (Aitken's Δ²
/// extrapolation; a departure from plain modified Newton, README "Solver"). Before a rate is
/// known it has converged only if the first correction is below 1 % of the tolerance, and
/// with a kept matrix only at a step of at least 0.9 times the one the matrix was built for
/// (a matrix built for a longer step is too stiff: its corrections shrink slowly, so a small
/// one does not mean a small error). The Zienkiewicz–Xie local
/// error estimate e = (β − ⅙) h² (a_{n+1} − a_n) (weighted max norm) accepts the step if
/// ‖e‖ ≤ tol; the next step is h · clamp(0.9 (tol/‖e‖)^{1/3}, 0.2, 2) (no growth right after
/// a rejection), capped at `max_step`. A trial is rejected and shortened on ‖e‖ > tol (same
/// formula), Newton failure (× ½) or a [`Rejection`] from the physics (× ¼: from an
/// evaluation, or from [`System::check_step`] on the converged end state). The step never
/// passes `t_end`, and a step that would leave less than 1 % of itself before `t_end` is
/// stretched to land (so a landing step may exceed `max_step` by up to 1 %). When a
/// rejection would take h below `min_step`, it fails with a [`SolverError`] carrying the last
/// accepted time (`st` is that state) and, when the final failure was a physics rejection,
/// its mesh. [`System::on_accept`] is called after every accepted step; `st.h_next` keeps the
/// controller's proposal between calls. Counters are added to `stats`.
///
/// **Jump correction** (`set.jump_correction`; a departure from the Newmark scheme of section
/// 3.7, README "Jump correction"). Where [`System::jump_times`] reports jumps of Q at known
/// times τ_k inside the trial step, the step integrates them exactly: with
/// θ_k = (t_{n+1} − τ_k)/h and c_k = M⁻¹ ΔQ_k (from [`System::jump_forces`] at each Newton
/// iterate), a(t) over the step is the trapezoidal rule's linear part plus the steps
/// c_k H(t − τ_k), whose exact shares are θ_k h c_k in v and θ_k² h²/2 c_k in q instead of the
/// rule's γ h c_k and β h² c_k:
/// q_{n+1} = q̃ + β h² a_{n+1} + h² Σ_k (θ_k²/2 − β) c_k,
/// v_{n+1} = ṽ + γ h a_{n+1} + h Σ_k (θ_k − γ) c_k,
/// and the error estimate is that of the smooth part, (β − ⅙) h² (a_{n+1} − a_n − Σ_k c_k).
/// The iteration matrix leaves out the dependence of c_k on the state (modified Newton); the
/// convergence test adds the change of the jumps' share in q to the correction. Without jumps
/// in the step the operations are exactly those of the plain rule.
pub fn advance_adaptive<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
) -> Result<(), SolverError> {
    advance_adaptive_in(
        sys,
        st,
        t_end,
        set,
        stats,
        &mut AdaptiveWorkspace::default(),
        &mut SolverMemory::default(),
    )
}

/// What production mode carries from one call of [`advance_adaptive_in`] to the next besides
/// [`NewmarkState`]: the factorised iteration matrix and the predictor's slope. It is solver
/// state, like [`NewmarkState::h_next`]: the next call's result depends on it (through the
/// Newton iterates, within the Newton tolerance), so a caller that saves and restores
/// `NewmarkState` to replay a run bit for bit saves this with it ([`SolverMemory::to_words`]).
/// Empty by default: the first trial builds the matrix and predicts a = a_n.
///
/// - The iteration matrix is kept between calls because at 1e-4 s communication steps (two
///   substeps per call) building it afresh at every call cost 0.50 Jacobians and
///   factorisations per substep; kept, 0.07 (docs/performance.md, "Session 8").
/// - The predictor of a trial is a_n + θ (ã_n − a_{n−1}) with θ = min(h / h_n, 2), where
///   ã_n − a_{n−1} is the smooth change of a over the last accepted step (its jumps' M⁻¹ ΔQ
///   left out: a jump is not extrapolated) and h_n that step's size; a = a_n when there is
///   none. The cap: with communication steps alternating between 5e-5 s and 2e-8 s, θ
///   uncapped took 2.51 evaluations per substep, capped 1.83 (docs/performance.md,
///   "Session 8").
/// - The step the kept matrix was built for decides whether its first correction may end a
///   trial (`FIRST_CORRECTION_STEP_RATIO`, 0.9; docs/performance.md, "Session 9").
#[derive(Debug, Clone, Default)]
pub struct SolverMemory {
    lu: Option<DenseLu>,
    /// ã_n − a_{n−1} of the last accepted step (0 on held coordinates).
    slope: Vector,
    /// That step's size h_n \[s\] (0: no step yet, the predictor is a_n).
    last_step: f64,
    /// The step the kept matrix was built for \[s\] (0 when none is kept; see
    /// [`FIRST_CORRECTION_STEP_RATIO`]).
    matrix_step: f64,
}

impl SolverMemory {
    /// Words of [`SolverMemory::to_words`]: the LU factors (N²), the slope (N), the last
    /// step, the matrix's step.
    pub const FLOATS: usize = N * N + N + 2;
    /// Integer words: the matrix flag and the permutation.
    pub const INTS: usize = N + 1;

    /// Forget everything (the next trial builds the matrix and predicts a = a_n).
    pub fn clear(&mut self) {
        *self = Self::default();
    }

    /// Whether a factorised matrix is kept.
    pub fn is_kept(&self) -> bool {
        self.lu.is_some()
    }

    /// The memory as plain words: floats = the LU factors by column (`floats[N j + i]`, 0
    /// when no matrix is kept), the slope, the last step, the step the matrix was built for;
    /// ints = `[kept (0 or 1), permutation…]`.
    pub fn to_words(&self) -> ([f64; Self::FLOATS], [u64; Self::INTS]) {
        let mut floats = [0.0; Self::FLOATS];
        let mut ints = [0; Self::INTS];
        if let Some(lu) = &self.lu {
            for (j, column) in lu.columns.iter().enumerate() {
                floats[N * j..N * (j + 1)].copy_from_slice(column);
            }
            ints[0] = 1;
            for (x, &p) in ints[1..].iter_mut().zip(&lu.permutation) {
                *x = p as u64;
            }
        }
        floats[N * N..N * N + N].copy_from_slice(self.slope.as_slice());
        floats[N * N + N] = self.last_step;
        floats[N * N + N + 1] = self.matrix_step;
        (floats, ints)
    }

    /// The inverse of [`SolverMemory::to_words`] (the same bits: 1/U_jj is recomputed as the
    /// factorisation computed it). Fails, naming the word and the rule, on a flag other than
    /// 0 or 1, a permutation that is not one of 0 … N − 1, non-finite factors or a zero pivot,
    /// a non-finite slope, or a last step or matrix step that is negative or not finite.
    pub fn from_words(
        floats: &[f64; Self::FLOATS],
        ints: &[u64; Self::INTS],
    ) -> Result<Self, String> {
        let slope = Vector::from_column_slice(&floats[N * N..N * N + N]);
        if let Some(i) = slope.iter().position(|x| !x.is_finite()) {
            return Err(format!(
                "predictor slope [{i}] = {}: must be finite",
                slope[i]
            ));
        }
        let last_step = floats[N * N + N];
        if !(last_step.is_finite() && last_step >= 0.0) {
            return Err(format!(
                "predictor last step = {last_step}: must be finite and at least 0"
            ));
        }
        let matrix_step = floats[N * N + N + 1];
        if !(matrix_step.is_finite() && matrix_step >= 0.0) {
            return Err(format!(
                "iteration matrix step = {matrix_step}: must be finite and at least 0"
            ));
        }
        let lu = match ints[0] {
            0 => None,
            1 => Some(Self::lu_from_words(floats, ints)?),
            flag => {
                return Err(format!(
                    "iteration matrix flag = {flag}: must be 0 (none kept) or 1 (kept)"
                ))
            }
        };
        Ok(Self {
            lu,
            slope,
            last_step,
            matrix_step,
        })
    }

    fn lu_from_words(
        floats: &[f64; Self::FLOATS],
        ints: &[u64; Self::INTS],
    ) -> Result<DenseLu, String> {
        let mut permutation = [0usize; N];
        let mut seen = [false; N];
        for (k, (p, &x)) in permutation.iter_mut().zip(&ints[1..]).enumerate() {
            let index = usize::try_from(x).ok().filter(|&i| i < N && !seen[i]);
            let Some(i) = index else {
                return Err(format!(
                    "iteration matrix permutation[{k}] = {x}: must be one of 0 … {} not used before",
                    N - 1
                ));
            };
            seen[i] = true;
            *p = i;
        }
        let mut columns = [[0.0; N]; N];
        for (j, column) in columns.iter_mut().enumerate() {
            column.copy_from_slice(&floats[N * j..N * (j + 1)]);
            if let Some(i) = column.iter().position(|x| !x.is_finite()) {
                return Err(format!(
                    "iteration matrix factor ({i}, {j}) = {}: must be finite",
                    column[i]
                ));
            }
            if column[j] == 0.0 {
                return Err(format!(
                    "iteration matrix pivot ({j}, {j}) = 0: must be non-zero"
                ));
            }
        }
        Ok(DenseLu::from_factors(columns, permutation))
    }
}

/// The work buffers of [`advance_adaptive`] (the force evaluation, the trial state, the jumps
/// of a trial step: about 4 kB). Their contents carry nothing from one call to the next (each
/// is written before it is read, given the contract of [`System::evaluate`]); a caller that
/// keeps one across calls saves zeroing them at every call.
#[derive(Debug, Clone, Default)]
pub struct AdaptiveWorkspace {
    eval: Evaluation,
    trial: Trial,
    jumps: Jumps,
}

/// [`advance_adaptive`] with the caller's work buffers, and the [`SolverMemory`] of the
/// caller's previous call in `memory` (empty: the first trial builds the matrix and predicts
/// a = a_n), left there for the next.
pub fn advance_adaptive_in<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    work: &mut AdaptiveWorkspace,
    memory: &mut SolverMemory,
) -> Result<(), SolverError> {
    advance_adaptive_with(sys, st, t_end, set, stats, Isa::best(), work, memory)
}

/// [`advance_adaptive_in`], on the copy `isa` of the substep loop (or the next narrower one
/// the CPU has; [`Isa::Portable`] for the test that all give the same bits).
#[allow(clippy::too_many_arguments)]
fn advance_adaptive_with<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    isa: Isa,
    work: &mut AdaptiveWorkspace,
    memory: &mut SolverMemory,
) -> Result<(), SolverError> {
    #[cfg(target_arch = "x86_64")]
    match isa.usable() {
        // SAFETY: the CPU has the copy's instruction set (`usable` checked it at run time).
        Isa::Avx512 => {
            return unsafe { adaptive_steps_avx512(sys, st, t_end, set, stats, memory, work) }
        }
        Isa::Avx2 => {
            return unsafe { adaptive_steps_avx2(sys, st, t_end, set, stats, memory, work) }
        }
        Isa::Portable => {}
    }
    #[cfg(not(target_arch = "x86_64"))]
    let _ = isa;
    adaptive_steps(sys, st, t_end, set, stats, memory, work)
}

/// [`adaptive_steps`] compiled with AVX2 (no FMA: the same bits as the portable copy).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn adaptive_steps_avx2<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    memory: &mut SolverMemory,
    work: &mut AdaptiveWorkspace,
) -> Result<(), SolverError> {
    adaptive_steps(sys, st, t_end, set, stats, memory, work)
}

/// [`adaptive_steps`] compiled with AVX-512 (F, DQ, VL; no FMA: the same bits).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,avx512f,avx512dq,avx512vl")]
unsafe fn adaptive_steps_avx512<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    memory: &mut SolverMemory,
    work: &mut AdaptiveWorkspace,
) -> Result<(), SolverError> {
    adaptive_steps(sys, st, t_end, set, stats, memory, work)
}

/// The substeps of [`advance_adaptive`]; `memory` holds the factorised iteration matrix kept
/// from trial to trial and the predictor's slope.
#[inline(always)]
fn adaptive_steps<S: System>(
    sys: &mut S,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    memory: &mut SolverMemory,
    work: &mut AdaptiveWorkspace,
) -> Result<(), SolverError> {
    check_interval(st, t_end)?;
    check_positive(st.t, "AdaptiveSettings.tolerance", set.tolerance)?;
    check_positive(st.t, "AdaptiveSettings.min_step", set.min_step)?;
    check_positive(st.t, "AdaptiveSettings.initial_step", set.initial_step)?;
    check_positive(st.t, "AdaptiveSettings.max_step", set.max_step)?;
    if set.max_step < set.min_step {
        return Err(setting_error(
            st.t,
            "AdaptiveSettings.max_step",
            set.max_step,
            "must be at least AdaptiveSettings.min_step",
        ));
    }
    if set.max_newton == 0 {
        return Err(setting_error(
            st.t,
            "AdaptiveSettings.max_newton",
            0,
            "must be at least 1",
        ));
    }
    let model = Model::of(sys);
    if all_active(&model) {
        adaptive_steps_for::<S, true>(sys, &model, st, t_end, set, stats, memory, work)
    } else {
        adaptive_steps_for::<S, false>(sys, &model, st, t_end, set, stats, memory, work)
    }
}

/// The steps of [`adaptive_steps`] (settings checked) for a model whose coordinates are all
/// active (`ALL`) or not.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn adaptive_steps_for<S: System, const ALL: bool>(
    sys: &mut S,
    model: &Model,
    st: &mut NewmarkState,
    t_end: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    memory: &mut SolverMemory,
    work: &mut AdaptiveWorkspace,
) -> Result<(), SolverError> {
    let AdaptiveWorkspace { eval, trial, jumps } = work;
    let mut h_proposed = if st.h_next > 0.0 && st.h_next.is_finite() {
        st.h_next
    } else {
        set.initial_step
    };
    h_proposed = h_proposed.clamp(set.min_step, set.max_step);
    let mut rejected_since_accept = false;
    while st.t < t_end {
        let remaining = t_end - st.t;
        let h_wanted = h_proposed.min(set.max_step);
        // Land on t_end; stretch by up to 1 % rather than leave a sliver.
        let lands = remaining <= (1.0 + SLIVER_FRACTION) * h_wanted;
        let h = if lands { remaining } else { h_wanted };
        let t_new = if lands { t_end } else { st.t + h };
        if t_new <= st.t {
            return Err(resolution_error(st.t, h));
        }
        let outcome = trapezoidal_step::<S, ALL>(
            sys, model, st, t_new, h, set, stats, eval, memory, trial, jumps,
        );
        // The end state of a converged trial, checked by the physics (it was not evaluated).
        let outcome = outcome.and_then(|()| {
            sys.check_step(st.t, &st.q, t_new, &trial.q)
                .map_err(TrialFailure::Rejected)
        });
        let failure = match outcome {
            Ok(()) => {
                // The estimate of the smooth part: a_{n+1} without the jumps' ΔQ (zero when
                // there are none, which leaves a_{n+1} as it is).
                let smooth = if trial.jumped {
                    trial.a - trial.jump
                } else {
                    trial.a
                };
                let error = model.local_error::<ALL>(h, &smooth, &st.a);
                if error <= set.tolerance {
                    // The predictor's slope: the smooth change of a over this step.
                    for i in 0..N {
                        let d = smooth[i] - st.a[i];
                        memory.slope[i] = if model.is_active::<ALL>(i) { d } else { 0.0 };
                    }
                    memory.last_step = h;
                    st.t = t_new;
                    st.q = trial.q;
                    st.v = trial.v;
                    st.a = trial.a;
                    stats.accepted += 1;
                    sys.on_accept(st.t, h, &st.q, &st.v, &st.a);
                    h_proposed = next_step(h, h_wanted, error, rejected_since_accept, set);
                    rejected_since_accept = false;
                    st.h_next = h_proposed;
                    continue;
                }
                TrialFailure::Error(error)
            }
            Err(failure) => {
                if !matches!(failure, TrialFailure::Rejected(_)) {
                    // Newton failed: start the retry from a fresh iteration matrix.
                    memory.lu = None;
                }
                failure
            }
        };
        stats.rejected += 1;
        rejected_since_accept = true;
        let h_shrunk = h * failure.step_ratio(set.tolerance);
        if h_shrunk < set.min_step {
            return Err(failure.into_error(st.t, h_shrunk, set));
        }
        h_proposed = h_shrunk;
    }
    Ok(())
}

/// Constant data of the system, copied once per advance call (so the system can be borrowed
/// mutably for evaluations).
struct Model {
    mass: Vector,
    /// 1 / M_ii (for the jump shares, which multiply by it).
    inverse_mass: [f64; N],
    active: [bool; N],
    weights: Vector,
}

impl Model {
    fn of<S: System>(sys: &S) -> Self {
        let mass = *sys.mass();
        Self {
            mass,
            inverse_mass: std::array::from_fn(|i| 1.0 / mass[i]),
            active: *sys.active(),
            weights: *sys.error_weights(),
        }
    }

    /// a = M⁻¹ Q on active coordinates, 0 on held ones (M diagonal).
    fn acceleration(&self, force: &Vector) -> Vector {
        let mut a = Vector::zeros();
        for i in 0..N {
            if self.active[i] {
                a[i] = force[i] / self.mass[i];
            }
        }
        a
    }

    /// Whether coordinate i is integrated. `ALL` says that every coordinate is (checked once
    /// per call of the integrators, see [`all_active`]): the loops over the coordinates then
    /// compile without the selects between active and held values. With all coordinates
    /// active (the 11-DOF model) that took 6 % of the instructions off a production substep
    /// and off a thesis step (tests/instruction_budget.rs; docs/performance.md, "Session 11").
    #[inline(always)]
    fn is_active<const ALL: bool>(&self, i: usize) -> bool {
        ALL || self.active[i]
    }

    /// w_i |x| for coordinate i when it is active, 0 when it is held: a term of the weighted
    /// max norm.
    #[inline(always)]
    fn weighted<const ALL: bool>(&self, i: usize, x: f64) -> f64 {
        if self.is_active::<ALL>(i) {
            self.weights[i] * x.abs()
        } else {
            0.0
        }
    }

    /// max_i w_i |d_i| over active coordinates (the metric of eq. 3.41 and of the tolerance);
    /// NaN if any of them is NaN (so callers see a non-finite norm).
    #[inline(always)]
    fn weighted_norm<const ALL: bool>(&self, d: &Vector) -> f64 {
        let mut norm = 0.0_f64;
        let mut nan = false;
        for i in 0..N {
            let e = self.weighted::<ALL>(i, d[i]);
            nan |= e.is_nan();
            norm = larger(norm, e);
        }
        if nan {
            f64::NAN
        } else {
            norm
        }
    }

    /// Zienkiewicz–Xie local displacement error estimate of the Newmark family,
    /// e = (β − ⅙) h² (a_{n+1} − a_n), weighted max norm.
    #[inline(always)]
    fn local_error<const ALL: bool>(&self, h: f64, a_new: &Vector, a_old: &Vector) -> f64 {
        let scale = (TRAPEZOIDAL_BETA - 1.0 / 6.0) * h * h;
        (self.weighted_norm::<ALL>(&(a_new - a_old)) * scale).abs()
    }
}

/// Whether every coordinate of the model is integrated (the 11-DOF model; the 7-DOF and
/// single-wheel variants hold some), which selects the integrators' copies without the
/// active/held selects (see [`Model::is_active`]).
fn all_active(model: &Model) -> bool {
    model.active.iter().all(|&a| a)
}

/// One evaluation of Q, counted, with non-finite results turned into a rejection.
#[inline(always)]
fn evaluate<S: System>(
    sys: &mut S,
    t: f64,
    q: &Vector,
    v: &Vector,
    jacobian: bool,
    eval: &mut Evaluation,
    stats: &mut StepStats,
) -> Result<(), Rejection> {
    stats.evaluations += 1;
    sys.evaluate(t, q, v, jacobian, eval)?;
    let finite = all_finite(eval.force.as_slice())
        && (!jacobian
            || (all_finite(eval.d_force_dq.as_slice()) && all_finite(eval.d_force_dv.as_slice())));
    if finite {
        Ok(())
    } else {
        Err(non_finite_rejection(sys, eval, jacobian))
    }
}

/// Which coordinates' forces (else derivatives) were not finite, as [`System::non_finite`]
/// names them.
#[cold]
#[inline(never)]
fn non_finite_rejection<S: System>(sys: &S, eval: &Evaluation, jacobian: bool) -> Rejection {
    let forces: [bool; N] = std::array::from_fn(|i| !eval.force[i].is_finite());
    if forces.contains(&true) {
        return sys.non_finite(&forces, false);
    }
    // The Jacobians' rows (row i: the derivatives of Q_i).
    let rows: [bool; N] = std::array::from_fn(|i| {
        jacobian
            && (eval.d_force_dq.row(i).iter().any(|x| !x.is_finite())
                || eval.d_force_dv.row(i).iter().any(|x| !x.is_finite()))
    });
    sys.non_finite(&rows, true)
}

/// The larger of a running maximum and a new non-negative term, a NaN term ignored (the
/// callers flag NaN separately): one compare-and-select, where `f64::max`'s NaN rule adds two
/// more instructions to the loop-carried chain of the norms.
#[inline(always)]
fn larger(norm: f64, term: f64) -> f64 {
    if term > norm {
        term
    } else {
        norm
    }
}

/// Whether every value is finite (no early exit, so the check vectorises).
#[inline(always)]
fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, x| ok & x.is_finite())
}

/// One step of the linear acceleration method iterated to eq. 3.41 (see [`advance_thesis`]):
/// on success `st` holds the new (t, q, v, a); on failure it is left as it was.
///
/// The Newmark relations of section 3.7, q̃ = q_n + h v_n + h² (½ − β) a_n,
/// ṽ = v_n + h (1 − γ) a_n, q = q̃ + β h² a, v = ṽ + γ h a (held coordinates keep q_n, v_n
/// bit for bit), are written out per coordinate in the loops that need them, which keeps the
/// vectors in registers.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn thesis_step<S: System, const ALL: bool>(
    sys: &mut S,
    model: &Model,
    st: &mut NewmarkState,
    t_new: f64,
    h: f64,
    set: &ThesisSettings,
    stats: &mut StepStats,
    eval: &mut Evaluation,
) -> Result<(), SolverError> {
    let beta_h2 = THESIS_BETA * h * h;
    let gamma_h = GAMMA * h;
    let explicit_q = h * h * (0.5 - THESIS_BETA);
    let explicit_v = h * (1.0 - GAMMA);
    // q̃, ṽ and the predictor a⁰ = a_n (held coordinates: q_n, v_n and a = 0 throughout).
    let mut q_tilde = [0.0; N];
    let mut v_tilde = [0.0; N];
    let mut q = Vector::zeros();
    let mut v = Vector::zeros();
    for i in 0..N {
        if model.is_active::<ALL>(i) {
            q_tilde[i] = st.q[i] + h * st.v[i] + explicit_q * st.a[i];
            v_tilde[i] = st.v[i] + explicit_v * st.a[i];
            q[i] = q_tilde[i] + beta_h2 * st.a[i];
            v[i] = v_tilde[i] + gamma_h * st.a[i];
        } else {
            q_tilde[i] = st.q[i];
            v_tilde[i] = st.v[i];
            q[i] = st.q[i];
            v[i] = st.v[i];
        }
    }
    let mut a = Vector::zeros();
    let mut change = f64::INFINITY;
    for _ in 0..set.max_iterations {
        if let Err(r) = evaluate(sys, t_new, &q, &v, false, eval, stats) {
            return Err(thesis_rejection(st.t, t_new, h, r));
        }
        // a = M⁻¹ Q, q, v from the Newmark relations, and the weighted max norm of the
        // displacement change (eq. 3.41; NaN if any change is NaN).
        let mut norm = 0.0_f64;
        let mut nan = false;
        for i in 0..N {
            if model.is_active::<ALL>(i) {
                a[i] = eval.force[i] / model.mass[i];
                let q_next = q_tilde[i] + beta_h2 * a[i];
                v[i] = v_tilde[i] + gamma_h * a[i];
                let e = model.weights[i] * (q_next - q[i]).abs();
                nan |= e.is_nan();
                norm = larger(norm, e);
                q[i] = q_next;
            }
        }
        change = if nan { f64::NAN } else { norm };
        if change <= set.xi {
            st.t = t_new;
            st.q = q;
            st.v = v;
            st.a = a;
            return Ok(());
        }
        if !change.is_finite() {
            break;
        }
    }
    Err(thesis_no_convergence(st.t, t_new, change, set))
}

/// The error of a thesis-mode step whose state the physics rejected.
#[cold]
#[inline(never)]
fn thesis_rejection(t: f64, t_new: f64, h: f64, r: Rejection) -> SolverError {
    SolverError {
        time: t,
        mesh: r.mesh,
        cause: format!(
            "thesis mode: the state at t = {t_new:.9} s was rejected ({}); the fixed step \
             h = {h:.3e} s cannot be shortened",
            r.cause
        ),
    }
}

/// The error of a thesis-mode step whose iteration of eq. 3.41 did not converge.
#[cold]
#[inline(never)]
fn thesis_no_convergence(t: f64, t_new: f64, change: f64, set: &ThesisSettings) -> SolverError {
    SolverError {
        time: t,
        mesh: None,
        cause: format!(
            "thesis mode: the iteration of eq. 3.41 did not converge at t = {t_new:.9} s: \
             displacement change {change:.3e} > xi = {:.3e} after {} iterations \
             (reduce the fixed step, {:.3e} s: solver.fixed_step in the FMU)",
            set.xi, set.max_iterations, set.step
        ),
    }
}

/// Why a trial step of production mode was not accepted.
#[derive(Debug, Clone, Copy)]
enum TrialFailure {
    /// The physics refused a trial state.
    Rejected(Rejection),
    /// Newton's corrections grew although the Jacobian was fresh.
    NewtonDiverged,
    /// Newton did not converge within `max_newton` iterations.
    NewtonNotConverged,
    /// The iteration matrix could not be factorised.
    Singular,
    /// The local error estimate exceeded the tolerance.
    Error(f64),
}

impl TrialFailure {
    /// h_retry / h.
    fn step_ratio(&self, tolerance: f64) -> f64 {
        match self {
            TrialFailure::Rejected(_) => REJECTION_RATIO,
            TrialFailure::NewtonDiverged
            | TrialFailure::NewtonNotConverged
            | TrialFailure::Singular => NEWTON_FAILURE_RATIO,
            TrialFailure::Error(e) => error_ratio(tolerance, *e).min(STEP_SAFETY),
        }
    }

    fn into_error(self, time: f64, h: f64, set: &AdaptiveSettings) -> SolverError {
        let (mesh, reason) = match self {
            TrialFailure::Rejected(r) => (r.mesh, format!("the state was rejected: {}", r.cause)),
            TrialFailure::NewtonDiverged => (None, "the Newton iteration diverged".to_string()),
            TrialFailure::NewtonNotConverged => (
                None,
                format!(
                    "the Newton iteration did not converge in AdaptiveSettings.max_newton = {} \
                     iterations",
                    set.max_newton
                ),
            ),
            TrialFailure::Singular => (None, "the iteration matrix is singular".to_string()),
            TrialFailure::Error(e) => (
                None,
                format!(
                    "the local error estimate {e:.3e} exceeds AdaptiveSettings.tolerance = {:.3e}",
                    set.tolerance
                ),
            ),
        };
        SolverError {
            time,
            mesh,
            cause: format!(
                "{reason}; the substep would fall to {h:.3e} s, below the solver's smallest \
                 substep, {:.3e} s",
                set.min_step
            ),
        }
    }
}

/// The step proposed after an accepted step of size h (`h_wanted`: the step the controller
/// wanted before it was shortened to land, `error`: its local error estimate, ≤ the
/// tolerance): h · error_ratio, the ratio capped at 1 after a rejection since the last
/// accepted step, at least `h_wanted` when h was shortened to land (a landing step says
/// nothing against the step wanted), within [`AdaptiveSettings::min_step`,
/// `AdaptiveSettings::max_step`].
///
/// Most substeps of the idle case sit at `max_step` (two per 1e-4 s communication step), and
/// then the ratio only needs to be known to reach max_step / h: when the error is small enough
/// for that, with a margin of 1e-12 relative that covers the roundings of both ways, the cube
/// root is skipped and the result, `max_step`, is the one the full computation gives, bit for
/// bit (−1.1 % instructions per production substep; docs/performance.md, "Session 11").
#[inline(always)]
fn next_step(h: f64, h_wanted: f64, error: f64, rejected: bool, set: &AdaptiveSettings) -> f64 {
    // The ratio from which h · ratio reaches the cap, with the margin; not beyond the largest
    // ratio the controller allows here.
    let binding = set.max_step / h * (1.0 + 1e-12);
    let largest = if rejected { 1.0 } else { STEP_MAX_RATIO };
    if binding <= largest {
        // 0.9 (tol/e)^(1/3) ≥ binding ⇔ e (binding/0.9)³ ≤ tol.
        let t = binding / STEP_SAFETY;
        if error * (t * t * t) * (1.0 + 1e-12) <= set.tolerance {
            return set.max_step;
        }
    }
    let mut ratio = error_ratio(set.tolerance, error);
    if rejected {
        ratio = ratio.min(1.0);
    }
    let h_new = (h * ratio).max(if h < h_wanted { h_wanted } else { 0.0 });
    h_new.clamp(set.min_step, set.max_step)
}

/// h_new / h = clamp(0.9 (tol/‖e‖)^{1/3}, 0.2, 2) (local error of order h³).
fn error_ratio(tolerance: f64, error: f64) -> f64 {
    if error > 0.0 {
        (STEP_SAFETY * (tolerance / error).cbrt()).clamp(STEP_MIN_RATIO, STEP_MAX_RATIO)
    } else {
        STEP_MAX_RATIO
    }
}

/// The state a trial step reaches: (q_{n+1}, v_{n+1}, a_{n+1}), and with the jump correction
/// M⁻¹ Σ_k ΔQ_k of the jumps inside the step.
#[derive(Debug, Clone, Copy, Default)]
struct Trial {
    q: Vector,
    v: Vector,
    a: Vector,
    /// Whether the step integrated jumps (`jump` is then M⁻¹ Σ_k ΔQ_k).
    jumped: bool,
    jump: Vector,
}

/// One trial step of the trapezoidal rule by modified Newton (see [`advance_adaptive`]);
/// on success `trial` holds (q_{n+1}, v_{n+1}, a_{n+1}).
///
/// The Newmark relations of section 3.7 (as in [`thesis_step`], with β = ¼) are written out
/// per coordinate and fused with the Newton update and its norms in one loop.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn trapezoidal_step<S: System, const ALL: bool>(
    sys: &mut S,
    model: &Model,
    st: &NewmarkState,
    t_new: f64,
    h: f64,
    set: &AdaptiveSettings,
    stats: &mut StepStats,
    eval: &mut Evaluation,
    memory: &mut SolverMemory,
    trial: &mut Trial,
    jumps: &mut Jumps,
) -> Result<(), TrialFailure> {
    let beta_h2 = TRAPEZOIDAL_BETA * h * h;
    let gamma_h = GAMMA * h;
    let explicit_q = h * h * (0.5 - TRAPEZOIDAL_BETA);
    let explicit_v = h * (1.0 - GAMMA);
    let newton_tolerance = NEWTON_TOLERANCE_FRACTION * set.tolerance;
    let first_correction_tolerance = FIRST_CORRECTION_FRACTION * set.tolerance;
    // The unknown is a_{n+1} (q and v follow from the Newmark relations): iterating on a
    // avoids recovering it as (q − q̃)/(β h²), which would cancel digits of large q.
    // q̃, ṽ and the predictor (below; held coordinates: q_n, v_n, and a = a_n unchanged).
    let mut q_tilde = [0.0; N];
    let mut v_tilde = [0.0; N];
    // Jumps of Q at known times inside the step (a tooth entering or leaving contact): the
    // Newmark relations get the exact share of each jump, see `jump_shares`.
    let jumping = set.jump_correction && sys.jump_times(st.t, t_new, jumps) && jumps.count > 0;
    let Trial {
        q,
        v,
        a,
        jumped,
        jump,
    } = trial;
    *jumped = jumping;
    *jump = Vector::zeros();
    let mut jump_q = [0.0; N];
    let mut jump_v = [0.0; N];
    // The predictor: a_n plus the last step's smooth change of a, scaled to this step (a_n
    // when there is none; held coordinates: slope 0). The scale is capped at the controller's
    // largest growth: after a step much shorter than this one (a landing step, a tiny
    // communication step) that change is mostly the last step's Newton error, not a trend.
    let theta = if memory.last_step > 0.0 {
        (h / memory.last_step).min(STEP_MAX_RATIO)
    } else {
        0.0
    };
    for i in 0..N {
        let predicted = st.a[i] + theta * memory.slope[i];
        a[i] = if model.is_active::<ALL>(i) {
            predicted
        } else {
            st.a[i]
        };
    }
    for i in 0..N {
        if model.is_active::<ALL>(i) {
            q_tilde[i] = st.q[i] + h * st.v[i] + explicit_q * st.a[i];
            v_tilde[i] = st.v[i] + explicit_v * st.a[i];
            q[i] = q_tilde[i] + beta_h2 * a[i];
            v[i] = v_tilde[i] + gamma_h * a[i];
        } else {
            q_tilde[i] = st.q[i];
            v_tilde[i] = st.v[i];
            q[i] = st.q[i];
            v[i] = st.v[i];
        }
    }
    // The iteration matrix of an earlier trial (another h, another state) is kept while the
    // corrections contract fast; it is rebuilt from a fresh Jacobian when they do not.
    let factorization = &mut memory.lu;
    let mut refresh = factorization.is_none();
    let mut previous_norm = f64::INFINITY;
    let mut previous_correction = Vector::zeros();
    for iteration in 0..set.max_newton {
        let fresh = refresh;
        evaluate(sys, t_new, q, v, fresh, eval, stats).map_err(TrialFailure::Rejected)?;
        if fresh {
            *factorization = DenseLu::factor(iteration_matrix(model, eval, beta_h2, gamma_h));
            memory.matrix_step = h;
            stats.factorizations += 1;
            refresh = false;
        }
        let Some(lu) = factorization.as_ref() else {
            return Err(TrialFailure::Singular);
        };
        // The jumps' shares at this iterate (the iteration matrix leaves out their dependence
        // on the state: modified Newton), and how far they moved q since the last iterate.
        let mut jump_change = 0.0_f64;
        if jumping {
            sys.jump_forces(q, v, jumps);
            jump_change = jump_shares::<ALL>(model, jumps, h, &mut jump_q, &mut jump_v, jump);
        }
        // The Newmark relations with the jumps' shares: q and v of coordinate i at a_new.
        let newmark = |i: usize, a_new: f64| {
            let mut q_new = q_tilde[i] + beta_h2 * a_new;
            let mut v_new = v_tilde[i] + gamma_h * a_new;
            if jumping {
                q_new += jump_q[i];
                v_new += jump_v[i];
            }
            (q_new, v_new)
        };
        // Newton correction (β h² S) Δa = −R, R = M a − Q(t+h, q, v); held rows: 0.
        // (Branch-free over the coordinates, held ones selected away, so that the loops
        // vectorise.)
        let mut correction = Vector::zeros();
        for i in 0..N {
            let r = eval.force[i] - model.mass[i] * a[i];
            correction[i] = if model.is_active::<ALL>(i) { r } else { 0.0 };
        }
        lu.solve(&mut correction);
        // a += Δa, the weighted max norms of Δa and of the evaluated q (NaN if any term is
        // NaN), and q, v of the new a (held coordinates: a, q, v as they are).
        let (mut correction_norm, mut q_norm) = (0.0_f64, 0.0_f64);
        let (mut correction_nan, mut q_nan) = (false, false);
        for i in 0..N {
            let active = model.is_active::<ALL>(i);
            let a_new = a[i] + correction[i];
            // `Model::weighted` written out with the `active` already loaded: calling it here
            // compiled to 0.5 % more instructions in production mode.
            let ec = if active {
                model.weights[i] * correction[i].abs()
            } else {
                0.0
            };
            correction_nan |= ec.is_nan();
            correction_norm = larger(correction_norm, ec);
            let eq = if active {
                model.weights[i] * q[i].abs()
            } else {
                0.0
            };
            q_nan |= eq.is_nan();
            q_norm = larger(q_norm, eq);
            let (q_new, v_new) = newmark(i, a_new);
            a[i] = if active { a_new } else { a[i] };
            q[i] = if active { q_new } else { q[i] };
            v[i] = if active { v_new } else { v[i] };
        }
        // Size of the correction as a displacement, Δq = β h² Δa, in the weighted metric
        // (with jumps: plus the change of their share in q, an upper bound).
        let norm = beta_h2
            * if correction_nan {
                f64::NAN
            } else {
                correction_norm
            };
        let norm = if jumping { norm + jump_change } else { norm };
        if !norm.is_finite() {
            return Err(TrialFailure::NewtonDiverged);
        }
        // Rounding floor: displacements cannot be resolved below a few ulps.
        let floor = 16.0 * f64::EPSILON * if q_nan { f64::NAN } else { q_norm };
        let rate = if iteration > 0 {
            norm / previous_norm
        } else {
            0.0
        };
        // Predicted remaining error of a linearly converging iteration (rate/(1 − rate)), once
        // a rate has been observed, that is, the last two corrections came from the same
        // matrix. Before that, the correction of a fresh matrix (Newton proper, quadratic)
        // against the stricter first-correction tolerance, and so when the corrections do not
        // shrink; the first correction of a kept matrix likewise, but only at a step at least
        // 0.9 times the one the matrix was built for. With corrections shrinking by r the
        // error left after one is r/(1 − r) times it, and a matrix built for a longer step is
        // stiffer than the one the step needs: in the stiffness-dominated limit
        // r = 1 − (h/h_m)², near 1 before a short landing step (there only the rounding floor
        // ends the iteration at once); at h ≥ 0.9 h_m, r ≤ 0.19 from the step alone.
        let contracting = iteration > 0 && !fresh && rate < 1.0;
        let (remaining, limit) = if contracting {
            (rate / (1.0 - rate) * norm, newton_tolerance)
        } else if iteration > 0 || fresh || h >= FIRST_CORRECTION_STEP_RATIO * memory.matrix_step {
            (norm, first_correction_tolerance)
        } else {
            (norm, 0.0)
        };
        if remaining <= limit.max(floor) {
            if contracting {
                // Aitken's Δ² extrapolation: the corrections of a linearly converging
                // iteration are multiplied by r each (|r| = ρ; r < 0 when they alternate,
                // as where the kept matrix is softer than the film has become), so the ones
                // still to come sum to r/(1 − r) times the last; add them. The sign of r is
                // that of the weighted dot product of the last two corrections (the
                // dominant mode's). Left in, the error this removes fed the reverse wheel's
                // spurious rattle at loose settings (tests/physics.rs, loose_settings_…).
                let mut dot = 0.0;
                for i in 0..N {
                    let w = model.weights[i];
                    dot += w * w * correction[i] * previous_correction[i];
                }
                let r = if dot < 0.0 { -rate } else { rate };
                let tail = r / (1.0 - r);
                for i in 0..N {
                    let active = model.is_active::<ALL>(i);
                    let a_new = a[i] + tail * correction[i];
                    let (q_new, v_new) = newmark(i, a_new);
                    a[i] = if active { a_new } else { a[i] };
                    q[i] = if active { q_new } else { q[i] };
                    v[i] = if active { v_new } else { v[i] };
                }
            }
            return Ok(());
        }
        if iteration > 0 && rate >= 1.0 && fresh {
            return Err(TrialFailure::NewtonDiverged);
        }
        if rate > NEWTON_SLOW_RATE {
            refresh = true;
        }
        previous_norm = norm;
        previous_correction = correction;
    }
    Err(TrialFailure::NewtonNotConverged)
}

/// The jump correction's shares in q and v (see [`advance_adaptive`]): for jumps k with
/// θ_k = (t_{n+1} − τ_k)/h and c_k = M⁻¹ ΔQ_k,
/// q_{n+1} = q̃ + β h² a_{n+1} + h² Σ_k (θ_k²/2 − β) c_k,
/// v_{n+1} = ṽ + γ h a_{n+1} + h Σ_k (θ_k − γ) c_k;
/// `jump` gets Σ_k c_k (for the error estimate). Returns the weighted max norm of the change
/// of the share in q since the previous call (the shares start at 0; NaN propagates).
#[inline(always)]
fn jump_shares<const ALL: bool>(
    model: &Model,
    jumps: &Jumps,
    h: f64,
    jump_q: &mut [f64; N],
    jump_v: &mut [f64; N],
    jump: &mut Vector,
) -> f64 {
    let count = jumps.count.min(jumps.after.len());
    // The sums over the jumps, jump by jump across the coordinates (each coordinate's sum in
    // the order of the jumps).
    let (mut in_q, mut in_v, mut total) = ([0.0; N], [0.0; N], [0.0; N]);
    for k in 0..count {
        let theta = jumps.after[k];
        let share_q = 0.5 * theta * theta - TRAPEZOIDAL_BETA;
        let share_v = theta - GAMMA;
        let force = &jumps.force[k];
        for i in 0..N {
            let f = force[i];
            in_q[i] += share_q * f;
            in_v[i] += share_v * f;
            total[i] += f;
        }
    }
    // Held coordinates keep their shares (0) and add nothing to the change.
    let mut change = 0.0_f64;
    let mut nan = false;
    for i in 0..N {
        let active = model.is_active::<ALL>(i);
        let inverse_mass = model.inverse_mass[i];
        let q_share = h * h * in_q[i] * inverse_mass;
        let d = model.weighted::<ALL>(i, q_share - jump_q[i]);
        nan |= d.is_nan();
        change = larger(change, d);
        jump_q[i] = if active { q_share } else { jump_q[i] };
        jump_v[i] = if active {
            h * in_v[i] * inverse_mass
        } else {
            jump_v[i]
        };
        jump[i] = if active {
            total[i] * inverse_mass
        } else {
            jump[i]
        };
    }
    if nan {
        f64::NAN
    } else {
        change
    }
}

/// The production iteration matrix S = M/(β h²) − ∂Q/∂q − (γ/(β h)) ∂Q/∂q̇, scaled by β h²
/// because the unknown is the acceleration: β h² S = M − β h² ∂Q/∂q − γ h ∂Q/∂q̇. Held rows
/// and columns are replaced by the identity.
/// The matrix is returned column by column (`s[j][i]` = S_ij, as nalgebra stores the
/// Jacobians), for [`DenseLu`].
#[inline(always)]
fn iteration_matrix(model: &Model, eval: &Evaluation, beta_h2: f64, gamma_h: f64) -> [[f64; N]; N] {
    let mut s = [[0.0; N]; N];
    let dq = eval.d_force_dq.as_slice();
    let dv = eval.d_force_dv.as_slice();
    for (column, (dq_col, dv_col)) in s.iter_mut().zip(dq.chunks_exact(N).zip(dv.chunks_exact(N))) {
        for (x, (&k, &c)) in column.iter_mut().zip(dq_col.iter().zip(dv_col)) {
            *x = -k * beta_h2 - c * gamma_h;
        }
    }
    for (i, column) in s.iter_mut().enumerate() {
        column[i] += model.mass[i];
    }
    for i in 0..N {
        if !model.active[i] {
            s[i] = [0.0; N];
            for column in s.iter_mut() {
                column[i] = 0.0;
            }
            s[i][i] = 1.0;
        }
    }
    s
}

/// LU factorisation with partial (row) pivoting of an N × N matrix, on the stack: P S = L U
/// with L unit lower triangular. Columns whose U entry in the pivot row is zero are skipped, which makes the
/// factorisation cheap for the nearly block-diagonal iteration matrix of the gearbox (each
/// wheel couples only to its output shaft, and the reverse wheel to the 1st).
///
/// The factorisation also forms S⁻¹, and Newton's solves multiply by it. A kept matrix serves
/// about 55 solves per factorisation (2.16 solves per substep, 0.04 factorisations), and the
/// forward and back substitutions are two chains of eleven dependent steps on the iteration's
/// critical path, where the product is eleven independent columns: production mode −4 to −5 %
/// wall time (session 10, alternated runs; work counts unchanged). The idle case's iteration matrices have condition numbers up to 2e4, so the
/// product's extra rounding (about the condition number times ε) is far below what modified
/// Newton resolves; `dense_lu_solves_to_round_off` checks it against the substitutions at a
/// condition number of 6e4.
#[derive(Debug, Clone)]
struct DenseLu {
    /// The factors stored by column: `columns[j][i]` is L_ij below the diagonal (i > j; L's
    /// unit diagonal is not stored), U_ij on and above it; row i is row `permutation[i]` of
    /// the factorised matrix. Column storage makes the solve's updates contiguous.
    columns: [[f64; N]; N],
    /// 1 / U_jj: the back substitution multiplies (its eleven divisions formed one dependent
    /// chain, a third of the solve).
    inverse_diagonal: [f64; N],
    permutation: [usize; N],
    /// S⁻¹ by column, formed from the factors by [`DenseLu::solve_by_substitution`] of the
    /// unit vectors: [`DenseLu::solve`] multiplies by it.
    inverse: [[f64; N]; N],
}

impl DenseLu {
    /// From the factors and the permutation (non-zero pivots), completed with 1 / U_jj and
    /// S⁻¹ (see [`DenseLu::inverse`]).
    fn from_factors(columns: [[f64; N]; N], permutation: [usize; N]) -> Self {
        let mut lu = Self {
            columns,
            inverse_diagonal: std::array::from_fn(|j| 1.0 / columns[j][j]),
            permutation,
            inverse: [[0.0; N]; N],
        };
        for j in 0..N {
            let mut e = Vector::zeros();
            e[j] = 1.0;
            lu.solve_by_substitution(&mut e);
            lu.inverse[j].copy_from_slice(e.as_slice());
        }
        lu
    }

    /// Factorise S given by columns (`columns[j][i]` = S_ij); `None` when it is singular (a
    /// zero pivot column). Right-looking, column by column: the multipliers of column k, then
    /// each later column j updated by its U_kj (skipped where U_kj = 0), contiguous in the
    /// column storage. Non-finite entries are not checked here: they make the solution
    /// non-finite.
    #[inline(always)]
    fn factor(mut columns: [[f64; N]; N]) -> Option<Self> {
        let mut permutation = [0usize; N];
        for (i, p) in permutation.iter_mut().enumerate() {
            *p = i;
        }
        for k in 0..N {
            let mut pivot_row = k;
            let mut largest = columns[k][k].abs();
            for (r, &x) in columns[k].iter().enumerate().skip(k + 1) {
                let v = x.abs();
                if v > largest {
                    largest = v;
                    pivot_row = r;
                }
            }
            if largest == 0.0 {
                return None;
            }
            if pivot_row != k {
                for column in columns.iter_mut() {
                    column.swap(pivot_row, k);
                }
                permutation.swap(pivot_row, k);
            }
            let (done, rest) = columns.split_at_mut(k + 1);
            let pivot_column = &mut done[k];
            let inverse = 1.0 / pivot_column[k];
            for l in pivot_column[k + 1..].iter_mut() {
                *l *= inverse;
            }
            let multipliers = &pivot_column[k + 1..];
            for column in rest.iter_mut() {
                let u = column[k];
                if u != 0.0 {
                    for (x, &l) in column[k + 1..].iter_mut().zip(multipliers) {
                        *x -= l * u;
                    }
                }
            }
        }
        Some(Self::from_factors(columns, permutation))
    }

    /// Solve S x = b in place (b becomes x). Column by column (each solved unknown updates
    /// the rows below, then above, it), so the updates are independent of one another rather
    /// than one long chain of dependent additions.
    #[inline(always)]
    fn solve_by_substitution(&self, b: &mut Vector) {
        let mut x = [0.0; N];
        for (xi, &p) in x.iter_mut().zip(&self.permutation) {
            *xi = b[p];
        }
        // L y = P b (unit diagonal).
        for (j, column) in self.columns.iter().enumerate() {
            let (solved, rest) = x.split_at_mut(j + 1);
            let xj = solved[j];
            for (xi, l) in rest.iter_mut().zip(&column[j + 1..]) {
                *xi -= l * xj;
            }
        }
        // U x = y.
        for (j, column) in self.columns.iter().enumerate().rev() {
            let (rest, solved) = x.split_at_mut(j);
            let xj = solved[0] * self.inverse_diagonal[j];
            solved[0] = xj;
            for (xi, u) in rest.iter_mut().zip(&column[..j]) {
                *xi -= u * xj;
            }
        }
        for (bi, xi) in b.iter_mut().zip(x) {
            *bi = xi;
        }
    }

    /// Solve S x = b in place as x = S⁻¹ b: every product independent, summed in two
    /// interleaved partial sums (the substitutions are two dependent chains of eleven steps
    /// each, on the Newton iteration's critical path).
    #[inline(always)]
    fn solve(&self, b: &mut Vector) {
        let mut even = [0.0; N];
        let mut odd = [0.0; N];
        for j in (0..N).step_by(2) {
            let (c, bj) = (&self.inverse[j], b[j]);
            for i in 0..N {
                even[i] += c[i] * bj;
            }
        }
        for j in (1..N).step_by(2) {
            let (c, bj) = (&self.inverse[j], b[j]);
            for i in 0..N {
                odd[i] += c[i] * bj;
            }
        }
        for i in 0..N {
            b[i] = even[i] + odd[i];
        }
    }
}

fn check_interval(st: &NewmarkState, t_end: f64) -> Result<(), SolverError> {
    if !st.t.is_finite() {
        return Err(setting_error(
            st.t,
            "NewmarkState.t",
            st.t,
            "must be finite",
        ));
    }
    if !t_end.is_finite() || t_end < st.t {
        return Err(setting_error(
            st.t,
            "t_end",
            t_end,
            "must be finite and not before the current time",
        ));
    }
    Ok(())
}

fn check_positive(time: f64, name: &str, value: f64) -> Result<(), SolverError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(setting_error(time, name, value, "must be finite and > 0"))
    }
}

fn setting_error(time: f64, name: &str, value: impl std::fmt::Display, rule: &str) -> SolverError {
    SolverError {
        time,
        mesh: None,
        cause: format!("`{name}` = {value}: {rule}"),
    }
}

fn resolution_error(time: f64, h: f64) -> SolverError {
    SolverError {
        time,
        mesh: None,
        cause: format!("the substep {h:.3e} s is below the time resolution at t = {time:.9} s"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::solver::{Matrix, MAX_JUMPS};

    /// A system whose evaluation gives NaN in one force (or one Jacobian row) and names its
    /// coordinates itself: the rejection carries that name (before session 35 every such
    /// evaluation read "the force evaluation returned a non-finite value").
    #[test]
    fn a_non_finite_force_is_rejected_by_the_systems_name_for_it() {
        struct Named;
        impl System for Named {
            fn mass(&self) -> &Vector {
                unreachable!()
            }
            fn active(&self) -> &[bool; N] {
                unreachable!()
            }
            fn error_weights(&self) -> &Vector {
                unreachable!()
            }
            fn evaluate(
                &mut self,
                _t: f64,
                q: &Vector,
                _v: &Vector,
                jacobian: bool,
                out: &mut Evaluation,
            ) -> Result<(), Rejection> {
                out.force = Vector::zeros();
                out.force[4] = q[0]; // NaN when q[0] is
                if jacobian {
                    out.d_force_dq = Matrix::zeros();
                    out.d_force_dv = Matrix::zeros();
                    out.d_force_dv[(8, 2)] = q[1];
                }
                Ok(())
            }
            fn on_accept(&mut self, _t: f64, _h: f64, _q: &Vector, _v: &Vector, _a: &Vector) {}
            fn non_finite(&self, non_finite: &[bool; N], derivative: bool) -> Rejection {
                const NAMES: [&str; 4] = ["force 4", "force 8", "derivative of 8", "other"];
                let only = |i: usize| (0..N).all(|k| non_finite[k] == (k == i));
                let k = match derivative {
                    false if only(4) => 0,
                    false if only(8) => 1,
                    true if only(8) => 2,
                    _ => 3,
                };
                Rejection {
                    mesh: non_finite.iter().position(|&b| b),
                    cause: NAMES[k],
                }
            }
        }
        let mut eval = Evaluation::default();
        let mut stats = StepStats::default();
        let v = Vector::zeros();
        let mut q = Vector::zeros();
        q[0] = f64::NAN;
        let r = evaluate(&mut Named, 0.0, &q, &v, true, &mut eval, &mut stats).unwrap_err();
        assert_eq!((r.mesh, r.cause), (Some(4), "force 4"));
        q[0] = 0.0;
        q[1] = f64::INFINITY;
        let r = evaluate(&mut Named, 0.0, &q, &v, true, &mut eval, &mut stats).unwrap_err();
        assert_eq!((r.mesh, r.cause), (Some(8), "derivative of 8"));
        // Every non-finite entry is passed on, not only the first.
        q[1] = 0.0;
        q[0] = f64::NAN;
        let r = evaluate(&mut Named, 0.0, &q, &v, false, &mut eval, &mut stats).unwrap_err();
        assert_eq!((r.mesh, r.cause), (Some(4), "force 4"));
        q[0] = 0.0;
        q[1] = f64::INFINITY;
        // Without the Jacobian the same state is finite, and a finite one passes.
        assert!(evaluate(&mut Named, 0.0, &q, &v, false, &mut eval, &mut stats).is_ok());
        assert!(evaluate(
            &mut Named,
            0.0,
            &Vector::zeros(),
            &v,
            true,
            &mut eval,
            &mut stats
        )
        .is_ok());
        assert_eq!(stats.evaluations, 5);
    }

    /// A nonlinear 11-coordinate system for the solver alone: hardening springs coupled to
    /// their neighbours, damping, a harmonic drive, a force that jumps when q₀ changes sign
    /// (the reverse pair's contact-count changes in the gearbox: left to the step control),
    /// a force on coordinate 2 that jumps at known times, reported to the jump correction
    /// (the input-driven pairs'), and a rejected region (a film shut), with coordinate 9
    /// held.
    #[derive(Debug, Clone)]
    struct Oscillators {
        mass: Vector,
        active: [bool; N],
        weights: Vector,
        accepted: Vec<(u64, u64, u64)>,
        /// ΔQ₂ of the jump found by the last `jump_times`, and the count of `jump_forces`.
        pending: f64,
        jump_evaluations: u64,
    }

    /// Period of the known-time square wave on coordinate 2 (jumps every half period).
    const SQUARE_PERIOD: f64 = 3.4e-4;

    fn square(t: f64) -> f64 {
        if (t / SQUARE_PERIOD).rem_euclid(1.0) < 0.5 {
            0.03
        } else {
            0.0
        }
    }

    impl Oscillators {
        fn new() -> Self {
            let mut active = [true; N];
            active[9] = false;
            Self {
                mass: Vector::from_fn(|i, _| 1e-3 * (1.0 + 0.7 * i as f64)),
                active,
                weights: Vector::from_fn(|i, _| 1.0 + 0.1 * i as f64),
                accepted: Vec::new(),
                pending: 0.0,
                jump_evaluations: 0,
            }
        }
    }

    impl System for Oscillators {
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
            if q[3] > 2e-4 {
                return Err(Rejection {
                    mesh: Some(3),
                    cause: "test: closed",
                });
            }
            out.force = Vector::zeros();
            if jacobian {
                out.d_force_dq = Matrix::zeros();
                out.d_force_dv = Matrix::zeros();
            }
            for i in 0..N {
                let k = 40.0 * (1.0 + i as f64);
                let k3 = 2e9;
                let c = 0.02;
                let left = if i > 0 { q[i - 1] } else { 0.0 };
                let jump = if i == 1 && q[0] > 0.0 { 0.05 } else { 0.0 };
                out.force[i] = -k * q[i] - k3 * q[i].powi(3) - c * v[i]
                    + 15.0 * (left - q[i])
                    + 0.02 * (900.0 * t + i as f64).sin()
                    + jump
                    + if i == 2 { square(t) } else { 0.0 };
                if jacobian {
                    out.d_force_dq[(i, i)] = -k - 3.0 * k3 * q[i] * q[i] - 15.0;
                    if i > 0 {
                        out.d_force_dq[(i, i - 1)] = 15.0;
                    }
                    out.d_force_dv[(i, i)] = -c;
                }
            }
            Ok(())
        }
        fn on_accept(&mut self, t: f64, _h: f64, q: &Vector, _v: &Vector, a: &Vector) {
            self.accepted
                .push((t.to_bits(), q[4].to_bits(), a[7].to_bits()));
        }
        fn jump_times(&mut self, t0: f64, t1: f64, jumps: &mut Jumps) -> bool {
            // The jumps of `square` at multiples of half its period (one at most per step).
            let half = 0.5 * SQUARE_PERIOD;
            let k = (t1 / half).floor();
            let tau = k * half;
            jumps.count = 0;
            if tau > t0 && tau <= t1 {
                jumps.after[0] = (t1 - tau) / (t1 - t0);
                jumps.count = 1;
                self.pending = if (k as i64) % 2 == 0 { 0.03 } else { -0.03 };
            }
            jumps.count > 0
        }
        fn jump_forces(&mut self, _q: &Vector, _v: &Vector, jumps: &mut Jumps) {
            jumps.force[0] = Vector::zeros();
            jumps.force[0][2] = self.pending;
            self.jump_evaluations += 1;
        }
    }

    /// One driven linear spring-damper on coordinate 0 (the others held) whose Jacobian is
    /// `jacobian_factor` times the true one. Modified Newton on it converges geometrically with
    /// the constant ratio r = 1 − S/S_used of the true and the used iteration matrices (r > 0
    /// for a factor above 1, r < 0 below), which is the case Aitken's extrapolation is exact
    /// for.
    struct LinearSpring {
        mass: Vector,
        active: [bool; N],
        weights: Vector,
        jacobian_factor: f64,
        /// (t, q₀, v₀, a₀) of every accepted step.
        accepted: Vec<(f64, f64, f64, f64)>,
    }

    const SPRING_MASS: f64 = 1e-3;
    const SPRING_STIFFNESS: f64 = 1e7;
    const SPRING_DAMPING: f64 = 10.0;

    fn spring_drive(t: f64) -> f64 {
        (2000.0 * t).sin()
    }

    impl System for LinearSpring {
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
            out.force = Vector::zeros();
            out.force[0] = -SPRING_STIFFNESS * q[0] - SPRING_DAMPING * v[0] + spring_drive(t);
            if jacobian {
                out.d_force_dq = Matrix::zeros();
                out.d_force_dv = Matrix::zeros();
                out.d_force_dq[(0, 0)] = -self.jacobian_factor * SPRING_STIFFNESS;
                out.d_force_dv[(0, 0)] = -self.jacobian_factor * SPRING_DAMPING;
            }
            Ok(())
        }
        fn on_accept(&mut self, t: f64, _h: f64, q: &Vector, v: &Vector, a: &Vector) {
            self.accepted.push((t, q[0], v[0], a[0]));
        }
    }

    /// The Newton stopping test of production mode adds the geometric tail of the corrections
    /// still to come (Aitken's Δ² extrapolation, signed by the last two corrections): on a
    /// linear system whose iteration matrix is 30 % too stiff (corrections shrinking by
    /// r ≈ +0.2) or 15 % too soft (alternating, r ≈ −0.15), a step that ends on the
    /// extrapolation is then the exact trapezoidal solution from the step before, in closed
    /// form a = (F(t+h) − k q̃ − c ṽ) / (M + β h² k + γ h c), to rounding. The exceptions are
    /// the steps that end after the first correction of a fresh matrix (the first step, the
    /// first after a refresh), which the stricter first-correction test bounds: at most 1 % of
    /// the tolerance. Without the tail no step is exact (each is off by up to the stopping
    /// test's 10 % of the tolerance; checked: the test then fails), with an unsigned ρ the
    /// alternating case fails, and so does the test without the first-correction test's step
    /// condition, h ≥ `FIRST_CORRECTION_STEP_RATIO` h_m (checked in session 32).
    #[test]
    fn newton_stops_on_the_extrapolated_solution_of_a_linear_system() {
        let set = oscillator_settings();
        for jacobian_factor in [1.3, 0.85] {
            let mut active = [false; N];
            active[0] = true;
            let mut sys = LinearSpring {
                mass: Vector::from_fn(|i, _| if i == 0 { SPRING_MASS } else { 1.0 }),
                active,
                weights: Vector::repeat(1.0),
                jacobian_factor,
                accepted: Vec::new(),
            };
            let mut st = initial_state(&mut sys, 0.0, Vector::zeros(), Vector::zeros()).unwrap();
            sys.accepted.push((st.t, st.q[0], st.v[0], st.a[0]));
            let mut stats = StepStats::default();
            let mut work = AdaptiveWorkspace::default();
            let mut memory = SolverMemory::default();
            for k in 0..20 {
                let t_end = (k + 1) as f64 * 1e-4;
                advance_adaptive_in(
                    &mut sys,
                    &mut st,
                    t_end,
                    &set,
                    &mut stats,
                    &mut work,
                    &mut memory,
                )
                .unwrap();
            }
            let (beta, gamma) = (TRAPEZOIDAL_BETA, GAMMA);
            // The Newton error of each accepted step as a displacement, in tolerances.
            let errors: Vec<f64> = sys
                .accepted
                .windows(2)
                .map(|pair| {
                    let ((t0, q0, v0, a0), (t1, _, _, a1)) = (pair[0], pair[1]);
                    let h = t1 - t0;
                    let q_tilde = q0 + h * v0 + h * h * (0.5 - beta) * a0;
                    let v_tilde = v0 + h * (1.0 - gamma) * a0;
                    let exact =
                        (spring_drive(t1) - SPRING_STIFFNESS * q_tilde - SPRING_DAMPING * v_tilde)
                            / (SPRING_MASS
                                + beta * h * h * SPRING_STIFFNESS
                                + gamma * h * SPRING_DAMPING);
                    beta * h * h * (a1 - exact).abs() / set.tolerance
                })
                .collect();
            let exact = errors.iter().filter(|&&e| e <= 1e-6).count();
            let worst = errors.iter().cloned().fold(0.0, f64::max);
            let evaluations = stats.evaluations as f64 / stats.accepted as f64;
            assert!(
                evaluations > 2.5,
                "factor {jacobian_factor}: {evaluations:.2} evaluations per step: the kept \
                 matrix should need several corrections"
            );
            assert!(
                exact as f64 >= 0.9 * errors.len() as f64,
                "factor {jacobian_factor}: only {exact} of {} steps on the exact trapezoidal \
                 solution (to 1e-6 of the tolerance)",
                errors.len()
            );
            assert!(
                worst <= 0.01,
                "factor {jacobian_factor}: a step {worst:.2e} tolerances off the exact trapezoidal \
                 solution"
            );
        }
    }

    /// Production settings for the `Oscillators` cases (tight, with the jump correction).
    fn oscillator_settings() -> AdaptiveSettings {
        AdaptiveSettings {
            tolerance: 1e-9,
            min_step: 1e-12,
            max_step: 5e-5,
            initial_step: 1e-6,
            max_newton: 8,
            jump_correction: true,
        }
    }

    /// The bits of a state (time, proposed step, q, v, a).
    fn state_bits(st: &NewmarkState) -> Vec<u64> {
        let mut b: Vec<u64> = vec![st.t.to_bits(), st.h_next.to_bits()];
        for x in st.q.iter().chain(st.v.iter()).chain(st.a.iter()) {
            b.push(x.to_bits());
        }
        b
    }

    /// A workspace kept across calls carries nothing from one call to the next: production
    /// mode with one workspace filled with NaN (and absurd counts) before every call gives
    /// the bits and counters of a fresh workspace per call (with rejected trials and jumps).
    #[test]
    fn a_kept_workspace_carries_nothing_between_calls() {
        let adaptive = oscillator_settings();
        let poisoned = || {
            let nan = f64::NAN;
            AdaptiveWorkspace {
                eval: Evaluation {
                    force: Vector::repeat(nan),
                    d_force_dq: Matrix::repeat(nan),
                    d_force_dv: Matrix::repeat(nan),
                },
                trial: Trial {
                    q: Vector::repeat(nan),
                    v: Vector::repeat(nan),
                    a: Vector::repeat(nan),
                    jumped: true,
                    jump: Vector::repeat(nan),
                },
                jumps: Jumps {
                    count: usize::MAX,
                    after: [nan; MAX_JUMPS],
                    force: [Vector::repeat(nan); MAX_JUMPS],
                },
            }
        };
        let run = |poison: bool| {
            let mut sys = Oscillators::new();
            let mut q0 = Vector::from_fn(|i, _| 1e-5 * (i as f64 - 4.0));
            q0[9] = 0.0;
            let mut st = initial_state(&mut sys, 0.0, q0, Vector::zeros()).unwrap();
            let mut stats = StepStats::default();
            let mut kept = poisoned();
            // The solver memory is state, not scratch: kept across the calls in both runs.
            let mut memory = SolverMemory::default();
            for k in 0..40 {
                let t_end = (k + 1) as f64 * 1e-4;
                let mut fresh = AdaptiveWorkspace::default();
                let work = if poison { &mut kept } else { &mut fresh };
                advance_adaptive_in(
                    &mut sys,
                    &mut st,
                    t_end,
                    &adaptive,
                    &mut stats,
                    work,
                    &mut memory,
                )
                .unwrap();
                // Refilled with NaN for the next call.
                kept = poisoned();
            }
            (st, stats, sys.jump_evaluations)
        };
        let (sa, ca, ja) = run(false);
        let (sb, cb, jb) = run(true);
        assert_eq!(state_bits(&sa), state_bits(&sb));
        assert_eq!(ca, cb);
        assert_eq!(ja, jb);
        assert!(
            ca.rejected > 0 && ja > 20,
            "rejections and jumps exercised: {ca:?}, {ja}"
        );
    }

    /// The solver memory kept between calls (iteration matrix, predictor slope), saved as words
    /// and restored, continues bit for bit; restoring the state without it does not (so the
    /// round trip is what carries it).
    #[test]
    fn the_solver_memory_round_trips_through_words() {
        let adaptive = oscillator_settings();
        let calls = |sys: &mut Oscillators,
                     st: &mut NewmarkState,
                     memory: &mut SolverMemory,
                     stats: &mut StepStats,
                     from: usize| {
            for k in from..from + 20 {
                let t_end = (k + 1) as f64 * 1e-4;
                let mut work = AdaptiveWorkspace::default();
                advance_adaptive_in(sys, st, t_end, &adaptive, stats, &mut work, memory).unwrap();
            }
        };
        let mut sys = Oscillators::new();
        let mut q0 = Vector::from_fn(|i, _| 1e-5 * (i as f64 - 4.0));
        q0[9] = 0.0;
        let mut st = initial_state(&mut sys, 0.0, q0, Vector::zeros()).unwrap();
        let mut memory = SolverMemory::default();
        let mut stats = StepStats::default();
        calls(&mut sys, &mut st, &mut memory, &mut stats, 0);
        assert!(memory.is_kept());
        let (saved_state, saved_sys) = (st, sys.pending);
        let (floats, ints) = memory.to_words();
        // Continued as it is.
        let mut continued = StepStats::default();
        calls(&mut sys, &mut st, &mut memory, &mut continued, 20);
        // Restored with the given memory and continued.
        let restore = |mut memory: SolverMemory| {
            let mut sys = Oscillators::new();
            sys.pending = saved_sys;
            let mut st = saved_state;
            let mut stats = StepStats::default();
            calls(&mut sys, &mut st, &mut memory, &mut stats, 20);
            (st, stats)
        };
        let (restored, restored_stats) = restore(SolverMemory::from_words(&floats, &ints).unwrap());
        assert_eq!(state_bits(&restored), state_bits(&st));
        assert_eq!(restored_stats, continued);
        let (_, without_stats) = restore(SolverMemory::default());
        assert_ne!(without_stats, continued, "the kept matrix changes the work");
        // An empty memory round trips as empty; malformed words are refused with the rule.
        let (f0, i0) = SolverMemory::default().to_words();
        assert!(!SolverMemory::from_words(&f0, &i0).unwrap().is_kept());
        let mut bad = ints;
        bad[0] = 2;
        let e = SolverMemory::from_words(&floats, &bad).unwrap_err();
        assert!(e.contains("flag = 2"), "{e}");
        let mut bad = ints;
        bad[2] = bad[1];
        let e = SolverMemory::from_words(&floats, &bad).unwrap_err();
        assert!(e.contains("permutation[1]"), "{e}");
        let mut bad = floats;
        bad[N + 3] = f64::NAN;
        let e = SolverMemory::from_words(&bad, &ints).unwrap_err();
        assert!(e.contains("(3, 1)") && e.contains("finite"), "{e}");
        let mut bad = floats;
        bad[N * 4 + 4] = 0.0;
        let e = SolverMemory::from_words(&bad, &ints).unwrap_err();
        assert!(e.contains("pivot (4, 4)"), "{e}");
        let mut bad = floats;
        bad[N * N + 2] = f64::INFINITY;
        let e = SolverMemory::from_words(&bad, &ints).unwrap_err();
        assert!(e.contains("slope [2]"), "{e}");
        let mut bad = floats;
        bad[N * N + N] = -1e-5;
        let e = SolverMemory::from_words(&bad, &ints).unwrap_err();
        assert!(e.contains("last step = -0.00001"), "{e}");
        let mut bad = floats;
        bad[N * N + N + 1] = f64::NAN;
        let e = SolverMemory::from_words(&bad, &ints).unwrap_err();
        assert!(e.contains("iteration matrix step = NaN"), "{e}");
        // The matrix's step is read back and used: restored as 1 s (longer than any step, so
        // that no first correction of the kept matrix may end a trial), the work differs.
        let mut long_matrix_step = floats;
        long_matrix_step[N * N + N + 1] = 1.0;
        let (_, with_long_matrix_step) =
            restore(SolverMemory::from_words(&long_matrix_step, &ints).unwrap());
        assert_ne!(
            with_long_matrix_step, continued,
            "the matrix's step changes the work"
        );
        // The slope is carried too: restored without it (matrix kept), the iterates differ.
        let mut no_slope = floats;
        no_slope[N * N..N * N + N + 1]
            .iter_mut()
            .for_each(|x| *x = 0.0);
        let (without_slope, _) = restore(SolverMemory::from_words(&no_slope, &ints).unwrap());
        assert_ne!(
            state_bits(&without_slope),
            state_bits(&st),
            "the slope changes the iterates"
        );
    }

    /// The AVX2 and AVX-512 copies of the substep loops (the widest the CPU has is selected
    /// at run time) give the bits of the portable copies: states, counters and every accepted
    /// step, in production mode (with rejected trials and jumps integrated by the jump
    /// correction) and thesis mode. A copy the CPU lacks is skipped, with a note.
    #[test]
    fn simd_solver_loops_give_the_portable_bits() {
        let adaptive = oscillator_settings();
        let thesis = thesis_oscillator_settings();
        for isa in [Isa::Avx2, Isa::Avx512] {
            if !crate::test_support::expect_isa(isa) {
                continue;
            }
            for production in [true, false] {
                let run = |isa: Isa| {
                    oscillator_run(false, |sys, st, t_end, stats, memory, work| {
                        if production {
                            advance_adaptive_with(
                                sys, st, t_end, &adaptive, stats, isa, work, memory,
                            )
                        } else {
                            thesis_steps_with(sys, st, t_end, &thesis, stats, isa)
                        }
                    })
                };
                let (a, b) = (run(isa), run(Isa::Portable));
                assert_same_runs(&a, &b, production);
                assert!(a.0.q[9] == 0.0 && a.0.a[9] == 0.0, "held coordinate moved");
            }
        }
    }

    /// The copies of the step loops for a model whose coordinates are all active
    /// (`Model::is_active::<true>`) give the bits of the general copies on such a model, in
    /// both modes: they only drop selects that always pick the active value.
    #[test]
    fn all_active_copies_give_the_general_bits() {
        let adaptive = oscillator_settings();
        let thesis = thesis_oscillator_settings();
        for production in [true, false] {
            let run = |all: bool| {
                oscillator_run(true, |sys, st, t_end, stats, memory, work| {
                    let model = Model::of(sys);
                    assert!(all_active(&model));
                    match (production, all) {
                        (true, true) => adaptive_steps_for::<_, true>(
                            sys, &model, st, t_end, &adaptive, stats, memory, work,
                        ),
                        (true, false) => adaptive_steps_for::<_, false>(
                            sys, &model, st, t_end, &adaptive, stats, memory, work,
                        ),
                        (false, true) => {
                            thesis_steps_for::<_, true>(sys, &model, st, t_end, &thesis, stats)
                        }
                        (false, false) => {
                            thesis_steps_for::<_, false>(sys, &model, st, t_end, &thesis, stats)
                        }
                    }
                })
            };
            let (a, b) = (run(true), run(false));
            assert_same_runs(&a, &b, production);
            assert!(a.0.q[9] != 0.0, "coordinate 9 is integrated here");
        }
    }

    /// Thesis-mode settings for the oscillator runs.
    fn thesis_oscillator_settings() -> ThesisSettings {
        ThesisSettings {
            step: 1e-6,
            xi: 1e-12,
            max_iterations: 20,
        }
    }

    /// What an oscillator run ends with: state, counters, the accepted steps, the count of
    /// jump-force calls.
    type OscillatorRun = (NewmarkState, StepStats, Vec<(u64, u64, u64)>, u64);

    /// 40 communication steps of 1e-4 s of the test oscillators (coordinate 9 held unless
    /// `all_active`), each advanced by `advance`.
    fn oscillator_run(
        all_active: bool,
        mut advance: impl FnMut(
            &mut Oscillators,
            &mut NewmarkState,
            f64,
            &mut StepStats,
            &mut SolverMemory,
            &mut AdaptiveWorkspace,
        ) -> Result<(), SolverError>,
    ) -> OscillatorRun {
        let mut sys = Oscillators::new();
        let mut q0 = Vector::from_fn(|i, _| 1e-5 * (i as f64 - 4.0));
        if all_active {
            sys.active = [true; N];
        } else {
            q0[9] = 0.0;
        }
        let mut st = initial_state(&mut sys, 0.0, q0, Vector::zeros()).unwrap();
        let mut stats = StepStats::default();
        let mut memory = SolverMemory::default();
        let mut work = AdaptiveWorkspace::default();
        for k in 0..40 {
            let t_end = (k + 1) as f64 * 1e-4;
            advance(&mut sys, &mut st, t_end, &mut stats, &mut memory, &mut work).unwrap();
        }
        (st, stats, sys.accepted, sys.jump_evaluations)
    }

    /// Two oscillator runs agree bit for bit; a production run exercises rejected trials and
    /// the jump correction.
    fn assert_same_runs(a: &OscillatorRun, b: &OscillatorRun, production: bool) {
        assert_eq!(
            state_bits(&a.0),
            state_bits(&b.0),
            "production = {production}"
        );
        assert_eq!(a.1, b.1, "production = {production}");
        assert_eq!(a.2, b.2, "production = {production}");
        assert_eq!(a.3, b.3, "production = {production}");
        if production {
            assert!(
                a.1.rejected > 0,
                "the case exercises rejected trials: {:?}",
                a.1
            );
            // 4 ms over jumps every 0.17 ms: the correction's path is taken.
            assert!(a.3 > 20, "the case exercises the jump correction: {}", a.3);
        }
    }

    /// `next_step`'s shortcut (no cube root when the step is sure to reach the cap) gives the
    /// full computation's bits: errors swept across the threshold e = tol (0.9 max_step / h)³,
    /// densely within 1e-9 relative of it, steps from a third of the cap to the 1 % landing
    /// stretch beyond it, after a rejection and not, landing and not.
    #[test]
    fn next_step_shortcut_gives_the_full_computation() {
        let set = oscillator_settings();
        let full = |h: f64, h_wanted: f64, error: f64, rejected: bool| {
            let mut ratio = error_ratio(set.tolerance, error);
            if rejected {
                ratio = ratio.min(1.0);
            }
            let h_new = (h * ratio).max(if h < h_wanted { h_wanted } else { 0.0 });
            h_new.clamp(set.min_step, set.max_step)
        };
        let mut shortcuts = 0;
        for k in 0..=200 {
            let h = set.max_step * (0.33 + 0.68 * k as f64 / 200.0);
            for rejected in [false, true] {
                for h_wanted in [h, set.max_step] {
                    let ratio = (set.max_step / h).min(if rejected { 1.0 } else { 2.0 });
                    let threshold = set.tolerance * (STEP_SAFETY / ratio).powi(3);
                    let mut errors = vec![0.0, set.tolerance, 1e-6 * set.tolerance];
                    for j in -50..=50 {
                        errors.push(threshold * (1.0 + j as f64 * 2e-11));
                        errors.push(threshold * (1.0 + j as f64 * 0.02));
                    }
                    for error in errors.into_iter().filter(|e| *e <= set.tolerance) {
                        let got = next_step(h, h_wanted, error, rejected, &set);
                        let want = full(h, h_wanted, error, rejected);
                        assert_eq!(
                            got.to_bits(),
                            want.to_bits(),
                            "h = {h:e}, error = {error:e}, rejected = {rejected}: {got:e} != {want:e}"
                        );
                        shortcuts += usize::from(got == set.max_step);
                    }
                }
            }
        }
        assert!(shortcuts > 1000, "the sweep reaches the cap: {shortcuts}");
    }

    /// The columns of a matrix given by rows.
    fn columns_of(rows: &[[f64; N]; N]) -> [[f64; N]; N] {
        std::array::from_fn(|j| std::array::from_fn(|i| rows[i][j]))
    }

    /// S x for a row-major matrix.
    fn multiply(s: &[[f64; N]; N], x: &Vector) -> Vector {
        let mut y = Vector::zeros();
        for (i, row) in s.iter().enumerate() {
            y[i] = row.iter().zip(x.iter()).map(|(a, b)| a * b).sum();
        }
        y
    }

    /// The gearbox's pattern (a wheel block coupled to a dense shaft block) with a diagonal
    /// far from dominant, and a matrix that needs row exchanges (zero leading diagonal):
    /// the solution reproduces the right-hand side to round-off.
    #[test]
    fn dense_lu_solves_to_round_off() {
        let mut arrow = [[0.0; N]; N];
        for (i, row) in arrow.iter_mut().enumerate() {
            row[i] = 1e-3 * (1.0 + i as f64);
        }
        for (i, row) in arrow.iter_mut().enumerate() {
            for (k, x) in row.iter_mut().enumerate() {
                if i < 7 && k >= 7 {
                    *x = 0.3 * (i + k) as f64 - 2.0;
                } else if i >= 7 && k < 7 {
                    *x = 0.1 * (k as f64 - i as f64);
                }
            }
        }
        arrow[0][6] = 0.5;
        arrow[6][0] = -0.25;
        let mut permuted = [[0.0; N]; N];
        for (i, row) in permuted.iter_mut().enumerate() {
            row[(i + 1) % N] = 1.0 + i as f64;
            row[(i + 3) % N] = 0.5;
        }
        // Graded as the iteration matrix is (wheel inertias ~1e-3 kg m², shaft masses of a few
        // kg, film and bearing stiffness times β h²): condition number 6e4, above the
        // idle case's worst, 2e4 (h = 5e-5 s, sampled over 0.3 s).
        let mut graded = arrow;
        for (i, row) in graded.iter_mut().enumerate() {
            row[i] = if i < 7 {
                1e-4 * (1.0 + i as f64)
            } else {
                5.0 + i as f64
            };
        }
        for s in [arrow, permuted, graded] {
            let x_true = Vector::from_fn(|i, _| (i as f64 + 1.0).sin());
            let b = multiply(&s, &x_true);
            let lu = DenseLu::factor(columns_of(&s)).expect("regular");
            // By S⁻¹ (the Newton iteration's solve) and by the substitutions it is formed by.
            let (mut by_inverse, mut by_substitution) = (b, b);
            lu.solve(&mut by_inverse);
            lu.solve_by_substitution(&mut by_substitution);
            for i in 0..N {
                for x in [by_inverse[i], by_substitution[i]] {
                    assert!(
                        (x - x_true[i]).abs() < 1e-9,
                        "x[{i}] = {x} vs {}",
                        x_true[i]
                    );
                }
                assert!(
                    (by_inverse[i] - by_substitution[i]).abs() < 1e-11,
                    "x[{i}]: {} by S⁻¹, {} by substitution",
                    by_inverse[i],
                    by_substitution[i]
                );
            }
        }
    }

    /// A matrix with a zero column is reported singular.
    #[test]
    fn dense_lu_reports_a_singular_matrix() {
        let mut s = [[0.0; N]; N];
        for (i, row) in s.iter_mut().enumerate() {
            row[i] = 1.0;
        }
        s[4][4] = 0.0;
        assert!(DenseLu::factor(columns_of(&s)).is_none());
    }

    /// The vectorisable finiteness check finds a NaN or an infinity anywhere.
    #[test]
    fn all_finite_finds_non_finite_values() {
        let mut v = [1.0; 121];
        assert!(all_finite(&v));
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            v[77] = bad;
            assert!(!all_finite(&v));
            v[77] = 1.0;
        }
    }
}
