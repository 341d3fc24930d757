//! Newmark substepping for M q̈ = Q(t, q, q̇) with a constant diagonal mass matrix
//! (section 3.7 of the thesis, and a production variant).
//!
//! The physics implements [`System`]; the integrators in [`newmark`] advance a
//! [`NewmarkState`] to an exact end time. Everything is fixed-size (nalgebra `SVector` /
//! `SMatrix` of dimension [`N`]) so no step allocates.

use nalgebra::{SMatrix, SVector};

pub mod newmark;

/// Number of generalized coordinates (7 wheel angles, x1, y1, x2, y2).
pub const N: usize = 11;
/// A vector of generalized coordinates (or forces).
pub type Vector = SVector<f64, N>;
/// An N × N matrix (Jacobians, iteration matrix).
pub type Matrix = SMatrix<f64, N, N>;

/// What one evaluation of the equations of motion returns.
#[derive(Debug, Clone, Copy)]
pub struct Evaluation {
    /// Generalized forces Q(t, q, q̇) [N·m for wheels, N for shafts].
    pub force: Vector,
    /// ∂Q/∂q (filled only when the Jacobian was requested).
    pub d_force_dq: Matrix,
    /// ∂Q/∂q̇ (filled only when the Jacobian was requested).
    pub d_force_dv: Matrix,
}

impl Default for Evaluation {
    fn default() -> Self {
        Self {
            force: Vector::zeros(),
            d_force_dq: Matrix::zeros(),
            d_force_dv: Matrix::zeros(),
        }
    }
}

/// Why a trial state was refused by the physics (the integrator shortens the step).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Rejection {
    /// Mesh index (thesis order, 0..7) when a mesh is the cause.
    pub mesh: Option<usize>,
    /// Short cause, e.g. "drive film closed to zero".
    pub cause: &'static str,
}

/// Most force jumps one trial step of production mode corrects (one per flank).
pub const MAX_JUMPS: usize = 14;

/// Jumps of Q in time inside a trial step (t_n, t_{n+1}] whose times are known without the
/// state (see [`System::jump_times`]): production mode integrates them exactly instead of
/// resolving them with substeps (see `newmark::advance_adaptive`).
#[derive(Debug, Clone, Copy)]
pub struct Jumps {
    /// Number of jumps (entries beyond it are unused).
    pub count: usize,
    /// θ_k = (t_{n+1} − τ_k)/h ∈ [0, 1]: the part of the step after jump k.
    pub after: [f64; MAX_JUMPS],
    /// ΔQ_k = Q⁺ − Q⁻, both at (t_{n+1}, q, q̇): the generalized force the jump adds (Q⁻ is
    /// the force law before the jump carried on to t_{n+1}).
    pub force: [Vector; MAX_JUMPS],
}

impl Default for Jumps {
    fn default() -> Self {
        Self {
            count: 0,
            after: [0.0; MAX_JUMPS],
            force: [Vector::zeros(); MAX_JUMPS],
        }
    }
}

/// A second-order system M q̈ = Q(t, q, q̇).
pub trait System {
    /// The diagonal of M (all entries > 0, also for held coordinates).
    fn mass(&self) -> &Vector;
    /// `true` for coordinates that are integrated; held ones keep q, q̇ and q̈ = 0.
    fn active(&self) -> &[bool; N];
    /// Weights w_i that turn a coordinate difference into the tolerance metric (metres of
    /// normal-plane gap for wheels, metres for shafts): error_i = w_i |Δq_i|.
    fn error_weights(&self) -> &Vector;
    /// Evaluate Q (and, if `jacobian`, ∂Q/∂q and ∂Q/∂q̇) at (t, q, q̇). Returns a
    /// [`Rejection`] when the state is not admissible (a film at or below zero).
    ///
    /// Contract: on success `out.force` is overwritten entirely, and with `jacobian` both
    /// Jacobians are too (the integrator reuses `out` across calls without clearing it; see
    /// `newmark::AdaptiveWorkspace`).
    fn evaluate(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection>;
    /// Called once per accepted substep with the accepted state (for diagnostics such as the
    /// minimum film, impacts, energy bookkeeping). `h` is the substep just taken.
    fn on_accept(&mut self, t: f64, h: f64, q: &Vector, v: &Vector, a: &Vector);
    /// The jumps of Q in t inside (t0, t1] whose times follow from t alone (a tooth entering
    /// or leaving contact under a prescribed pinion motion): write their count and fractions
    /// θ_k to `jumps` and return `true`, or return `false` to have the trial step integrated
    /// as a smooth one (the default: no jumps known).
    fn jump_times(&mut self, _t0: f64, _t1: f64, _jumps: &mut Jumps) -> bool {
        false
    }
    /// Called right after a successful [`System::evaluate`] at (t1, q, q̇) of a trial step for
    /// which [`System::jump_times`] returned `true`: write ΔQ_k of each of its jumps at that
    /// state to `jumps.force`.
    fn jump_forces(&mut self, _q: &Vector, _v: &Vector, _jumps: &mut Jumps) {}
    /// Check a converged trial step from (t0, q0) to (t1, q1) before its error test
    /// (production mode): a [`Rejection`] shortens the step as a refused evaluation does. The
    /// end state itself was not evaluated (Newton's last correction is applied after the last
    /// evaluation), so this is where the physics refuses an end state it would not admit, or a
    /// step it cannot resolve. Default: every step is admitted.
    fn check_step(
        &mut self,
        _t0: f64,
        _q0: &Vector,
        _t1: f64,
        _q1: &Vector,
    ) -> Result<(), Rejection> {
        Ok(())
    }
    /// The rejection of an evaluation some of whose generalised forces (`non_finite[i]`: Q_i,
    /// or with `derivative` a derivative of Q_i) came out NaN or infinite: which coordinates
    /// they are, and the mesh where one can be named. Default: no names.
    fn non_finite(&self, non_finite: &[bool; N], derivative: bool) -> Rejection {
        let _ = non_finite;
        Rejection {
            mesh: None,
            cause: if derivative {
                "a derivative of a generalised force is NaN or infinite"
            } else {
                "a generalised force is NaN or infinite"
            },
        }
    }
}

/// The integrator's state: time, displacement, velocity, acceleration, and the step the
/// adaptive controller proposes next.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NewmarkState {
    pub t: f64,
    pub q: Vector,
    pub v: Vector,
    pub a: Vector,
    /// Production mode: proposed next substep \[s\] (0 = not yet chosen).
    pub h_next: f64,
}

/// Counters of one `advance` call (diagnostics, benchmarks).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct StepStats {
    /// Accepted substeps.
    pub accepted: u64,
    /// Rejected trial steps (error too large, film closed, Newton failed).
    pub rejected: u64,
    /// Force evaluations.
    pub evaluations: u64,
    /// LU factorisations.
    pub factorizations: u64,
}

impl std::ops::AddAssign for StepStats {
    /// Sum the counters of several `advance` calls.
    fn add_assign(&mut self, other: Self) {
        self.accepted += other.accepted;
        self.rejected += other.rejected;
        self.evaluations += other.evaluations;
        self.factorizations += other.factorizations;
    }
}
