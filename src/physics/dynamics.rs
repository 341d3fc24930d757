//! Equations of motion of the loose wheels and output shafts, thesis sections 3.2, 4.2 and 4.3
//! (eq. 3.1–3.3, 4.1–4.15, with the bearing reactions 4.16–4.21), as one code path for the
//! three variants: one pair (SDOF), seven torsional DOF (shafts held), eleven DOF.
//!
//! Generalized coordinates q = (φ1 … φ7, x1, y1, x2, y2); M q̈ = Q(t, q, q̇) with
//! M = diag(I1 … I7, M1, M1, M2, M2).
//!
//! ## Films
//! For pair i the transverse pitch-circle displacement of eq. 4.12 is
//! s_i = r_w φ_w + δh − r_p φ_p − s0_i, with δh from eq. 4.13–4.15 (y1 for pairs 1–4, y2 for
//! 5–6, (x2 sin ε2 − y2 cos ε2) − (x1 sin ε1 + y1 cos ε1) for reverse, whose pinion is the 1st
//! wheel). s0_i is fixed at initialisation (initial film). Then:
//! - two-flank model (default): h_drive = b/2 + m s, h_coast = b/2 − m s (h_drive + h_coast = b,
//!   the normal backlash), each film pushing its flanks apart; the squeeze velocity of each
//!   film is its true time derivative (thesis errata 2, 3);
//! - thesis single film (eq. 3.23–3.24): h = b − m |s|, squeeze −m |ṡ| (or the true
//!   derivative), the film always pushing the wheel forward.
//!
//! m is the gap mapping: cos α_wt cos β_b (errata 1, default) or 1/(cos α_n cos β) as
//! printed. s is taken at the operating pitch circles (r = r_b / cos α_wt, see
//! `physics::mesh`), so the normal approach r_b Δφ cos β_b of the involute flanks is
//! s cos α_wt cos β_b; the printed cos α_n cos β (= cos α_t cos β_b) is the same number only
//! at the standard centre distance (x_p + x_w = 0). The transverse film force is
//! W_t = (W_drive − W_coast) cos α_wt cos β_b (eq. 3.26 at the operating pitch circles); its
//! generalized force is W_t ∂s/∂q, which reproduces eq. 3.1, 4.1, 4.2 and the transverse terms
//! of 4.7, 4.9–4.11. The radial component is −(W_drive + W_coast) sin α_wt cos β_b (eq. 4.8
//! with both flanks, errata 4; printed sin α_n = sin α_t cos β_b), along x1 (pairs 1–4), x2
//! (5–6), and for reverse along the reverse pair's centre line as in eq. 4.7, 4.9–4.11.
//!
//! ## Bearings
//! Eq. 4.3–4.6 write M ẍ = F − Λ_a − Λ_b with Λ of eq. 4.21 already carrying −sign(d): taken
//! literally the two minus signs make the bearings push the shaft away. The bearing force used
//! here is the restoring one (opposite to the displacement), which is what the thesis means.

use super::bearing::{forces4, Bearing};
use super::drag::petrov_coefficient;
use super::film::{film_force, FilmForce, FlankForce, FlankSums};
use super::lanes::{self, LaneConstants, LaneFilms, LaneSums, LaneTeeth, LANES};
use super::mesh::{ContactSet, PairGeometry, TransmissionGeometry};
use crate::isa::Isa;
use crate::simulation::{FilmOptions, FlankModel, GapMapping, SqueezeForm, Variant, PAIRS};
use crate::solver::{Evaluation, Matrix, Rejection, Vector, N};
use crate::transmission::{PetrovForm, TransmissionDef, REVERSE};

mod jumps;

/// Index of the first shaft coordinate (x1) in q.
pub const SHAFT0: usize = 7;

/// Films thinner than this \[m\] are refused as collapsed (the integrator shortens its step).
pub const FILM_FLOOR: f64 = 1e-10;

/// The literal of [`FILM_STEP_RATIO`], so that the rejection messages of
/// [`Dynamics::check_step`] (`&'static str`, built with `concat!`) quote the same number.
macro_rules! film_step_ratio {
    () => {
        1.5
    };
}

/// A production-mode step may thin a film by at most this factor ([`Dynamics::check_step`]).
/// This is a resolution rule of the integrator, not a thesis equation. The film force goes as
/// h^(−3/2) (eq. 3.25), so a step that divides a film by 1.5 already changes its force by 1.8.
/// - At 39.4 °C no step comes near the limit.
/// - In hot oil (95–105 °C), steps that thinned a film from nanometres to the floor at
///   centimetres per second were accepted with the absolute 1 nm tolerance. The runs then
///   ended with the film driven shut.
/// - Failures in 120 one-second runs: 7 with the floor check alone, 5 with a limit of 4, 1
///   with 2, none with 1.5 (docs/performance.md, "Session 9").
pub const FILM_STEP_RATIO: f64 = film_step_ratio!();

/// Harmonics of f_roll searched for a pair's film ripple ([`PairModel::ripple_harmonic`]):
/// n = 1 … 8, enough for a total contact ratio ε_α + ε_β up to about 7.
pub const RIPPLE_HARMONICS: usize = 8;
/// Mesh positions per φ_mp sampled for [`PairModel::ripple_harmonic`] (for the reference
/// transaxle the strongest harmonic of every pair is the same at 256, 512, 1 024, 4 096 and
/// 16 384 positions; the 512 add about 0.4 ms to building the model).
pub const RIPPLE_SAMPLES: usize = 512;

/// The harmonic n (1-based) of the largest of `amplitudes` (the first on a tie; 1 for none).
fn strongest_harmonic(amplitudes: &[f64]) -> f64 {
    let mut best = (1usize, f64::NEG_INFINITY);
    for (n, &a) in amplitudes.iter().enumerate() {
        if a > best.1 {
            best = (n + 1, a);
        }
    }
    best.0 as f64
}

/// Where a pair's pinion motion comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PinionSource {
    /// The input shaft (prescribed kinematics).
    Input,
    /// The 1st wheel (coordinate 0): the reverse pinion is one body with it (section 4.2).
    FirstWheel,
}

/// Constants of one pair, derived once at initialisation.
#[derive(Debug, Clone, PartialEq)]
pub struct PairModel {
    pub geometry: PairGeometry,
    pub pinion: PinionSource,
    /// Normal backlash b \[m\].
    pub backlash: f64,
    /// Wheel inertia [kg·m²].
    pub inertia: f64,
    /// Petrov coefficient per unit viscosity [N·m·s/(rad·Pa·s)]: T_drag = −k η0 φ̇_w.
    pub drag_per_viscosity: f64,
    /// ∂s/∂(x1, y1, x2, y2) (eq. 4.13–4.15).
    pub ds_dshaft: [f64; 4],
    /// Direction of the radial force on (x1, y1, x2, y2) (eq. 4.7–4.11).
    pub radial_dir: [f64; 4],
    /// Gap mapping m (normal gap per unit of s).
    pub gap_map: f64,
    /// Offset s0 fixed at initialisation \[m\].
    pub s0: f64,
    /// Whether this pair takes part (SDOF: only one does).
    pub active: bool,
    /// The harmonic n of f_roll = f_mesh / ε_α that the speed-scaled substep cap resolves for
    /// this pair: the strongest of [`PairGeometry::rolling_forcing_harmonics`]
    /// (n ≤ [`RIPPLE_HARMONICS`]), found once here. The reference transaxle's are 3, 3, 2, 3,
    /// 3, 3, 2 (thesis order). The film does not always peak there: the forcing names the
    /// candidates and the film's response, which changes with speed, picks among them (the
    /// 4th–6th pairs of the reference do peak at their n; README "Above idle").
    pub ripple_harmonic: f64,
}

/// Pinion (input shaft) kinematics over one interval: φ(τ) = φ0 + ω0 τ + ½ α0 τ² + ⅙ j τ³.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct PinionMotion {
    pub t0: f64,
    pub angle: f64,
    pub speed: f64,
    pub acceleration: f64,
    pub jerk: f64,
}

impl PinionMotion {
    /// (angle, speed, acceleration) at time t.
    #[inline]
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let tau = t - self.t0;
        let j = self.jerk;
        (
            self.angle + tau * (self.speed + tau * (0.5 * self.acceleration + tau * j / 6.0)),
            self.speed + tau * (self.acceleration + 0.5 * j * tau),
            self.acceleration + j * tau,
        )
    }
}

/// Per-mesh quantities of the last evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct MeshState {
    pub drive_film: f64,
    pub coast_film: f64,
    pub drive_film_rate: f64,
    pub coast_film_rate: f64,
    pub drive: FlankForce,
    pub coast: FlankForce,
    /// Net normal force W_drive − W_coast [N].
    pub net_force: f64,
    /// Flank friction, both flanks, normal plane magnitude [N] (eq. 3.40).
    pub friction_force: f64,
    /// Generalized film force on the wheel, W_t r_w [N·m].
    pub film_torque: f64,
    /// Friction torque on the wheel [N·m] (≤ 0 for a forward-turning wheel).
    pub friction_torque: f64,
    /// Petrov drag torque on the wheel [N·m].
    pub drag_torque: f64,
    /// Pinion speed [rad/s] (the input shaft's, or the 1st wheel's for the reverse pair).
    pub pinion_speed: f64,
}

/// Everything the evaluation records besides Q (read by the simulation after a step).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Diagnostics {
    pub mesh: [MeshState; PAIRS],
    /// [a_x, a_y, b_x, b_y, c_x, c_y, d_x, d_y] [N].
    pub bearing_force: [f64; 8],
    /// Reaction torque of the meshes on the input shaft [N·m].
    pub input_reaction_torque: f64,
    /// Generalized forces split by origin (for energy bookkeeping): films, drag, friction,
    /// bearings. Filled only by [`Dynamics::evaluate_with_force_split`] (the energy ledger's
    /// evaluations); the other evaluations leave them as they were.
    pub q_film: [f64; N],
    pub q_drag: [f64; N],
    pub q_friction: [f64; N],
    pub q_bearing: [f64; N],
}

/// The assembled model: constants plus the current viscosity and pinion motion.
#[derive(Debug, Clone, PartialEq)]
pub struct Dynamics {
    pub pairs: [PairModel; PAIRS],
    pub bearings: [Bearing; 4],
    pub epsilon: [f64; 2],
    pub variant: Variant,
    pub film: FilmOptions,
    pub viscosity: f64,
    pub pinion: PinionMotion,
    mass: Vector,
    active: [bool; N],
    weights: Vector,
    /// Quantities of the last evaluation that returned `Ok` (an evaluation that returns a
    /// [`Rejection`] does so before it writes any of them).
    pub diagnostics: Diagnostics,
    /// The contact sets of the last evaluation of each pair (see [`ContactMemo`]).
    contact_memo: ContactMemo,
    /// The film-force jumps of the current trial step (see [`Dynamics::jump_times`]).
    jump_plan: jumps::JumpPlan,
    /// The films of the last end state [`Dynamics::check_step`] checked: the start of the next
    /// step when that trial is accepted.
    step_films: StepFilms,
    /// The copy of the evaluation that runs, [`Isa::best`] copied here: reading it through its
    /// `OnceLock` at every evaluation cost 43 instructions per production substep, asking the
    /// CPU about 60.
    isa: Isa,
}

/// Drive and coast films of every pair at one state (t, q): a cache of
/// [`Dynamics::check_step`], not state (it takes no part in equality).
#[derive(Debug, Clone, Default)]
struct StepFilms {
    t: f64,
    q: Vector,
    valid: bool,
    films: [(f64, f64); PAIRS],
}

impl PartialEq for StepFilms {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// The teeth in contact of every flank at the mesh angles of their pairs' last evaluation
/// (eq. 3.6–3.17), in lanes (see [`super::lanes`]), reused for a pair when the next
/// evaluation has the same mesh angle: within a substep every Newton iterate is evaluated at
/// the same time, and the pinions of all pairs but reverse follow the prescribed input
/// shaft, so their contacts repeat. A cache, not state: it takes no part in equality and a
/// hit gives bit for bit what recomputing would.
#[derive(Debug, Clone, Copy, Default)]
struct ContactMemo {
    /// Per pair: whether its lanes hold anything, and the key (mesh angle bits, flank model).
    valid: [bool; PAIRS],
    angle_bits: [u64; PAIRS],
    two_flank: [bool; PAIRS],
    /// Per pair, the geometry derivation the lane constants come from (0: none yet).
    derivation: [u64; PAIRS],
    constants: LaneConstants,
    teeth: LaneTeeth,
    /// The sums of the current evaluation (scratch, written by `Dynamics::flank_sums`).
    sums: LaneSums,
    /// The film forces and friction of the current evaluation (scratch).
    films: LaneFilms,
}

impl PartialEq for ContactMemo {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// The generalized forces of one evaluation split by origin, and the input reaction torque
/// (see [`Diagnostics`]).
#[derive(Default)]
struct ForceSplit {
    q_film: [f64; N],
    q_drag: [f64; N],
    q_friction: [f64; N],
    q_bearing: [f64; N],
    input_reaction_torque: f64,
}

/// The phases of eq. 3.6 of a pair's drive flank and of its coast flank (the mirrored mesh
/// position −φ_p); single-film model: the coast lane is not used (0).
#[inline(always)]
fn flank_phases(g: &PairGeometry, angle: f64, two_flank: bool) -> (f64, f64) {
    if two_flank {
        g.mirrored_mesh_phases(angle)
    } else {
        (g.mesh_phase(angle), 0.0)
    }
}

/// Thesis order index of the coordinate that drives `pair`'s pinion, if it is a coordinate.
#[inline]
fn pinion_coordinate(p: &PairModel) -> Option<usize> {
    match p.pinion {
        PinionSource::Input => None,
        PinionSource::FirstWheel => Some(0),
    }
}

impl Dynamics {
    /// Assemble from a definition, its derived geometry and the per-pair overrides \[m\].
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        def: &TransmissionDef,
        geometry: &TransmissionGeometry,
        bearings: [Bearing; 4],
        variant: Variant,
        film: FilmOptions,
        backlash: [f64; PAIRS],
        bore_clearance: [f64; PAIRS],
    ) -> Self {
        let [e1, e2] = geometry.epsilon;
        let petrov: PetrovForm = def.drag.petrov;
        let pairs: [PairModel; PAIRS] = std::array::from_fn(|i| {
            let g = geometry.pairs[i].clone();
            let d = &def.pairs[i];
            let (ds_dshaft, radial_dir) = if i == REVERSE {
                // eq. 4.15 and 4.7, 4.9, 4.10, 4.11
                (
                    [-e1.sin(), -e1.cos(), e2.sin(), -e2.cos()],
                    [e1.cos(), -e1.sin(), e2.cos(), e2.sin()],
                )
            } else if i < 4 {
                ([0.0, 1.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]) // eq. 4.13, 4.7
            } else {
                ([0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 1.0, 0.0]) // eq. 4.14, 4.10
            };
            let pinion = match variant {
                Variant::SinglePair(_) => PinionSource::Input,
                _ if i == REVERSE => PinionSource::FirstWheel,
                _ => PinionSource::Input,
            };
            let active = match variant {
                Variant::SinglePair(k) => k == i,
                _ => true,
            };
            let gap_map = match film.gap_mapping {
                GapMapping::Multiply => g.gap_factor,
                GapMapping::PrintedDivide => 1.0 / g.printed_gap_factor,
            };
            PairModel {
                pinion,
                backlash: backlash[i],
                inertia: d.wheel_inertia,
                drag_per_viscosity: petrov_coefficient(
                    petrov,
                    1.0,
                    d.bore_radius_mm * 1e-3,
                    d.bore_length_mm * 1e-3,
                    bore_clearance[i],
                ),
                ds_dshaft,
                radial_dir,
                gap_map,
                s0: 0.0,
                active,
                ripple_harmonic: strongest_harmonic(
                    &g.rolling_forcing_harmonics::<RIPPLE_HARMONICS>(RIPPLE_SAMPLES),
                ),
                geometry: g,
            }
        });
        let m1 = def.shafts[0].mass;
        let m2 = def.shafts[1].mass;
        let mut mass = Vector::zeros();
        let mut weights = Vector::zeros();
        let mut active = [false; N];
        for (i, p) in pairs.iter().enumerate() {
            mass[i] = p.inertia;
            // Error metric for a wheel: normal-plane gap per radian.
            weights[i] = p.geometry.wheel_pitch_radius * p.gap_map;
            active[i] = p.active;
        }
        for k in 0..4 {
            mass[SHAFT0 + k] = if k < 2 { m1 } else { m2 };
            weights[SHAFT0 + k] = 1.0;
            active[SHAFT0 + k] = variant == Variant::Full;
        }
        Self {
            pairs,
            bearings,
            epsilon: geometry.epsilon,
            variant,
            film,
            viscosity: 0.0,
            pinion: PinionMotion::default(),
            mass,
            active,
            weights,
            diagnostics: Diagnostics::default(),
            contact_memo: ContactMemo::default(),
            jump_plan: jumps::JumpPlan::default(),
            step_films: StepFilms::default(),
            isa: Isa::best(),
        }
    }

    /// The physics' check of a converged production-mode step from (t0, q0) to (t1, q1),
    /// whose end state was not evaluated (Newton's last correction comes after the last
    /// evaluation): every film of an active pair at the end must be above [`FILM_FLOOR`] and
    /// at least 1/[`FILM_STEP_RATIO`] of its value at the start. The films are linear in q
    /// (eq. 4.12–4.15 with the gap mapping), so this costs no evaluation; the start's films
    /// are those of the last end state checked when that trial was accepted.
    pub fn check_step(
        &mut self,
        t0: f64,
        q0: &Vector,
        t1: f64,
        q1: &Vector,
    ) -> Result<(), Rejection> {
        let cache = &self.step_films;
        let start = if cache.valid && cache.t == t0 && cache.q == *q0 {
            cache.films
        } else {
            self.films_at(t0, q0)
        };
        let end = self.films_at(t1, q1);
        self.step_films = StepFilms {
            t: t1,
            q: *q1,
            valid: true,
            films: end,
        };
        for i in 0..PAIRS {
            if !self.pairs[i].active {
                continue;
            }
            let ((drive0, coast0), (drive1, coast1)) = (start[i], end[i]);
            let drive = drive1 <= FILM_FLOOR || drive1 * FILM_STEP_RATIO < drive0;
            let coast = coast1 <= FILM_FLOOR || coast1 * FILM_STEP_RATIO < coast0;
            if drive || coast {
                return Err(Rejection {
                    mesh: Some(i),
                    cause: if drive {
                        concat!(
                            "drive film shut or thinned by more than ",
                            film_step_ratio!(),
                            " in one step"
                        )
                    } else {
                        concat!(
                            "coast film shut or thinned by more than ",
                            film_step_ratio!(),
                            " in one step"
                        )
                    },
                });
            }
        }
        Ok(())
    }

    /// Drop the films [`Dynamics::check_step`] keeps of the last end state it checked. Call it
    /// whenever the pairs' constants change (the offsets s0 at initialisation and
    /// deserialisation): the cache is keyed on (t, q) only.
    pub fn forget_step_films(&mut self) {
        self.step_films.valid = false;
    }

    /// Drive and coast films of every pair at (t, q), as [`Dynamics::films`] gives them from
    /// the displacement of [`Dynamics::raw_displacement`] (inactive pairs: whatever their
    /// geometry gives; not read).
    fn films_at(&self, t: f64, q: &Vector) -> [(f64, f64); PAIRS] {
        let (input_angle, _, _) = self.pinion.at(t);
        std::array::from_fn(|i| {
            // (The rates are not needed: q stands in for q̇.)
            let (pinion_angle, _) = self.pinion_of(i, input_angle, 0.0, q, q);
            let (s, _) = self.raw_displacement(i, pinion_angle, 0.0, q, q);
            self.film_gaps(i, s - self.pairs[i].s0)
        })
    }

    /// Hold the output shafts: the 11-DOF model with its shaft coordinates not integrated (they
    /// stay at zero). This is how the 7-DOF model of section 4.2 is contained in the 11-DOF one.
    pub fn hold_shafts(&mut self) {
        for k in 0..4 {
            self.active[SHAFT0 + k] = false;
        }
    }

    /// Take pair `i` out of the model: its wheel is held and its films are not evaluated (the
    /// SDOF model of section 3.2 is the 7-DOF model with one pair left).
    pub fn deactivate_pair(&mut self, i: usize) {
        if let Some(p) = self.pairs.get_mut(i) {
            p.active = false;
            self.active[i] = false;
        }
    }

    /// Diagonal of M.
    pub fn mass(&self) -> &Vector {
        &self.mass
    }
    /// Integrated coordinates.
    pub fn active(&self) -> &[bool; N] {
        &self.active
    }
    /// Error weights.
    pub fn weights(&self) -> &Vector {
        &self.weights
    }

    /// The fastest film ripple the production mode's substep cap has to resolve at input speed
    /// ω_in \[Hz\]: the largest n · f_roll over the active pairs, with f_roll = f_mesh / ε_α the
    /// rolling frequency of section 6.2 (eq. 3.6 restarts the contact pattern every φ_mp =
    /// ε_α · 2π / z_p) and n the harmonic at which the pair's mesh forcing is strongest
    /// ([`PairModel::ripple_harmonic`]). The reverse pinion turns with the 1st wheel, at
    /// ω_in z_p1 / z_w1 (its nominal speed; the wheel's rattle is left out). For the reference
    /// transaxle this is the 6th pair's 3 f_roll: 789 Hz at 810 rpm, the strongest film peak of
    /// converged runs (README "Above idle").
    pub fn film_ripple_frequency_hz(&self, input_speed: f64) -> f64 {
        let first_wheel_speed = input_speed.abs() * self.pairs[0].geometry.ratio();
        self.pairs
            .iter()
            .filter(|p| p.active)
            .map(|p| {
                let pinion_speed = match p.pinion {
                    PinionSource::Input => input_speed.abs(),
                    PinionSource::FirstWheel => first_wheel_speed,
                };
                p.ripple_harmonic * p.geometry.rolling_frequency_hz(pinion_speed)
            })
            .fold(0.0, f64::max)
    }

    /// The raw displacement r_w φ_w + δh − r_p φ_p of pair `i` (without s0) and its rate: the
    /// numerator of eq. 4.12, with δh of eq. 4.13–4.15 linear in the shaft coordinates
    /// (`ds_dshaft`), at the operating pitch radii (mesh.rs; README departure 9).
    #[inline]
    pub fn raw_displacement(
        &self,
        i: usize,
        pinion_angle: f64,
        pinion_speed: f64,
        q: &Vector,
        v: &Vector,
    ) -> (f64, f64) {
        let p = &self.pairs[i];
        let g = &p.geometry;
        let mut s = g.wheel_pitch_radius * q[i] - g.pinion_pitch_radius * pinion_angle;
        let mut sd = g.wheel_pitch_radius * v[i] - g.pinion_pitch_radius * pinion_speed;
        if self.variant == Variant::Full {
            for k in 0..4 {
                s += p.ds_dshaft[k] * q[SHAFT0 + k];
                sd += p.ds_dshaft[k] * v[SHAFT0 + k];
            }
        }
        (s, sd)
    }

    /// Pinion angle and speed of pair `i` at input kinematics (φ_in, ω_in).
    #[inline]
    pub fn pinion_of(
        &self,
        i: usize,
        input_angle: f64,
        input_speed: f64,
        q: &Vector,
        v: &Vector,
    ) -> (f64, f64) {
        match self.pairs[i].pinion {
            PinionSource::Input => (input_angle, input_speed),
            PinionSource::FirstWheel => (q[0], v[0]),
        }
    }

    /// Film thicknesses and their rates (drive, coast) of pair `i` for displacement s (with
    /// s0 removed) and rate ṡ. Single-film model: coast = drive.
    ///
    /// Eq. 3.23/3.24 (4.12 with the shafts), departing from the print (README departures 1–3):
    /// the gap is *multiplied* by m = `gap_map` (printed: divided by cos α_n cos β,
    /// `GapMapping::PrintedDivide`); two films share the backlash, h_drive = b/2 + m s and
    /// h_coast = b/2 − m s (printed: one film b − m|s|, `FlankModel::SingleFilm`); the squeeze
    /// rate is the true derivative, sign included, ±m ṡ (printed: −|m ṡ|,
    /// `SqueezeForm::PrintedNegativeAbs`; with the single film and `Derivative` the true
    /// derivative of b − m|s|, −m sign(s) ṡ).
    #[inline]
    pub fn films(&self, i: usize, s: f64, sd: f64) -> (f64, f64, f64, f64) {
        let p = &self.pairs[i];
        let m = p.gap_map;
        match self.film.flank {
            FlankModel::TwoFlank => {
                let (hd, hc) = self.film_gaps(i, s);
                let (rd, rc) = match self.film.squeeze {
                    SqueezeForm::Derivative => (m * sd, -m * sd),
                    SqueezeForm::PrintedNegativeAbs => (-(m * sd).abs(), -(m * sd).abs()),
                };
                (hd, hc, rd, rc)
            }
            FlankModel::SingleFilm => {
                let (h, _) = self.film_gaps(i, s);
                let r = match self.film.squeeze {
                    SqueezeForm::Derivative => -m * s.signum() * sd,
                    SqueezeForm::PrintedNegativeAbs => -(m * sd).abs(),
                };
                (h, h, r, r)
            }
        }
    }

    /// The drive and coast films of pair `i` for displacement s (s0 removed), the thickness
    /// part of [`Dynamics::films`] (eq. 3.23 with the departures stated there; single-film
    /// model: both the one film).
    #[inline(always)]
    fn film_gaps(&self, i: usize, s: f64) -> (f64, f64) {
        let p = &self.pairs[i];
        let m = p.gap_map;
        match self.film.flank {
            FlankModel::TwoFlank => (0.5 * p.backlash + m * s, 0.5 * p.backlash - m * s),
            FlankModel::SingleFilm => {
                let h = p.backlash - m * s.abs();
                (h, h)
            }
        }
    }

    /// Contact sets of the drive and coast flanks at pinion angle φ_p. The coast flank of a
    /// symmetric tooth runs along the mirror image of the drive path, so its contacts are those
    /// of the mirrored mesh position −φ_p.
    #[inline]
    pub fn contacts(&self, i: usize, pinion_angle: f64) -> (ContactSet, ContactSet) {
        let g = &self.pairs[i].geometry;
        let angle = self.film.frozen_mesh_angle.unwrap_or(pinion_angle);
        match self.film.flank {
            FlankModel::TwoFlank => {
                // Eq. 3.6 for ±φ_p with one remainder (bit for bit two `contacts` calls).
                let (drive_phase, coast_phase) = g.mirrored_mesh_phases(angle);
                (
                    g.contacts_at_phase(drive_phase),
                    g.contacts_at_phase(coast_phase),
                )
            }
            FlankModel::SingleFilm => (g.contacts(angle), ContactSet::default()),
        }
    }

    /// The sums of eq. 3.19–3.22 of the drive and coast flanks of every active pair (lanes
    /// 2i, 2i + 1) at input kinematics (φ_in, ω_in) and coordinates q, q̇: bit for bit
    /// `FlankSums::new` of the two sets of [`Dynamics::contacts`] (with the pinion of
    /// [`Dynamics::pinion_of`] and ω_w = q̇_i), the contact sets memoised per pair (coast
    /// lanes of the single-film model: not meaningful, its coast sums are zero).
    #[inline(always)]
    fn flank_sums<const DEFAULT_MODEL: bool>(
        &mut self,
        phi_in: f64,
        w_in: f64,
        q: &Vector,
        v: &Vector,
    ) {
        let two_flank = DEFAULT_MODEL || self.film.flank == FlankModel::TwoFlank;
        let mut angles = [0.0; PAIRS];
        let mut missed = [false; PAIRS];
        let mut missed_pairs = 0usize;
        let memo = &mut self.contact_memo;
        for i in 0..PAIRS {
            let p = &self.pairs[i];
            if !(DEFAULT_MODEL || p.active) {
                // Its lanes are overwritten by the batched recomputation.
                memo.valid[i] = false;
                continue;
            }
            let g = &p.geometry;
            let derivation = g.derivation_id();
            if memo.derivation[i] != derivation {
                let c = g.contact_constants();
                memo.constants.set(2 * i, &c);
                memo.constants.set(2 * i + 1, &c);
                memo.derivation[i] = derivation;
                memo.valid[i] = false;
            }
            let (phi_p, first_wheel) = match p.pinion {
                PinionSource::Input => (phi_in, 0.0),
                PinionSource::FirstWheel => (q[0], 1.0),
            };
            if memo.constants.pinion_is_first_wheel[2 * i] != first_wheel {
                memo.constants.pinion_is_first_wheel[2 * i] = first_wheel;
                memo.constants.pinion_is_first_wheel[2 * i + 1] = first_wheel;
            }
            let angle = self.film.frozen_mesh_angle.unwrap_or(phi_p);
            angles[i] = angle;
            let hit = memo.valid[i]
                && memo.angle_bits[i] == angle.to_bits()
                && memo.two_flank[i] == two_flank;
            if !hit {
                missed[i] = true;
                missed_pairs += 1;
            }
        }
        // Phases of eq. 3.6 (single-film model: the coast lane is not used).
        let phases = |g: &PairGeometry, angle: f64| flank_phases(g, angle, two_flank);
        if missed_pairs > 1 {
            // A new mesh position: all active pairs at once (a recomputation gives what the
            // memo holds, bit for bit).
            let mut phase = [0.0; LANES];
            for i in 0..PAIRS {
                let p = &self.pairs[i];
                if DEFAULT_MODEL || p.active {
                    (phase[2 * i], phase[2 * i + 1]) = phases(&p.geometry, angles[i]);
                    memo.valid[i] = true;
                    memo.angle_bits[i] = angles[i].to_bits();
                    memo.two_flank[i] = two_flank;
                }
            }
            lanes::contacts_body(&memo.constants, &phase, &mut memo.teeth);
        } else if missed_pairs == 1 {
            // Typically the reverse pair alone (its pinion is the 1st wheel): lane by lane.
            for i in 0..PAIRS {
                if missed[i] {
                    let (drive, coast) = phases(&self.pairs[i].geometry, angles[i]);
                    lanes::contacts_one(&memo.constants, 2 * i, drive, &mut memo.teeth);
                    lanes::contacts_one(&memo.constants, 2 * i + 1, coast, &mut memo.teeth);
                    memo.valid[i] = true;
                    memo.angle_bits[i] = angles[i].to_bits();
                    memo.two_flank[i] = two_flank;
                }
            }
        }
        // The wheel speeds and x1's (read by the padding lanes).
        let v8: [f64; 8] = std::array::from_fn(|k| v[k]);
        lanes::sums_body(&memo.constants, &memo.teeth, w_in, &v8, &mut memo.sums);
    }

    /// The film reactions of pair `i`'s drive and coast flanks (eq. 3.25) from the current
    /// evaluation's lanes (single-film model: the coast's is zero).
    #[inline(always)]
    fn flank_film_forces(&self, i: usize) -> (FilmForce, FilmForce) {
        let films = &self.contact_memo.films;
        let coast = if self.film.flank == FlankModel::TwoFlank {
            films.get(2 * i + 1)
        } else {
            FilmForce::default()
        };
        (films.get(2 * i), coast)
    }

    /// ∂Q/∂q and ∂Q/∂q̇ of pair `i`'s film forces (eq. 3.25–3.26, 4.8), flank friction
    /// (eq. 3.40, 3.3) and drag (eq. 3.27–3.28), added to `out`, at displacement s (s0
    /// removed), its rate ṡ and wheel speed ω_w, from the lanes of the current evaluation.
    #[inline(always)]
    fn mesh_jacobian(&self, i: usize, s: f64, sd: f64, w_w: f64, out: &mut Evaluation) {
        let p = &self.pairs[i];
        let g = &p.geometry;
        let two_flank = self.film.flank == FlankModel::TwoFlank;
        let full = self.variant == Variant::Full;
        let films = &self.contact_memo.films;
        let (drive, coast) = (2 * i, 2 * i + 1);
        let (fd, fc) = self.flank_film_forces(i);
        let c = g.gap_factor;
        let r_w = g.wheel_pitch_radius;
        let r_p = g.pinion_pitch_radius;
        let pc = pinion_coordinate(p);
        let radial = g.radial_force_factor();
        let sin_at = g.sin_working_pressure();
        let sign_w = if w_w >= 0.0 { 1.0 } else { -1.0 };
        let c_drag = p.drag_per_viscosity * self.viscosity;
        // The friction's derivatives from the lanes (single-film model: the drive flank's).
        let (fr_dh_d, fr_dh_c, fr_dwp, fr_dww) = if self.film.flank_friction {
            let (dh_c, dwp_c, dww_c) = if two_flank {
                (
                    films.friction_d_h[coast],
                    films.friction_d_wp[coast],
                    films.friction_d_ww[coast],
                )
            } else {
                (0.0, 0.0, 0.0)
            };
            (
                films.friction_d_h[drive],
                dh_c,
                films.friction_d_wp[drive] + dwp_c,
                films.friction_d_ww[drive] + dww_c,
            )
        } else {
            (0.0, 0.0, 0.0, 0.0)
        };
        let m = p.gap_map;
        // ∂h/∂s and ∂ḣ/∂ṡ for each flank.
        let (dhd_ds, dhc_ds, drd_dsd, drc_dsd) = match self.film.flank {
            FlankModel::TwoFlank => {
                let (a, b) = match self.film.squeeze {
                    SqueezeForm::Derivative => (m, -m),
                    SqueezeForm::PrintedNegativeAbs => {
                        let r = -m * sd.signum();
                        (r, r)
                    }
                };
                (m, -m, a, b)
            }
            FlankModel::SingleFilm => {
                let dh = -m * s.signum();
                let dr = match self.film.squeeze {
                    SqueezeForm::Derivative => -m * s.signum(),
                    SqueezeForm::PrintedNegativeAbs => -m * sd.signum(),
                };
                (dh, 0.0, dr, 0.0)
            }
        };
        // dW_d, dW_c as coefficients on ∂s/∂q (q) and ∂ṡ/∂q̇ (v), plus speed terms.
        let wd_s = fd.d_h * dhd_ds;
        let wc_s = fc.d_h * dhc_ds;
        let wd_sd = fd.d_hdot * drd_dsd;
        let wc_sd = fc.d_hdot * drc_dsd;
        // Speed dependence through Σ r_eq u (wheel speed, and pinion speed if it is a
        // coordinate).
        let sums = &self.contact_memo.sums;
        let (coast_d_ww, coast_d_wp) = if two_flank {
            (sums.req_u_d_ww[coast], sums.req_u_d_wp[coast])
        } else {
            (0.0, 0.0)
        };
        let wd_ww = fd.d_req_u * sums.req_u_d_ww[drive];
        let wc_ww = fc.d_req_u * coast_d_ww;
        let wd_wp = fd.d_req_u * sums.req_u_d_wp[drive];
        let wc_wp = fc.d_req_u * coast_d_wp;
        // The pair's Q_row = c (W_d − W_c) ∂s/∂q_row (eq. 3.26, 4.13–4.15) +
        // (W_d + W_c) (−sin α_wt cos β_b radial_dir_row) (eq. 4.8) + F friction_row (eq. 3.40,
        // 3.3), non-zero on three kinds of row: the wheel's (∂s/∂q_i = r_w and the
        // friction torque), the pinion coordinate's (−r_p and the reaction) and the four
        // shafts' (∂s/∂(x1 … y2) and the radial direction). Each derivative of Q is a
        // column over these rows: the three patterns weighted by the derivatives of
        // c (W_d − W_c), W_d + W_c and F.
        let (shaft_ds, shaft_radial) = if full {
            (p.ds_dshaft, p.radial_dir.map(|r| -radial * r))
        } else {
            ([0.0; 4], [0.0; 4])
        };
        let (wheel_friction, pinion_friction) = if self.film.flank_friction {
            (-sign_w * sin_at * r_w, sign_w * sin_at * r_p)
        } else {
            (0.0, 0.0)
        };
        let fr_s = fr_dh_d * dhd_ds + fr_dh_c * dhc_ds;
        // (wheel row, pinion row, shaft rows) of one column.
        let column = |transverse: f64, radial_part: f64, friction: f64| {
            let shafts: [f64; 4] =
                std::array::from_fn(|k| transverse * shaft_ds[k] + radial_part * shaft_radial[k]);
            (
                transverse * r_w + friction * wheel_friction,
                -transverse * r_p + friction * pinion_friction,
                shafts,
            )
        };
        let dq = out.d_force_dq.as_mut_slice();
        let dv = out.d_force_dv.as_mut_slice();
        // Adds `scale` × a column to column `col` of a Jacobian (nalgebra stores by
        // column).
        let add =
            |m: &mut [f64], col: usize, (w, pin, shafts): (f64, f64, [f64; 4]), scale: f64| {
                let target = &mut m[col * N..][..N];
                target[i] += w * scale;
                if let Some(j) = pc {
                    target[j] += pin * scale;
                }
                for (x, &y) in target[SHAFT0..].iter_mut().zip(&shafts) {
                    *x += y * scale;
                }
            };
        // Through s (∂/∂q_col = ∂/∂s ∂s/∂q_col) and ṡ (∂/∂q̇_col), on every column where
        // ∂s/∂q is not zero: the wheel's, the pinion coordinate's, the shafts'.
        let by_s = column(c * (wd_s - wc_s), wd_s + wc_s, fr_s);
        let by_sd = column(c * (wd_sd - wc_sd), wd_sd + wc_sd, 0.0);
        add(dq, i, by_s, r_w);
        add(dv, i, by_sd, r_w);
        if let Some(j) = pc {
            add(dq, j, by_s, -r_p);
            add(dv, j, by_sd, -r_p);
        }
        for (k, &d) in shaft_ds.iter().enumerate() {
            if d != 0.0 {
                add(dq, SHAFT0 + k, by_s, d);
                add(dv, SHAFT0 + k, by_sd, d);
            }
        }
        // Through the wheel speed and the pinion speed (Σ r_eq u and the sliding
        // speeds), and the drag.
        add(
            dv,
            i,
            column(c * (wd_ww - wc_ww), wd_ww + wc_ww, fr_dww),
            1.0,
        );
        if let Some(j) = pc {
            add(
                dv,
                j,
                column(c * (wd_wp - wc_wp), wd_wp + wc_wp, fr_dwp),
                1.0,
            );
        }
        out.d_force_dv[(i, i)] -= c_drag;
    }

    /// Evaluate Q(t, q, q̇) and optionally its Jacobians; records [`Diagnostics`] (not the force
    /// split: see [`Dynamics::evaluate_with_force_split`]).
    ///
    /// Compiled twice: portable and with AVX2 (selected at run time, the detection is cached
    /// by std), for the lane loops of [`super::lanes`]. No FMA: both give the same bits. Each
    /// has a copy for the default model (11 DOF, every pair active, two flank films).
    pub fn evaluate(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_dispatched(t, q, v, jacobian, false, out)
    }

    /// [`Dynamics::evaluate`] that also fills the generalized forces split by origin
    /// ([`Diagnostics::q_film`], `q_drag`, `q_friction`, `q_bearing`), for the energy ledger;
    /// the same force, Jacobians and other diagnostics, bit for bit.
    pub fn evaluate_with_force_split(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_dispatched(t, q, v, jacobian, true, out)
    }

    /// The copy of [`Dynamics::evaluate_body`] that runs ([`Isa::best`], kept in `self.isa`).
    #[inline(always)]
    fn evaluate_dispatched(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        split: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_on_checked(self.isa, t, q, v, jacobian, split, out)
    }

    /// The copy `isa` of [`Dynamics::evaluate_body`], which must be one the CPU has (as
    /// `self.isa` and [`Isa::usable`] are).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn evaluate_on_checked(
        &mut self,
        isa: Isa,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        split: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        debug_assert!(isa.available());
        #[cfg(target_arch = "x86_64")]
        match isa {
            // SAFETY: the CPU has the copy's instruction set (the caller's contract: `isa`
            // was checked at run time); the functions are otherwise safe.
            Isa::Avx512 => return unsafe { self.evaluate_avx512(t, q, v, jacobian, split, out) },
            Isa::Avx2 => return unsafe { self.evaluate_avx2(t, q, v, jacobian, split, out) },
            Isa::Portable => {}
        }
        self.evaluate_body(t, q, v, jacobian, split, out)
    }

    /// [`Dynamics::evaluate`] on the copy `isa` (for the tests that every copy gives the same
    /// bits; [`Isa::Portable`]: the portable path).
    #[doc(hidden)]
    pub fn evaluate_on_isa(
        &mut self,
        isa: Isa,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        // `usable` checks `isa` against the CPU at run time.
        self.evaluate_on_checked(isa.usable(), t, q, v, jacobian, false, out)
    }

    /// [`Dynamics::evaluate`] always on the portable code path.
    #[doc(hidden)]
    pub fn evaluate_portable(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_body(t, q, v, jacobian, false, out)
    }

    /// [`Dynamics::evaluate`] compiled with AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn evaluate_avx2(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        split: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_body(t, q, v, jacobian, split, out)
    }

    /// [`Dynamics::evaluate`] compiled with AVX-512 (F, DQ, VL; no FMA: the same bits).
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,avx512f,avx512dq,avx512vl")]
    unsafe fn evaluate_avx512(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        split: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        self.evaluate_body(t, q, v, jacobian, split, out)
    }

    /// The body of [`Dynamics::evaluate`] (and, with `split`, of
    /// [`Dynamics::evaluate_with_force_split`]): the copy for the default model when
    /// [`Dynamics::is_default_model`], else the general one; the force split only in a copy
    /// of the general one.
    #[inline(always)]
    fn evaluate_body(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        split: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        if split {
            self.evaluate_for::<false, true>(t, q, v, jacobian, out)
        } else if self.is_default_model() {
            self.evaluate_for::<true, false>(t, q, v, jacobian, out)
        } else {
            self.evaluate_for::<false, false>(t, q, v, jacobian, out)
        }
    }

    /// Whether this is the default model: the 11 DOF of [`Variant::Full`] with every pair
    /// active and two flank films ([`FlankModel::TwoFlank`]). Its evaluations run a copy of
    /// the evaluation compiled for it (`DEFAULT_MODEL`), in which the per-pair checks of
    /// these three settings fold away: −2.7 % instructions per production substep and −4.0 %
    /// per thesis step, the same bits (test `default_model_copy_gives_the_general_bits`;
    /// docs/performance.md, "Session 11").
    fn is_default_model(&self) -> bool {
        self.variant == Variant::Full
            && self.film.flank == FlankModel::TwoFlank
            && self.pairs.iter().all(|p| p.active)
    }

    /// [`Dynamics::evaluate`] for the default model (`DEFAULT_MODEL`: see
    /// [`Dynamics::is_default_model`]) or any model; `SPLIT`: also the generalized forces split
    /// by origin (the energy ledger's; leaving them out of the other evaluations took 2.1 % of
    /// the instructions off a production substep and 2.8 % off a thesis step).
    #[inline(always)]
    fn evaluate_for<const DEFAULT_MODEL: bool, const SPLIT: bool>(
        &mut self,
        t: f64,
        q: &Vector,
        v: &Vector,
        jacobian: bool,
        out: &mut Evaluation,
    ) -> Result<(), Rejection> {
        let (phi_in, w_in, _) = self.pinion.at(t);
        let eta = self.viscosity;
        out.force = Vector::zeros();
        // The generalized forces are summed here and stored at the end: each element receives
        // its terms in the same order as before (so the same bits), but in registers rather
        // than through `out` in memory, where every `+=` waited for the store before it
        // (seven pairs' terms on each shaft coordinate: a chain of store–load round trips).
        let mut force = [0.0; N];
        if jacobian {
            out.d_force_dq = Matrix::zeros();
            out.d_force_dv = Matrix::zeros();
        }
        // Generalized forces by origin and the input reaction, accumulated here and stored in
        // `self.diagnostics` at the end (the per-mesh entries in a loop of their own after the
        // force loop).
        let mut split = ForceSplit::default();
        let two_flank = DEFAULT_MODEL || self.film.flank == FlankModel::TwoFlank;
        let full = DEFAULT_MODEL || self.variant == Variant::Full;
        self.flank_sums::<DEFAULT_MODEL>(phi_in, w_in, q, v);
        // The films of every active pair first (eq. 3.23–3.24 with errata 1–3), so that the
        // 14 flanks' 1/√h (film force, eq. 3.25, and friction, eq. 3.40) are one lane batch.
        // Lanes 2i, 2i + 1: drive and coast film of pair i; (s, ṡ, ω_p) per pair.
        let mut film = [1.0; LANES];
        let mut film_rate = [0.0; LANES];
        let mut kinematics = [(0.0, 0.0, 0.0); PAIRS];
        for i in 0..PAIRS {
            let p = &self.pairs[i];
            if !(DEFAULT_MODEL || p.active) {
                continue;
            }
            let (phi_p, w_p) = self.pinion_of(i, phi_in, w_in, q, v);
            let (s_raw, sd) = self.raw_displacement(i, phi_p, w_p, q, v);
            let s = s_raw - p.s0;
            let (hd, hc, rd, rc) = self.films(i, s, sd);
            if hd <= FILM_FLOOR {
                return Err(Rejection {
                    mesh: Some(i),
                    cause: "drive film closed to zero",
                });
            }
            if two_flank && hc <= FILM_FLOOR {
                return Err(Rejection {
                    mesh: Some(i),
                    cause: "coast film closed to zero",
                });
            }
            (film[2 * i], film[2 * i + 1]) = (hd, hc);
            (film_rate[2 * i], film_rate[2 * i + 1]) = (rd, rc);
            kinematics[i] = (s, sd, w_p);
        }
        let mut inverse_sqrt_film = [0.0; LANES];
        for l in 0..LANES {
            inverse_sqrt_film[l] = 1.0 / film[l].sqrt();
        }
        // Film forces (eq. 3.25) and friction (eq. 3.40) of the 14 flanks as lanes (single-film
        // model: the coast lanes are not used).
        // (The derivatives only where the Jacobian reads them: `mesh_jacobian` below.)
        let memo = &mut self.contact_memo;
        lanes::films_with(
            jacobian,
            &memo.constants,
            &memo.sums,
            eta,
            &inverse_sqrt_film,
            &film_rate,
            self.film.squeeze_closing_only,
            &mut memo.films,
        );
        // Per pair: friction F, film, friction and drag torques on the wheel (diagnostics).
        let mut mapped = [(0.0, 0.0, 0.0, 0.0); PAIRS];
        for i in 0..PAIRS {
            let p = &self.pairs[i];
            if !(DEFAULT_MODEL || p.active) {
                continue;
            }
            let g = &p.geometry;
            let w_w = v[i];
            let films = &self.contact_memo.films;
            let (drive, coast) = (2 * i, 2 * i + 1);
            let (fd, fc) = self.flank_film_forces(i);
            // Transverse film force, eq. 3.26 (both flanks), and its generalized force W_t ∂s/∂q.
            let c = g.gap_factor;
            let f_t = c * (fd.force - fc.force);
            let r_w = g.wheel_pitch_radius;
            let r_p = g.pinion_pitch_radius;
            let pc = pinion_coordinate(p);
            let q_film_w = f_t * r_w;
            force[i] += q_film_w;
            if SPLIT {
                split.q_film[i] += q_film_w;
            }
            if let Some(j) = pc {
                force[j] -= f_t * r_p;
                if SPLIT {
                    split.q_film[j] -= f_t * r_p;
                }
            } else {
                split.input_reaction_torque -= f_t * r_p;
            }
            // Radial component, eq. 4.8 with both flanks (errata 4), at the operating pitch
            // point: sin α_wt cos β_b where the thesis prints sin α_n.
            let radial = g.radial_force_factor();
            let w_r = -(fd.force + fc.force) * radial;
            if full {
                for k in 0..4 {
                    let qk = f_t * p.ds_dshaft[k] + w_r * p.radial_dir[k];
                    force[SHAFT0 + k] += qk;
                    if SPLIT {
                        split.q_film[SHAFT0 + k] += qk;
                    }
                }
            }
            // Flank friction, eq. 3.40 and 3.3 (transverse component F sin α_wt, the printed
            // α_t at the working angle, README departure 9), resisting the wheel's rotation.
            // The reaction acts on the pinion: on the input shaft's reaction torque, or, for
            // reverse, on the 1st wheel, a term eq. 4.1 leaves out (Newton's third law;
            // README departure 15).
            let sin_at = g.sin_working_pressure();
            let sign_w = if w_w >= 0.0 { 1.0 } else { -1.0 };
            let fr = if self.film.flank_friction {
                // Both flanks' friction from the lanes (single-film model: the drive flank's).
                let coast_friction = if two_flank {
                    films.friction[coast]
                } else {
                    0.0
                };
                films.friction[drive] + coast_friction
            } else {
                0.0
            };
            let fric_torque = -sign_w * fr * sin_at * r_w;
            force[i] += fric_torque;
            if SPLIT {
                split.q_friction[i] += fric_torque;
            }
            if let Some(j) = pc {
                force[j] += sign_w * fr * sin_at * r_p;
                if SPLIT {
                    split.q_friction[j] += sign_w * fr * sin_at * r_p;
                }
            } else {
                split.input_reaction_torque += sign_w * fr * sin_at * r_p;
            }
            // Petrov drag, eq. 3.27–3.28 (output shafts at rest at idle).
            let c_drag = p.drag_per_viscosity * eta;
            let drag = -c_drag * w_w;
            force[i] += drag;
            if SPLIT {
                split.q_drag[i] += drag;
            }

            mapped[i] = (fr, q_film_w, fric_torque, drag);
        }
        // The per-mesh diagnostics, in a loop of their own (as the Jacobian's).
        for i in 0..PAIRS {
            if !(DEFAULT_MODEL || self.pairs[i].active) {
                self.diagnostics.mesh[i] = MeshState::default();
                continue;
            }
            let films = &self.contact_memo.films;
            let fd = films.flank(2 * i);
            let fc = if two_flank {
                films.flank(2 * i + 1)
            } else {
                FlankForce::default()
            };
            let (fr, film_torque, friction_torque, drag_torque) = mapped[i];
            self.diagnostics.mesh[i] = MeshState {
                drive_film: film[2 * i],
                coast_film: film[2 * i + 1],
                drive_film_rate: film_rate[2 * i],
                coast_film_rate: film_rate[2 * i + 1],
                drive: fd,
                coast: fc,
                net_force: fd.force - fc.force,
                friction_force: fr,
                film_torque,
                friction_torque,
                drag_torque,
                pinion_speed: kinematics[i].2,
            };
        }
        // The Jacobian of the pairs' terms, in a loop of its own (kept out of the force loop,
        // whose code the thesis mode's evaluations run).
        if jacobian {
            for i in 0..PAIRS {
                if DEFAULT_MODEL || self.pairs[i].active {
                    let (s, sd, _) = kinematics[i];
                    self.mesh_jacobian(i, s, sd, v[i], out);
                }
            }
        }
        // Bearings, eq. 4.3–4.6 and 4.16–4.21 (restoring; see module doc): the four shaft
        // coordinates in one batch (bearings a, a, c, c), and a second batch for b, b, d, d
        // unless the two bearings of each shaft share one law (as in the reference transaxle:
        // the second force is then the first).
        let mut bearing_force = [0.0; 8];
        if full {
            let b = &self.bearings;
            let d = [q[SHAFT0], q[SHAFT0 + 1], q[SHAFT0 + 2], q[SHAFT0 + 3]];
            let first = forces4([&b[0], &b[0], &b[2], &b[2]], d);
            let same_law = [b[0] == b[1], b[2] == b[3]];
            let second = if same_law[0] && same_law[1] {
                first
            } else {
                forces4([&b[1], &b[1], &b[3], &b[3]], d)
            };
            for (shaft, &same) in same_law.iter().enumerate() {
                for dir in 0..2 {
                    let c = 2 * shaft + dir;
                    let coord = SHAFT0 + c;
                    let results = [first[c], if same { first[c] } else { second[c] }];
                    for (bearing, &(f, df)) in results.iter().enumerate() {
                        let k = 2 * shaft + bearing;
                        force[coord] += f;
                        if SPLIT {
                            split.q_bearing[coord] += f;
                        }
                        bearing_force[2 * k + dir] = f;
                        if jacobian {
                            out.d_force_dq[(coord, coord)] += df;
                        }
                    }
                }
            }
        }
        out.force = Vector::from(force);
        let diag = &mut self.diagnostics;
        diag.bearing_force = bearing_force;
        diag.input_reaction_torque = split.input_reaction_torque;
        if SPLIT {
            diag.q_film = split.q_film;
            diag.q_drag = split.q_drag;
            diag.q_friction = split.q_friction;
            diag.q_bearing = split.q_bearing;
        }
        Ok(())
    }

    /// The steady drive film of pair `i` at mesh position `mesh_angle`, pinion speed ω_p and the
    /// current viscosity: the film at which the film torque balances drag and friction with the
    /// wheel turning at ω_p r_p / r_w and the film not moving (∂h/∂t = 0). That is eq. 3.1 with
    /// φ̈_w = 0: W_t r_w (eq. 3.25's rolling term mapped by 3.26, drive minus coast film) =
    /// Petrov drag (3.27–3.28) + flank friction F_ft r_w (3.40, 3.3) + the torque of the pairs
    /// whose pinion is this wheel ([`Dynamics::reflected_drag`]: the reverse pair's on the 1st
    /// wheel, eq. 4.1); the coast film is b − h (two films, README departure 3). Found by
    /// bisection on (0, b) — the two-flank balance is monotone in h.
    pub fn steady_drive_film(&self, i: usize, mesh_angle: f64, pinion_speed: f64) -> Option<f64> {
        let w_w = pinion_speed * self.pairs[i].geometry.ratio();
        self.steady_drive_film_loaded(i, mesh_angle, pinion_speed, self.reflected_drag(i, w_w))
    }

    /// [`Dynamics::steady_drive_film`] with `load` \[N·m\] in place of
    /// [`Dynamics::reflected_drag`]: the torque, beside the wheel's own drag and friction, that
    /// the film must carry (the eigen-analysis's 12-DOF model, section 4.5, has the reverse
    /// pinion on the 1st wheel whatever the variant simulated).
    #[allow(
        clippy::neg_cmp_op_on_partial_ord,
        reason = "`!(x > 0.0)` is deliberate: it also rejects NaN"
    )]
    pub fn steady_drive_film_loaded(
        &self,
        i: usize,
        mesh_angle: f64,
        pinion_speed: f64,
        load: f64,
    ) -> Option<f64> {
        let p = &self.pairs[i];
        let g = &p.geometry;
        let b = p.backlash;
        let w_w = pinion_speed * g.ratio();
        let cos_bb = g.cos_base_helix();
        let angle = self.film.frozen_mesh_angle.unwrap_or(mesh_angle);
        let cd = g.contacts(angle);
        let two_flank = self.film.flank == FlankModel::TwoFlank;
        let cc = if two_flank {
            g.contacts(-angle)
        } else {
            ContactSet::default()
        };
        let sd = FlankSums::new(&cd, cos_bb, pinion_speed, w_w);
        let sc = FlankSums::new(&cc, cos_bb, pinion_speed, w_w);
        let eta = self.viscosity;
        let lcl = g.contact_line_length;
        let c = g.gap_factor;
        let r_w = g.wheel_pitch_radius;
        let sin_at = g.sin_working_pressure();
        let drag = p.drag_per_viscosity * eta * w_w + load;
        let kf = std::f64::consts::PI * eta * lcl;
        // Friction resists the wheel's rotation, as in the equations of motion (eq. 3.40).
        let sign_w = if w_w >= 0.0 { 1.0 } else { -1.0 };
        let balance = |h: f64| {
            let hc = if two_flank { b - h } else { f64::INFINITY };
            let wd = film_force(&sd, eta, lcl, h, 0.0).force;
            let wc = if two_flank {
                film_force(&sc, eta, lcl, hc, 0.0).force
            } else {
                0.0
            };
            let fric = if self.film.flank_friction {
                kf * (sd.slide / (2.0 * h).sqrt()
                    + if two_flank {
                        sc.slide / (2.0 * hc).sqrt()
                    } else {
                        0.0
                    })
            } else {
                0.0
            };
            c * r_w * (wd - wc) - drag - sign_w * fric * sin_at * r_w
        };
        let (mut lo, mut hi) = (
            1e-3 * FILM_FLOOR.max(b * 1e-6),
            if two_flank { b * (1.0 - 1e-9) } else { b },
        );
        if !(balance(lo) > 0.0) || balance(hi) > 0.0 {
            return None;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if balance(mid) > 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo < 1e-15 * b {
                break;
            }
        }
        Some(0.5 * (lo + hi))
    }

    /// The steady torque \[N·m\] that the pairs driven by pair `i`'s wheel take from it, with
    /// that wheel turning at `wheel_speed` and every wheel at its steady film: in the 7- and
    /// 11-DOF models the reverse pinion is one body with the 1st wheel (section 4.2), and eq.
    /// 4.1 puts −W_7t r_p7 (with the friction reaction, README departure 15) on it. At the
    /// reverse pair's steady state its film and friction torques on the reverse wheel balance
    /// that wheel's Petrov drag (eq. 3.27–3.28), and they act on the pinion at r_p7 instead of
    /// r_w7, so the 1st wheel carries c_d7 η ω_w7 · z_p7 / z_w7 with ω_w7 = ω_w1 z_p7 / z_w7,
    /// whatever the reverse film is. Zero for every other pair and in the 1-DOF model (where
    /// the input drives every pinion).
    pub fn reflected_drag(&self, i: usize, wheel_speed: f64) -> f64 {
        let reverse = &self.pairs[REVERSE];
        if i == 0 && reverse.active && reverse.pinion == PinionSource::FirstWheel {
            self.reverse_drag_on_first_wheel(wheel_speed)
        } else {
            0.0
        }
    }

    /// The reverse wheel's Petrov drag (eq. 3.27–3.28) as a torque on the 1st wheel \[N·m\],
    /// with the 1st wheel turning at `first_wheel_speed`: c_d7 η ω_w7 · z_p7 / z_w7 with
    /// ω_w7 = ω_w1 z_p7 / z_w7 (see [`Dynamics::reflected_drag`]).
    pub fn reverse_drag_on_first_wheel(&self, first_wheel_speed: f64) -> f64 {
        let reverse = &self.pairs[REVERSE];
        let ratio = reverse.geometry.ratio();
        reverse.drag_per_viscosity * self.viscosity * first_wheel_speed * ratio * ratio
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulation::{Config, Simulation};

    fn same(a: &Evaluation, b: &Evaluation) -> bool {
        let bits = |m: &[f64]| m.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        bits(a.force.as_slice()) == bits(b.force.as_slice())
            && bits(a.d_force_dq.as_slice()) == bits(b.d_force_dq.as_slice())
            && bits(a.d_force_dv.as_slice()) == bits(b.d_force_dv.as_slice())
    }

    /// An evaluation entry point of [`Dynamics`] (for the tests that two copies agree).
    type Evaluate =
        fn(&mut Dynamics, f64, &Vector, &Vector, bool, &mut Evaluation) -> Result<(), Rejection>;

    /// Evaluates `first` and `second` on two copies of the model of `cfg` along 4 ms of the
    /// idle case and at perturbed states (coordinates, speeds, time, and a film driven shut),
    /// with and without the Jacobian, and checks that force, Jacobians, diagnostics and
    /// rejections agree bit for bit.
    fn assert_same_bits_along_idle_case(cfg: Config, first: Evaluate, second: Evaluate) {
        let x = crate::excitation::IdleExcitation::thesis_case_1();
        let mut sim = Simulation::new(cfg).unwrap();
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        let mut a_model = sim.dynamics().clone();
        let mut b_model = sim.dynamics().clone();
        for k in 0..40 {
            sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
                .unwrap();
            let st = *sim.state();
            for d in [&mut a_model, &mut b_model] {
                d.pinion = sim.dynamics().pinion;
                d.viscosity = sim.dynamics().viscosity;
            }
            let mut q2 = st.q;
            q2[0] += 2e-6;
            q2[8] -= 1e-6;
            let mut v2 = st.v;
            v2[2] *= 1.05;
            // A film driven shut: every active input-driven pair's wheel turned back by 1.1
            // backlashes of normal gap (h_drive = b/2 + m s falls by m r_w Δφ), so its drive
            // film closes; both must reject alike, and they must reject.
            let mut shut = st.q;
            for (i, p) in a_model.pairs.iter().enumerate() {
                if p.active && p.pinion == PinionSource::Input {
                    shut[i] -= 1.1 * p.backlash / (p.gap_map * p.geometry.wheel_pitch_radius);
                }
            }
            let states = [
                (st.t, st.q, st.v, false),
                (st.t, q2, st.v, false),
                (st.t, st.q, v2, false),
                (st.t + 7e-6, st.q + st.v * 7e-6, st.v, false),
                (st.t, shut, st.v, true),
                (st.t, st.q + Vector::from_element(1e-3), st.v, false),
            ];
            for (t, q, v, must_reject) in states {
                for jacobian in [false, true] {
                    let mut a = Evaluation::default();
                    let mut b = Evaluation::default();
                    let ra = first(&mut a_model, t, &q, &v, jacobian, &mut a);
                    let rb = second(&mut b_model, t, &q, &v, jacobian, &mut b);
                    assert_eq!(ra, rb, "t = {t}");
                    assert!(!must_reject || ra.is_err(), "a shut film was accepted");
                    if ra.is_ok() {
                        assert!(same(&a, &b), "t = {t}, jacobian = {jacobian}");
                        assert_eq!(
                            format!("{:?}", a_model.diagnostics),
                            format!("{:?}", b_model.diagnostics)
                        );
                    }
                }
            }
        }
    }

    /// The AVX2 and AVX-512 copies of the evaluation (the widest the CPU has is selected at
    /// run time) give the portable path's bits: force, Jacobians, diagnostics and
    /// rejections, along an idle-case trajectory and at perturbed states, for the two-flank
    /// and single-film models and for the SDOF variant. A copy the CPU lacks is skipped, with
    /// a note (AVX2 is required under CI).
    #[test]
    fn simd_paths_give_the_portable_bits() {
        use crate::simulation::{FlankModel, Variant};
        let mut configs = vec![Config::reference().unwrap()];
        let mut single = Config::reference().unwrap();
        single.film.flank = FlankModel::SingleFilm;
        configs.push(single);
        let mut sdof = Config::reference().unwrap();
        sdof.variant = Variant::SinglePair(4);
        configs.push(sdof);
        let avx2: Evaluate = |d, t, q, v, j, out| d.evaluate_on_isa(Isa::Avx2, t, q, v, j, out);
        let avx512: Evaluate = |d, t, q, v, j, out| d.evaluate_on_isa(Isa::Avx512, t, q, v, j, out);
        for (isa, copy) in [(Isa::Avx2, avx2), (Isa::Avx512, avx512)] {
            if !crate::test_support::expect_isa(isa) {
                continue;
            }
            for cfg in &configs {
                assert_same_bits_along_idle_case(cfg.clone(), copy, Dynamics::evaluate_portable);
            }
        }
        // And `evaluate` itself takes the widest copy, whose bits these are.
        assert_same_bits_along_idle_case(
            configs[0].clone(),
            Dynamics::evaluate,
            Dynamics::evaluate_portable,
        );
    }

    /// The evaluation's copy for the default model (`evaluate_for::<true, false>`) gives the general
    /// copy's bits on the default model (as in `avx2_path_gives_the_portable_bits`); the other
    /// models run the general copy (`is_default_model` is false for them).
    #[test]
    fn default_model_copy_gives_the_general_bits() {
        use crate::simulation::{FlankModel, Variant};
        for (variant, flank, default) in [
            (Variant::Full, FlankModel::TwoFlank, true),
            (Variant::Torsional, FlankModel::TwoFlank, false),
            (Variant::Full, FlankModel::SingleFilm, false),
            (Variant::SinglePair(4), FlankModel::TwoFlank, false),
        ] {
            let mut cfg = Config::reference().unwrap();
            cfg.variant = variant;
            cfg.film.flank = flank;
            let sim = Simulation::new(cfg).unwrap();
            assert_eq!(
                sim.dynamics().is_default_model(),
                default,
                "{variant:?}, {flank:?}"
            );
        }
        assert_same_bits_along_idle_case(
            Config::reference().unwrap(),
            Dynamics::evaluate_for::<true, false>,
            Dynamics::evaluate_for::<false, false>,
        );
    }

    /// [`Dynamics::evaluate_with_force_split`] (the energy ledger's) gives the force, the
    /// Jacobians and the other diagnostics of [`Dynamics::evaluate`] bit for bit, and its
    /// split adds up to the force.
    #[test]
    fn force_split_changes_nothing_else_and_adds_up() {
        fn split_then_forget(
            d: &mut Dynamics,
            t: f64,
            q: &Vector,
            v: &Vector,
            jacobian: bool,
            out: &mut Evaluation,
        ) -> Result<(), Rejection> {
            let result = d.evaluate_with_force_split(t, q, v, jacobian, out);
            if result.is_ok() {
                let g = &d.diagnostics;
                for i in 0..N {
                    let sum = g.q_film[i] + g.q_drag[i] + g.q_friction[i] + g.q_bearing[i];
                    let scale = out.force[i].abs().max(1e-9);
                    assert!(
                        (sum - out.force[i]).abs() <= 1e-12 * scale,
                        "coordinate {i}"
                    );
                }
                assert!(g.q_film.iter().any(|&x| x != 0.0));
            }
            let g = &mut d.diagnostics;
            (g.q_film, g.q_drag, g.q_friction, g.q_bearing) = Default::default();
            result
        }
        assert_same_bits_along_idle_case(
            Config::reference().unwrap(),
            Dynamics::evaluate,
            split_then_forget,
        );
    }

    /// The contact memo changes nothing: evaluations that hit it (same time, other
    /// coordinates — which moves the reverse pair's pinion, the 1st wheel), miss it (another
    /// time) or come back to an earlier state give, bit for bit, what a fresh copy of the
    /// model with an empty memo gives.
    #[test]
    fn contact_memo_gives_what_recomputing_gives() {
        let x = crate::excitation::IdleExcitation::thesis_case_1();
        let mut sim = Simulation::new(Config::reference().unwrap()).unwrap();
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        for k in 0..20 {
            sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
                .unwrap();
        }
        let fresh = sim.dynamics().clone();
        let mut memo = fresh.clone();
        // The baseline recomputes everything: the copy's memo (the sim's last evaluation,
        // at st.t) is emptied, else it would serve the states at st.t as the memo does.
        let recomputing = || {
            let mut d = fresh.clone();
            d.contact_memo = ContactMemo::default();
            d
        };
        let st = *sim.state();
        let mut q2 = st.q;
        q2[0] += 1e-6; // moves the reverse pinion: a miss for that pair only
        let mut v2 = st.v;
        v2[3] += 0.5;
        let dt = 3e-6;
        let q_later = st.q + st.v * dt;
        let states = [
            (st.t, st.q, st.v),
            (st.t, st.q, v2),
            (st.t, q2, st.v),
            (st.t + dt, q_later, st.v),
            (st.t, st.q, st.v),
        ];
        for (t, q, v) in states {
            for jacobian in [false, true] {
                let mut a = Evaluation::default();
                let mut b = Evaluation::default();
                memo.evaluate(t, &q, &v, jacobian, &mut a).unwrap();
                recomputing().evaluate(t, &q, &v, jacobian, &mut b).unwrap();
                assert!(same(&a, &b), "t = {t}, jacobian = {jacobian}");
            }
        }
        // The memo takes no part in equality (diagnostics of the same last evaluation).
        let mut reference = fresh.clone();
        reference
            .evaluate(st.t, &st.q, &st.v, true, &mut Evaluation::default())
            .unwrap();
        assert_eq!(memo, reference);
    }
}
