//! The film-force jumps of the input-driven pairs, for production mode's jump correction
//! (`solver::newmark::advance_adaptive`; README "Jump correction").
//!
//! The contact scheme of eq. 3.6 and 3.10–3.17 changes the set of teeth in contact of a flank
//! in steps: a tooth enters or leaves where N_beh or N_front of eq. 3.11–3.12 steps, and the
//! whole pattern restarts when eq. 3.6 wraps the phase at the end of the mesh cycle. At each
//! such change the flank sums of eq. 3.19–3.22, and with them the film force of eq. 3.25 and
//! the friction of eq. 3.40, jump. For the six pairs whose pinion is on the input shaft the
//! phase follows from the prescribed pinion motion alone, so the times of these jumps are
//! known before a trial step is solved: [`Dynamics::jump_times`] finds them, and
//! [`Dynamics::jump_forces`] gives each jump's generalized force ΔQ = Q⁺ − Q⁻ at the trial
//! state, Q⁻ being the force of the teeth before the jump carried on to t_{n+1} (same counts,
//! positions moved with the phase). The reverse pair's pinion is the 1st wheel, a
//! coordinate: its jumps depend on the state and are left to the step control.

use super::{flank_phases, Dynamics, PinionSource, SHAFT0};
use crate::physics::film::{film_force_with, FlankTeeth};
use crate::physics::lanes::LANES;
use crate::physics::mesh::PairGeometry;
use crate::simulation::{FlankModel, Variant, PAIRS};
use crate::solver::{Jumps, Vector, MAX_JUMPS};

/// The jumps of the current trial step (filled by [`Dynamics::jump_times`]): per jump its lane
/// (2i drive, 2i + 1 coast flank of pair i), the teeth before the jump carried on to the end
/// of the step, and the input speed there. A cache, not state: it takes no part in equality.
#[derive(Debug, Clone, Copy)]
pub(super) struct JumpPlan {
    count: usize,
    lane: [usize; MAX_JUMPS],
    carried: [FlankTeeth; MAX_JUMPS],
    input_speed: f64,
    /// Per lane, input-shaft angles (below, above) between which its teeth do not change
    /// (found at an earlier step; [`QUIET_UNKNOWN`]: not known), valid for the flank model
    /// and the geometry derivations below.
    quiet: [(f64, f64); LANES],
    two_flank: bool,
    derivation: [u64; PAIRS],
}

/// An empty quiet range (nothing is inside).
const QUIET_UNKNOWN: (f64, f64) = (f64::INFINITY, f64::NEG_INFINITY);

impl Default for JumpPlan {
    fn default() -> Self {
        Self {
            count: 0,
            lane: [0; MAX_JUMPS],
            carried: [FlankTeeth::default(); MAX_JUMPS],
            input_speed: 0.0,
            quiet: [QUIET_UNKNOWN; LANES],
            two_flank: false,
            derivation: [0; PAIRS],
        }
    }
}

impl PartialEq for JumpPlan {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

/// What lies between two mesh positions of one flank.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Crossing {
    /// No change of the teeth in contact.
    None,
    /// One change, after the fraction `at` ∈ [0, 1] of the way.
    One { at: f64 },
    /// Two or more changes at different positions (the step is left uncorrected).
    Several,
}

/// The tooth counts (N_beh, N_front, N_total) of eq. 3.11–3.13 at a phase.
type Counts = (f64, f64, usize);

/// The distances along the diagonal (units of l_l, ≥ 0) from phase `r` (with its `counts`)
/// to the three boundaries ahead of it in the direction of motion (`forward`: the phase
/// growing), see [`crossing`]; ∞ for a boundary that does not exist.
fn boundary_distances(g: &PairGeometry, r: f64, counts: Counts, forward: bool) -> [f64; 3] {
    let (behind, front, _) = counts;
    let pitch = g.diagonal_pitch;
    let length = g.diagonal_length;
    let l0 = g.main_diagonal(r);
    let distances = if forward {
        [
            (behind + 1.0) * pitch - l0,
            (length - front * pitch) - l0,
            g.main_diagonal(g.pinion_mesh_angle) - l0,
        ]
    } else {
        let back_front = length - (front + 1.0) * pitch;
        [
            if behind >= 1.0 {
                l0 - behind * pitch
            } else {
                f64::INFINITY
            },
            if back_front >= 0.0 {
                l0 - back_front
            } else {
                f64::INFINITY
            },
            l0,
        ]
    };
    distances.map(|d| d.max(0.0))
}

/// The nearest change of the teeth of a flank at phase `r` in each direction, as phase
/// distances (ahead, behind), ≥ 0.
fn nearest_changes(g: &PairGeometry, r: f64, counts: Counts) -> (f64, f64) {
    let per_phase = g.main_diagonal(1.0);
    let nearest = |forward| {
        boundary_distances(g, r, counts, forward)
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min)
            / per_phase
    };
    (nearest(true), nearest(false))
}

/// The changes of the teeth in contact of a flank between reduced phases `r0` and `r1` of
/// eq. 3.6, the unwrapped phase moving by `du` (≠ 0 for a change to be found) from `r0`.
///
/// With l = l_l of eq. 3.10 the counts N_beh = ⌊l / L_p⌋ and N_front = ⌊(L − l) / L_p⌋ step
/// at l = k L_p and l = L − k L_p, and eq. 3.6 wraps the phase at 0 and φ_mp. Moving forward
/// from l0 the next boundaries are (N_beh + 1) L_p, L − N_front L_p and l(φ_mp); moving
/// backward N_beh L_p, L − (N_front + 1) L_p and 0.
fn crossing(
    g: &PairGeometry,
    (r0, counts0): (f64, Counts),
    (r1, counts1): (f64, Counts),
    du: f64,
) -> Crossing {
    let forward = du > 0.0;
    let wrapped = if forward { r1 < r0 } else { r1 > r0 };
    if !(du != 0.0 && du.is_finite()) || (!wrapped && counts0 == counts1) {
        return Crossing::None;
    }
    let pitch = g.diagonal_pitch;
    let travel = g.main_diagonal(du).abs();
    let distances = boundary_distances(g, r0, counts0, forward);
    let first = distances.iter().copied().fold(f64::INFINITY, f64::min);
    // Boundaries that coincide (to rounding) are one change.
    let same = 1e-9 * pitch;
    let inside = distances
        .iter()
        .filter(|&&d| d <= travel && d > first + same)
        .count();
    if inside > 0 {
        return Crossing::Several;
    }
    Crossing::One {
        at: (first / travel).clamp(0.0, 1.0),
    }
}

impl Dynamics {
    /// The film-force jumps of the input-driven pairs inside (t0, t1] (see the module doc):
    /// writes their count and θ_k = (t1 − τ_k)/(t1 − t0) to `jumps` and returns `true`; `false`
    /// when there are none to correct (no change, a frozen mesh, or a flank that changes twice
    /// in the step, which is then left to the step control as a whole).
    ///
    /// τ_k: the pinion angle φ_e at the boundary (linear in the phase between the two
    /// positions) and two Newton steps on the prescribed motion φ(τ) = φ_e from the linear
    /// guess. Each flank keeps the range of input angles around its last check in which its
    /// teeth do not change, so a flank is only examined when a step leaves that range.
    pub fn jump_times(&mut self, t0: f64, t1: f64, jumps: &mut Jumps) -> bool {
        self.jump_plan.count = 0;
        jumps.count = 0;
        let h = t1 - t0;
        if self.film.frozen_mesh_angle.is_some() || h.is_nan() || h <= 0.0 {
            return false;
        }
        let two_flank = self.film.flank == FlankModel::TwoFlank;
        let (phi0, _, _) = self.pinion.at(t0);
        let (phi1, w1, _) = self.pinion.at(t1);
        let dphi = phi1 - phi0;
        if !dphi.is_finite() || dphi == 0.0 {
            return false;
        }
        let plan = &mut self.jump_plan;
        if plan.two_flank != two_flank {
            plan.quiet = [QUIET_UNKNOWN; LANES];
            plan.two_flank = two_flank;
        }
        plan.input_speed = w1;
        // A margin for the rounding of the phases at the ends of a quiet range.
        let margin = 1e-10 + 1e-14 * phi0.abs().max(phi1.abs());
        let (lowest, highest) = (phi0.min(phi1), phi0.max(phi1));
        for i in 0..PAIRS {
            let p = &self.pairs[i];
            if !p.active || p.pinion != PinionSource::Input {
                continue;
            }
            let g = &p.geometry;
            if plan.derivation[i] != g.derivation_id() {
                plan.derivation[i] = g.derivation_id();
                plan.quiet[2 * i] = QUIET_UNKNOWN;
                plan.quiet[2 * i + 1] = QUIET_UNKNOWN;
            }
            let flanks = if two_flank { 2 } else { 1 };
            let mut phases = None;
            for flank in 0..flanks {
                let lane = 2 * i + flank;
                let (below, above) = plan.quiet[lane];
                if lowest > below + margin && highest < above - margin {
                    continue;
                }
                let ((drive0, coast0), (drive1, coast1)) = *phases.get_or_insert_with(|| {
                    (
                        flank_phases(g, phi0, two_flank),
                        flank_phases(g, phi1, two_flank),
                    )
                });
                // The coast flank's phase is that of −φ_p (see `Dynamics::contacts`): it moves
                // against φ_p.
                let (r0, r1, du) = if flank == 0 {
                    (drive0, drive1, dphi)
                } else {
                    (coast0, coast1, -dphi)
                };
                let (counts0, counts1) = (g.tooth_counts(r0), g.tooth_counts(r1));
                let (ahead, behind) = nearest_changes(g, r1, counts1);
                plan.quiet[lane] = if flank == 0 {
                    (phi1 - behind, phi1 + ahead)
                } else {
                    (phi1 - ahead, phi1 + behind)
                };
                let at = match crossing(g, (r0, counts0), (r1, counts1), du) {
                    Crossing::None => continue,
                    Crossing::Several => {
                        plan.count = 0;
                        jumps.count = 0;
                        return false;
                    }
                    Crossing::One { at } => at,
                };
                let k = plan.count;
                if k >= MAX_JUMPS {
                    plan.count = 0;
                    jumps.count = 0;
                    return false;
                }
                // The event time on the prescribed motion.
                let angle = phi0 + at * dphi;
                let mut tau = t0 + at * h;
                for _ in 0..2 {
                    let (phi, w, _) = self.pinion.at(tau);
                    if w != 0.0 {
                        tau -= (phi - angle) / w;
                    }
                }
                let tau = if tau.is_finite() {
                    tau.clamp(t0, t1)
                } else {
                    t0 + at * h
                };
                jumps.after[k] = (t1 - tau) / h;
                // The teeth before the jump, carried on to t1.
                let (behind0, _, total0) = counts0;
                plan.carried[k].set_carried(g, g.main_diagonal(r0 + du), behind0, total0);
                plan.lane[k] = lane;
                plan.count = k + 1;
            }
        }
        jumps.count = plan.count;
        plan.count > 0
    }

    /// ΔQ_k of the jumps found by [`Dynamics::jump_times`] at the state (t1, q, q̇) of the
    /// evaluation just made: for the flank of each jump, the film force of eq. 3.25 and the
    /// friction of eq. 3.40 with the flank sums of the teeth in contact (those of that
    /// evaluation) minus the same with the sums of the teeth before the jump carried on to
    /// t1, both at that evaluation's film thickness and squeeze velocity, mapped to the wheel
    /// and the shafts as in [`Dynamics::evaluate`] (eq. 3.26, 4.8, 3.3).
    pub fn jump_forces(&mut self, _q: &Vector, v: &Vector, jumps: &mut Jumps) {
        let plan = &self.jump_plan;
        let count = plan.count.min(jumps.count);
        let eta = self.viscosity;
        let closing_only = self.film.squeeze_closing_only;
        let full = self.variant == Variant::Full;
        for k in 0..count {
            let lane = plan.lane[k];
            let (i, flank) = (lane / 2, lane % 2);
            let p = &self.pairs[i];
            let g = &p.geometry;
            let mesh = &self.diagnostics.mesh[i];
            // The film of the flank, and its force with the teeth now in contact, as that
            // evaluation computed them.
            let (h, hdot, w_now) = if flank == 0 {
                (mesh.drive_film, mesh.drive_film_rate, mesh.drive.force)
            } else {
                (mesh.coast_film, mesh.coast_film_rate, mesh.coast.force)
            };
            let w_w = v[i];
            let now_slide = self.contact_memo.sums.slide[lane];
            let before = plan.carried[k].sums(g.cos_base_helix(), plan.input_speed, w_w);
            let length = g.contact_line_length;
            let w_before = film_force_with(&before, eta, length, h, hdot, closing_only).force;
            let dw = w_now - w_before;
            let d_friction = if self.film.flank_friction {
                // 1/√(2h) as the evaluation forms it (see `lanes::films_body`).
                let inverse_sqrt_2h = 1.0 / h.sqrt() * std::f64::consts::FRAC_1_SQRT_2;
                std::f64::consts::PI * eta * length * (now_slide - before.slide) * inverse_sqrt_2h
            } else {
                0.0
            };
            // Eq. 3.26 (W_t = c (W_drive − W_coast)), eq. 4.8 (both flanks), eq. 3.3.
            let d_transverse = g.gap_factor * if flank == 0 { dw } else { -dw };
            let d_radial = -dw * g.radial_force_factor();
            let sign_w = if w_w >= 0.0 { 1.0 } else { -1.0 };
            let r_w = g.wheel_pitch_radius;
            let force = &mut jumps.force[k];
            *force = Vector::zeros();
            force[i] = d_transverse * r_w - sign_w * d_friction * g.sin_working_pressure() * r_w;
            if full {
                for c in 0..4 {
                    force[SHAFT0 + c] += d_transverse * p.ds_dshaft[c] + d_radial * p.radial_dir[c];
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::dynamics::PinionMotion;
    use crate::simulation::{Config, Simulation};
    use crate::solver::Evaluation;
    use crate::transmission::REVERSE;

    /// A state of the idle case with the reverse pair taken out (its contacts follow the 1st
    /// wheel, not the input) and the wheels rolling with the input at a constant speed, so
    /// that every film keeps its thickness while the mesh turns.
    fn rolling() -> (Dynamics, Vector, Vector, f64) {
        let x = crate::excitation::IdleExcitation::thesis_case_1();
        let mut sim = Simulation::new(Config::reference().unwrap()).unwrap();
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        for k in 0..20 {
            sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
                .unwrap();
        }
        let mut d = sim.dynamics().clone();
        d.deactivate_pair(REVERSE);
        let st = *sim.state();
        let (angle, speed, _) = d.pinion.at(st.t);
        d.pinion = PinionMotion {
            t0: 0.0,
            angle,
            speed,
            acceleration: 0.0,
            jerk: 0.0,
        };
        let mut v = Vector::zeros();
        for (i, p) in d.pairs.iter().enumerate() {
            if p.active {
                v[i] = speed * p.geometry.pinion_pitch_radius / p.geometry.wheel_pitch_radius;
            }
        }
        (d, st.q, v, speed)
    }

    fn max_abs(x: &Vector) -> f64 {
        x.iter().fold(0.0_f64, |m, y| m.max(y.abs()))
    }

    /// Over more than a mesh cycle of every pair, in windows of 20 ns: `jump_times` reports
    /// a jump exactly where the force changes in steps, and ΔQ of `jump_forces` is that step,
    /// measured independently as Q(t1) − Q(t1) with the mesh frozen at the angle of t0 (the
    /// contacts of t0 with the films of t1: the same thing to O(h)). Where no jump is reported
    /// that difference is the smooth change of the contacts over the window, orders of
    /// magnitude smaller. The event time lies between mesh angles with the two tooth sets.
    #[test]
    fn jumps_are_found_and_equal_the_step_of_the_force() {
        let (mut d, q0, v, speed) = rolling();
        let h = 2e-8;
        let cycle_time = d
            .pairs
            .iter()
            .map(|p| p.geometry.pinion_mesh_angle / speed)
            .fold(0.0, f64::max);
        let windows = (1.2 * cycle_time / h) as usize;
        let mut jumps = Jumps::default();
        let (mut plus, mut frozen) = (Evaluation::default(), Evaluation::default());
        let (mut reported, mut largest_jump, mut largest_quiet) = (0, 0.0_f64, 0.0_f64);
        let mut lanes_seen = [false; LANES];
        for n in 0..windows {
            let t0 = n as f64 * h;
            let t1 = t0 + h;
            let q = q0 + v * t1;
            let found = d.jump_times(t0, t1, &mut jumps);
            d.evaluate(t1, &q, &v, false, &mut plus).unwrap();
            let mut step = Vector::zeros();
            if found {
                d.jump_forces(&q, &v, &mut jumps);
                for k in 0..jumps.count {
                    step += jumps.force[k];
                    assert!((0.0..=1.0).contains(&jumps.after[k]));
                    lanes_seen[d.jump_plan.lane[k]] = true;
                }
            }
            let mut still = d.clone();
            still.film.frozen_mesh_angle = Some(d.pinion.at(t0).0);
            still.evaluate(t1, &q, &v, false, &mut frozen).unwrap();
            let expected = plus.force - frozen.force;
            let scale = max_abs(&plus.force);
            if found {
                reported += 1;
                largest_jump = largest_jump.max(max_abs(&expected));
                let error = max_abs(&(step - expected));
                assert!(
                    error <= 1e-3 * max_abs(&expected) + 1e-9 * scale,
                    "t0 = {t0:e}: ΔQ {step:?} against {expected:?}"
                );
                // The event time: the contacts just before τ are those of t0, just after
                // those of t1 (tooth counts; a restart of eq. 3.6 alone keeps them).
                for k in 0..jumps.count {
                    let lane = d.jump_plan.lane[k];
                    let (i, flank) = (lane / 2, lane % 2);
                    let tau = t1 - jumps.after[k] * h;
                    let count = |t: f64| {
                        let (drive, coast) = d.contacts(i, d.pinion.at(t).0);
                        if flank == 0 {
                            drive.count
                        } else {
                            coast.count
                        }
                    };
                    if count(t0) != count(t1) {
                        assert_eq!(count(tau - 1e-3 * h), count(t0), "t0 = {t0:e}");
                        assert_eq!(count(tau + 1e-3 * h), count(t1), "t0 = {t0:e}");
                    }
                }
            } else {
                largest_quiet = largest_quiet.max(max_abs(&expected));
            }
        }
        eprintln!(
            "{reported} windows with jumps; largest jump {largest_jump:.3e}, largest change \
             without one {largest_quiet:.3e}"
        );
        // Every flank of the six input-driven pairs jumps within a cycle.
        for i in 0..PAIRS {
            if i != REVERSE {
                assert!(lanes_seen[2 * i] && lanes_seen[2 * i + 1], "pair {i}");
            }
        }
        assert!(reported > 12);
        assert!(largest_quiet < 1e-3 * largest_jump);
    }
}
