//! Kinematics of contact and the hydrodynamic film, thesis sections 3.4–3.5 and 6.3.
//!
//! For one flank of one pair, with every tooth in contact sharing the film thickness h (rigid
//! teeth) and squeeze velocity ∂h/∂t, the reaction of eq. 3.25 summed over the teeth is
//!
//! W = Σ_j (L η0 r_eq,j / h) (2 u_j − 3π/√(2h/r_eq,j) · ∂h/∂t)   (squeeze term only if ∂h/∂t < 0)
//!
//! with the entraining velocity u_j of eq. 3.19–3.21: u_j = ½ cos β_b (ω_p ρ_p,j + ω_w ρ_w,j)
//! (the rolling velocity of an involute flank is ω times its transverse radius of curvature
//! ρ, which is what eq. 3.19 writes as v_pitch (sin α_t ± l_j / r)), and the sliding velocity
//! of eq. 3.22: u_s,j = cos β_b (ω_p ρ_p,j − ω_w ρ_w,j).
//!
//! Departures from the printed equations:
//! - Reversed entrainment (both members turning backwards: engine kickback, a stall, a
//!   gearbox driven the other way) carries the film as forward entrainment does: the rolling
//!   term takes |Σ_j r_eq,j u_j|. Eq. 3.25 is written for u > 0; the rigid isoviscous line
//!   contact it comes from (Reynolds' equation with the inlet at −∞ and the film cavitating
//!   at the exit) is unchanged by x → −x with u → −u, which only moves the inlet to the other
//!   side, so its load depends on |u|. Taken literally, u < 0 would make the rolling part
//!   negative, and a film turning backwards would carry nothing but squeeze. Forward runs
//!   are unchanged, bit for bit. (The sum's absolute value equals Σ r_eq |u_j| whenever the
//!   pinion and the wheel turn the same way, which is every case but a wheel that has not
//!   yet followed its pinion through zero speed.)
//! - A film cannot carry tension (half-Sommerfeld cavitation, the same boundary condition
//!   the thesis uses for friction in 3.6.2), so W, the rolling plus the squeeze part, is
//!   clamped at zero where it would be negative: that is possible only for an opening film
//!   with the diagnostic that keeps the squeeze term there ([`film_force_with`]).

use super::mesh::{ContactSet, PairGeometry, ToothContact, MAX_TEETH};

/// Per-flank sums over the teeth in contact that the film force needs. Computed once per
/// evaluation from the contact set and the speeds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlankSums {
    /// Σ r_eq,j u_j [m²/s] (rolling term of eq. 3.25).
    pub req_u: f64,
    /// ∂(Σ r_eq u)/∂ω_p and ∂/∂ω_w [m³/rad]: ½ cos β_b Σ r_eq ρ.
    pub req_u_d_wp: f64,
    pub req_u_d_ww: f64,
    /// Σ r_eq,j^{3/2} [m^{3/2}] (squeeze term of eq. 3.25).
    pub req_15: f64,
    /// Σ |u_s,j| √r_eq,j [m^{3/2}/s] (friction, eq. 3.40), and its derivatives by ω_p, ω_w.
    pub slide: f64,
    pub slide_d_wp: f64,
    pub slide_d_ww: f64,
    /// Σ r_eq,j / count, for the squeeze-to-roll ratio's reporting (mean r_eq) \[m\].
    pub mean_req: f64,
}

impl FlankSums {
    /// Sums of eq. 3.19–3.22 over the teeth in `contacts` for pinion and wheel speeds ω_p, ω_w
    /// [rad/s] and base helix angle β_b.
    #[inline]
    pub fn new(contacts: &ContactSet, cos_base_helix: f64, omega_p: f64, omega_w: f64) -> Self {
        let mut teeth = FlankTeeth::default();
        let n = contacts.count.min(contacts.teeth.len());
        for tooth in &contacts.teeth[..n] {
            teeth.push(tooth);
        }
        teeth.sums(cos_base_helix, omega_p, omega_w)
    }

    /// The same sums for the teeth in contact at the reduced mesh phase φ of eq. 3.6 (see
    /// [`PairGeometry::mesh_phase`]), without building the [`ContactSet`]: equal bit for bit
    /// to `FlankSums::new(&geometry.contacts_at_phase(phase), …)`.
    #[inline]
    pub fn at_phase(
        geometry: &PairGeometry,
        phase: f64,
        cos_base_helix: f64,
        omega_p: f64,
        omega_w: f64,
    ) -> Self {
        FlankTeeth::at_phase(geometry, phase).sums(cos_base_helix, omega_p, omega_w)
    }
}

/// The teeth in contact on one flank at one mesh position with the parts of the sums of
/// eq. 3.19–3.22 that do not depend on the speeds; [`FlankTeeth::sums`] completes them for
/// any ω_p, ω_w. This is the scalar form of the sums; the equations of motion use the lane
/// form of `physics::lanes` (all flanks at once), tested bit for bit against this one.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlankTeeth {
    /// Teeth in contact (≤ [`MAX_TEETH`]); the arrays are valid up to here.
    count: usize,
    /// ρ_p, ρ_w of each tooth \[m\] and √r_eq [m^{1/2}].
    rho_pinion: [f64; MAX_TEETH],
    rho_wheel: [f64; MAX_TEETH],
    sqrt_req: [f64; MAX_TEETH],
    /// Σ r_eq ρ_p, Σ r_eq ρ_w \[m²\].
    req_rho_p: f64,
    req_rho_w: f64,
    /// Σ r_eq^{3/2} [m^{3/2}].
    req_15: f64,
    /// Σ r_eq \[m\].
    req: f64,
}

impl FlankTeeth {
    /// The teeth at the reduced mesh phase φ of eq. 3.6 (eq. 3.10–3.17, see
    /// [`PairGeometry::contacts`]).
    #[inline]
    pub fn at_phase(geometry: &PairGeometry, phase: f64) -> Self {
        let mut teeth = FlankTeeth::default();
        teeth.set_phase(geometry, phase);
        teeth
    }

    /// Replace the teeth by those at the reduced mesh phase φ (as [`FlankTeeth::at_phase`],
    /// in place).
    #[inline]
    pub fn set_phase(&mut self, geometry: &PairGeometry, phase: f64) {
        self.count = 0;
        self.req_rho_p = 0.0;
        self.req_rho_w = 0.0;
        self.req_15 = 0.0;
        self.req = 0.0;
        geometry.for_each_contact(phase, |tooth| self.push(&tooth));
    }

    /// Replace the teeth by `total` teeth around diagonal position `l_main` with `behind`
    /// teeth behind the considered one (eq. 3.14–3.17, see
    /// [`PairGeometry::for_each_tooth_of`]): the teeth of one mesh position carried on to
    /// another without the counts changing (the jump correction's continued contact set).
    #[inline]
    pub fn set_carried(&mut self, geometry: &PairGeometry, l_main: f64, behind: f64, total: usize) {
        self.clear();
        geometry.for_each_tooth_of(l_main, behind, total, |tooth| self.push(&tooth));
    }

    /// No teeth (the coast flank of the single-film model).
    #[inline]
    pub fn clear(&mut self) {
        self.count = 0;
        self.req_rho_p = 0.0;
        self.req_rho_w = 0.0;
        self.req_15 = 0.0;
        self.req = 0.0;
    }

    /// Number of teeth in contact.
    pub fn count(&self) -> usize {
        self.count
    }

    /// Add one tooth (ignored beyond [`MAX_TEETH`], which the geometry never exceeds).
    #[inline(always)]
    fn push(&mut self, tooth: &ToothContact) {
        let n = self.count;
        if n >= MAX_TEETH {
            return;
        }
        let r = tooth.r_eq;
        let sr = r.sqrt();
        self.rho_pinion[n] = tooth.rho_pinion;
        self.rho_wheel[n] = tooth.rho_wheel;
        self.sqrt_req[n] = sr;
        self.req_rho_p += r * tooth.rho_pinion;
        self.req_rho_w += r * tooth.rho_wheel;
        self.req_15 += r * sr;
        self.req += r;
        self.count = n + 1;
    }

    /// The sums of eq. 3.19–3.22 at pinion and wheel speeds ω_p, ω_w [rad/s] (β_b the base
    /// helix angle). The sign of the sliding velocity u_s = cos β_b (ω_p ρ_p − ω_w ρ_w) is
    /// that of ω_p ρ_p − ω_w ρ_w (cos β_b > 0), so Σ |u_s| √r_eq =
    /// cos β_b (ω_p Σ sign ρ_p √r_eq − ω_w Σ sign ρ_w √r_eq).
    #[inline]
    pub fn sums(&self, cos_base_helix: f64, omega_p: f64, omega_w: f64) -> FlankSums {
        let n = self.count.min(MAX_TEETH);
        let (mut signed_rho_p, mut signed_rho_w) = (0.0, 0.0);
        for ((&rho_p, &rho_w), &sr) in self.rho_pinion[..n]
            .iter()
            .zip(&self.rho_wheel[..n])
            .zip(&self.sqrt_req[..n])
        {
            let sliding = omega_p * rho_p - omega_w * rho_w;
            let signed_sr = if sliding >= 0.0 { sr } else { -sr };
            signed_rho_p += rho_p * signed_sr;
            signed_rho_w += rho_w * signed_sr;
        }
        // eq. 3.19–3.21: u = ½ cos β_b (ω_p ρ_p + ω_w ρ_w); reversed entrainment as |Σ r_eq u|
        // (module doc), its derivatives times the sign.
        let req_u_d_wp = 0.5 * cos_base_helix * self.req_rho_p;
        let req_u_d_ww = 0.5 * cos_base_helix * self.req_rho_w;
        let req_u = omega_p * req_u_d_wp + omega_w * req_u_d_ww;
        let sign = if req_u < 0.0 { -1.0 } else { 1.0 };
        // eq. 3.22.
        let slide_d_wp = cos_base_helix * signed_rho_p;
        let slide_d_ww = -cos_base_helix * signed_rho_w;
        FlankSums {
            req_u: sign * req_u,
            req_u_d_wp: sign * req_u_d_wp,
            req_u_d_ww: sign * req_u_d_ww,
            req_15: self.req_15,
            // Each term is ≥ 0; the sum is clamped against rounding.
            slide: (omega_p * slide_d_wp + omega_w * slide_d_ww).max(0.0),
            slide_d_wp,
            slide_d_ww,
            mean_req: if n > 0 { self.req / n as f64 } else { 0.0 },
        }
    }
}

/// The film reaction of one flank and its partial derivatives.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FilmForce {
    /// Normal reaction W ≥ 0 \[N\], eq. 3.25 summed over the teeth.
    pub force: f64,
    /// Rolling (entraining) part \[N\].
    pub rolling: f64,
    /// Squeeze part \[N\] (0 unless the film closes).
    pub squeeze: f64,
    /// ∂W/∂h [N/m].
    pub d_h: f64,
    /// ∂W/∂(∂h/∂t) [N·s/m].
    pub d_hdot: f64,
    /// ∂W/∂(Σ r_eq u) [N·s/m²]: multiply by FlankSums::req_u_d_w* for the speed derivatives.
    pub d_req_u: f64,
}

impl FilmForce {
    /// Squeeze-to-roll force ratio of eq. 6.1 (the squeeze term over the rolling term of
    /// eq. 3.25; 0 while the film opens).
    pub fn squeeze_to_roll(&self) -> f64 {
        squeeze_to_roll(self.squeeze, self.rolling)
    }
}

/// The film reaction of one flank as the diagnostics keep it: W of eq. 3.25 and its rolling
/// and squeeze parts, without the derivatives of [`FilmForce`] (which only the Jacobian
/// needs; leaving them out of the per-evaluation diagnostics saves their copies).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FlankForce {
    /// Normal reaction W ≥ 0 \[N\], eq. 3.25 summed over the teeth.
    pub force: f64,
    /// Rolling (entraining) part \[N\].
    pub rolling: f64,
    /// Squeeze part \[N\] (0 unless the film closes).
    pub squeeze: f64,
}

impl FlankForce {
    /// Squeeze-to-roll force ratio of eq. 6.1, as [`FilmForce::squeeze_to_roll`].
    pub fn squeeze_to_roll(&self) -> f64 {
        squeeze_to_roll(self.squeeze, self.rolling)
    }
}

/// Eq. 6.1: squeeze over rolling part (0 while the film opens; ∞ for a squeeze without
/// rolling).
fn squeeze_to_roll(squeeze: f64, rolling: f64) -> f64 {
    if rolling > 0.0 {
        squeeze / rolling
    } else if squeeze > 0.0 {
        f64::INFINITY
    } else {
        0.0
    }
}

/// Eq. 3.25 for one flank: film thickness `h` \[m\] (> 0), squeeze velocity `hdot` [m/s] (the
/// squeeze term acts only while hdot < 0), viscosity η0 [Pa·s], contact-line length L \[m\].
#[inline]
pub fn film_force(
    sums: &FlankSums,
    viscosity: f64,
    contact_length: f64,
    h: f64,
    hdot: f64,
) -> FilmForce {
    film_force_with(sums, viscosity, contact_length, h, hdot, true)
}

/// [`film_force`] with a choice of where the squeeze term acts. `closing_only = true` is
/// eq. 3.25 (the film cavitates while it opens, so only a closing film is squeezed);
/// `false` keeps the squeeze term while the film opens too (Reynolds squeeze without
/// cavitation: it then pulls the flanks together, limited by the no-tension clamp). The
/// second is a diagnostic, not the thesis's model: it shows how much of the mean film's
/// lift above the quasi-static equilibrium comes from the one-sided squeeze term.
#[inline]
pub fn film_force_with(
    sums: &FlankSums,
    viscosity: f64,
    contact_length: f64,
    h: f64,
    hdot: f64,
    closing_only: bool,
) -> FilmForce {
    let inverse_sqrt_h = 1.0 / h.sqrt();
    film_force_at(
        sums,
        viscosity,
        contact_length,
        inverse_sqrt_h,
        hdot,
        closing_only,
    )
}

/// [`film_force_with`] (eq. 3.25) from 1/√h of the film thickness h: `inverse_sqrt_h` is
/// `1.0 / h.sqrt()`
/// (one root and one division per flank, shared with the friction of eq. 3.40). 1/h and
/// 1/h^{3/2} are formed from it by multiplication. The evaluation of the equations of motion
/// uses its lane form, `lanes::films_body`, which gives these bits; the jumps of the jump
/// correction, the steady film and the eigen-analysis call it through [`film_force_with`].
#[inline]
pub fn film_force_at(
    sums: &FlankSums,
    viscosity: f64,
    contact_length: f64,
    inverse_sqrt_h: f64,
    hdot: f64,
    closing_only: bool,
) -> FilmForce {
    let le = contact_length * viscosity;
    let inverse_h = inverse_sqrt_h * inverse_sqrt_h;
    // Rolling term: 2 L η0 Σ r_eq u / h.
    let d_rolling_d_requ = 2.0 * le * inverse_h;
    let rolling = d_rolling_d_requ * sums.req_u;
    let d_rolling_d_h = -rolling * inverse_h;
    // Squeeze term: (L η0 r_eq / h) · 3π/√(2h/r_eq) · (−ḣ) = 3π L η0 r_eq^{3/2} (−ḣ) / (√2 h^{3/2}).
    let (squeeze, d_sq_d_h, d_sq_d_hdot) = if hdot < 0.0 || (!closing_only && hdot != 0.0) {
        let c = 3.0 * std::f64::consts::PI / std::f64::consts::SQRT_2
            * le
            * sums.req_15
            * inverse_h
            * inverse_sqrt_h;
        let sq = -c * hdot;
        (sq, -1.5 * sq * inverse_h, -c)
    } else {
        (0.0, 0.0, 0.0)
    };
    let total = rolling + squeeze;
    if total <= 0.0 {
        // Cavitated: no tension (see module doc).
        return FilmForce {
            force: 0.0,
            rolling: rolling.max(0.0),
            squeeze,
            ..FilmForce::default()
        };
    }
    FilmForce {
        force: total,
        rolling,
        squeeze,
        d_h: d_rolling_d_h + d_sq_d_h,
        d_hdot: d_sq_d_hdot,
        d_req_u: d_rolling_d_requ,
    }
}

/// Closed-form equilibrium of a frozen mesh, rolling term only (∂h/∂t = 0, no friction): the
/// drive film h that makes the transverse film torque balance a resisting torque `torque` on
/// the wheel (eq. 3.1 with φ̈_w = 0 and eq. 3.25's rolling term), with the coast film (gap
/// backlash − h) pushing back:
///   g r_w (A/h − A_c/(b − h)) = T,  A = 2 L η0 Σ r_eq u (drive), A_c (coast).
/// Solved as the root in (0, b) of T h (b − h) − g r_w (A (b − h) − A_c h) = 0. `g` is the
/// transverse mapping of eq. 3.26 (cos α_wt cos β_b, `PairGeometry::gap_factor`).
pub fn equilibrium_film(a_drive: f64, a_coast: f64, backlash: f64, g_rw: f64, torque: f64) -> f64 {
    // T h² − (T b + g r_w (A + A_c)) h + g r_w A b = 0 (multiplying out), smaller positive root
    // is the one inside (0, b).
    let qa = torque;
    let qb = -(torque * backlash + g_rw * (a_drive + a_coast));
    let qc = g_rw * a_drive * backlash;
    if qa.abs() < 1e-300 {
        return -qc / qb;
    }
    let disc = (qb * qb - 4.0 * qa * qc).max(0.0);
    // Numerically stable form of the smaller root.
    2.0 * qc / (-qb + disc.sqrt())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::mesh::{ContactSet, ToothContact};

    fn one_tooth(r_eq: f64, rho_p: f64, rho_w: f64) -> ContactSet {
        let mut teeth = [ToothContact::default(); crate::physics::mesh::MAX_TEETH];
        teeth[0] = ToothContact {
            rho_pinion: rho_p,
            rho_wheel: rho_w,
            r_eq,
        };
        ContactSet { count: 1, teeth }
    }

    /// Eq. 3.25 by hand: L = 0.02 m, η = 0.05 Pa·s, r_eq = 5 mm, u = 2 m/s, h = 5 µm:
    /// rolling = 0.02·0.05·0.005·2·2/5e-6 = 4.0 N; with ∂h/∂t = −1 mm/s the squeeze term is
    /// (0.02·0.05·0.005/5e-6)·3π/√(2·5e-6/0.005)·1e-3 = 1.0 · 9.4248/0.044721 · 1e-3 = 0.21075 N.
    #[test]
    fn film_force_matches_hand_calculation() {
        // Choose ρ so that u = ½ cos β_b (ω_p ρ_p + ω_w ρ_w) = 2 m/s with cos β_b = 1.
        let c = one_tooth(0.005, 0.02, 0.02);
        let sums = FlankSums::new(&c, 1.0, 100.0, 100.0);
        assert!((sums.req_u - 0.005 * 2.0).abs() < 1e-15);
        let f = film_force(&sums, 0.05, 0.02, 5e-6, 0.0);
        assert!((f.force - 4.0).abs() < 1e-12, "{f:?}");
        assert_eq!(f.squeeze, 0.0);
        let f = film_force(&sums, 0.05, 0.02, 5e-6, -1e-3);
        assert!((f.squeeze - 0.210744).abs() < 1e-5, "{f:?}");
        // Opening film: no squeeze term (eq. 3.25, second line): exactly the rolling force.
        let f = film_force(&sums, 0.05, 0.02, 5e-6, 1e-3);
        assert_eq!(f.squeeze, 0.0);
        assert_eq!(f.force, film_force(&sums, 0.05, 0.02, 5e-6, 0.0).force);
        assert!((f.force - 4.0).abs() < 1e-12, "{f:?}");
        // Eq. 6.1 gives the same ratio as the force terms: (3π/(2√2)) |ḣ| / (u √(h/r_eq)).
        let f = film_force(&sums, 0.05, 0.02, 5e-6, -1e-3);
        let eq61 = 3.0 * std::f64::consts::PI / (2.0 * std::f64::consts::SQRT_2) * 1e-3
            / (2.0 * (5e-6f64 / 0.005).sqrt());
        assert!((f.squeeze_to_roll() / eq61 - 1.0).abs() < 1e-12);
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let c = one_tooth(0.004, 0.015, 0.025);
        let sums = FlankSums::new(&c, 0.9, 80.0, 60.0);
        let (h, hd) = (3e-6, -2e-3);
        let f = film_force(&sums, 0.05, 0.018, h, hd);
        let e = 1e-12;
        let dh = (film_force(&sums, 0.05, 0.018, h + e, hd).force
            - film_force(&sums, 0.05, 0.018, h - e, hd).force)
            / (2.0 * e);
        assert!((f.d_h / dh - 1.0).abs() < 1e-5, "{} {}", f.d_h, dh);
        let e = 1e-8;
        let dhd = (film_force(&sums, 0.05, 0.018, h, hd + e).force
            - film_force(&sums, 0.05, 0.018, h, hd - e).force)
            / (2.0 * e);
        assert!((f.d_hdot / dhd - 1.0).abs() < 1e-6);
        // Speed derivative through Σ r_eq u.
        let e = 1e-4;
        let s2 = FlankSums::new(&c, 0.9, 80.0, 60.0 + e);
        let s1 = FlankSums::new(&c, 0.9, 80.0, 60.0 - e);
        let dw = (film_force(&s2, 0.05, 0.018, h, hd).force
            - film_force(&s1, 0.05, 0.018, h, hd).force)
            / (2.0 * e);
        assert!((f.d_req_u * sums.req_u_d_ww / dw - 1.0).abs() < 1e-6);
    }

    /// The flank sums (accumulated once per mesh position, completed per speed) equal the
    /// per-tooth sums of eq. 3.19–3.22 written out directly, also when the teeth slide in
    /// both directions (before and after the pitch point) and for reversed speeds; and
    /// `FlankSums::new` of a contact set equals `FlankTeeth::sums` of the same teeth.
    #[test]
    fn flank_sums_equal_the_per_tooth_sums() {
        let teeth = [
            (0.004, 0.010, 0.030),
            (0.005, 0.018, 0.022),
            (0.0045, 0.026, 0.014),
            (0.003, 0.034, 0.006),
        ];
        let mut slots = [ToothContact::default(); MAX_TEETH];
        for (slot, &(r_eq, rho_p, rho_w)) in slots.iter_mut().zip(&teeth) {
            *slot = ToothContact {
                rho_pinion: rho_p,
                rho_wheel: rho_w,
                r_eq,
            };
        }
        let set = ContactSet {
            count: teeth.len(),
            teeth: slots,
        };
        let cos_bb = 0.93;
        for (wp, ww) in [(85.0, 80.0), (85.0, 23.0), (-40.0, -35.0), (0.0, 12.0)] {
            let s = FlankSums::new(&set, cos_bb, wp, ww);
            let (mut req_u, mut slide, mut slide_d_wp, mut req_15) = (0.0, 0.0, 0.0, 0.0);
            let (mut req_rho_p, mut req_rho_w) = (0.0, 0.0);
            for &(r, rp, rw) in &teeth {
                req_u += r * 0.5 * cos_bb * (wp * rp + ww * rw);
                req_rho_p += r * rp;
                req_rho_w += r * rw;
                let us: f64 = cos_bb * (wp * rp - ww * rw);
                slide += us.abs() * r.sqrt();
                slide_d_wp += us.signum() * cos_bb * rp * r.sqrt();
                req_15 += r.powf(1.5);
            }
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-6);
            // Reversed entrainment (wp, ww < 0): |Σ r_eq u|, its derivatives negated.
            let sign = if req_u < 0.0 { -1.0 } else { 1.0 };
            assert!(close(s.req_u, req_u.abs()), "{} vs {req_u}", s.req_u);
            assert!(close(s.req_u_d_wp, sign * 0.5 * cos_bb * req_rho_p));
            assert!(close(s.req_u_d_ww, sign * 0.5 * cos_bb * req_rho_w));
            assert!(close(s.slide, slide), "{} vs {slide}", s.slide);
            assert!(
                close(s.slide_d_wp, slide_d_wp),
                "{} vs {slide_d_wp}",
                s.slide_d_wp
            );
            assert!(close(s.req_15, req_15));
            assert!(close(s.mean_req, 0.004125));
            let mut flank = FlankTeeth::default();
            for tooth in &set.teeth[..set.count] {
                flank.push(tooth);
            }
            assert_eq!(flank.count(), 4);
            assert_eq!(flank.sums(cos_bb, wp, ww), s);
        }
    }

    /// Reversed entrainment carries the film as forward entrainment does (module doc): the
    /// same rolling force, the same stiffness ∂W/∂h, and ∂W/∂ω of the opposite sign (a faster
    /// backward turn is a larger |u|). Before, the rolling part came out negative and the
    /// film carried nothing: 0 N here against 3.24 N forwards.
    #[test]
    fn reversed_entrainment_carries_the_film() {
        let c = one_tooth(0.004, 0.015, 0.025);
        let forward = FlankSums::new(&c, 1.0, 80.0, 60.0);
        let backward = FlankSums::new(&c, 1.0, -80.0, -60.0);
        // Eq. 3.25's rolling term by hand: 2 L η r_eq u / h, u = ½ (80 · 0.015 + 60 · 0.025).
        let by_hand = 2.0 * 0.018 * 0.05 * 0.004 * 0.5 * (80.0 * 0.015 + 60.0 * 0.025) / 3e-6;
        let (f, b) = (
            film_force(&forward, 0.05, 0.018, 3e-6, 0.0),
            film_force(&backward, 0.05, 0.018, 3e-6, 0.0),
        );
        assert!(
            (f.force / by_hand - 1.0).abs() < 1e-12,
            "{f:?} against {by_hand}"
        );
        assert_eq!(b.force, f.force);
        assert_eq!(b.d_h, f.d_h);
        assert_eq!(backward.req_u_d_wp, -forward.req_u_d_wp);
        assert_eq!(backward.req_u_d_ww, -forward.req_u_d_ww);
    }

    /// A film cannot carry tension: where the squeeze term also acts on an opening film
    /// (`closing_only = false`, the diagnostic that keeps it there) and outweighs the rolling
    /// term, the force is 0, not negative.
    #[test]
    fn no_tension() {
        let c = one_tooth(0.004, 0.015, 0.025);
        let sums = FlankSums::new(&c, 1.0, 80.0, 60.0);
        let opening = film_force_with(&sums, 0.05, 0.018, 3e-6, 1.0, false);
        assert!(
            opening.rolling > 0.0 && opening.squeeze < -opening.rolling,
            "{opening:?}"
        );
        assert_eq!(opening.force, 0.0);
    }

    #[test]
    fn equilibrium_balances() {
        let (a, ac, b, g, t) = (2e-8, 1.5e-8, 100e-6, 0.05, 0.02);
        let h = equilibrium_film(a, ac, b, g, t);
        assert!(h > 0.0 && h < b);
        let resid = g * (a / h - ac / (b - h)) - t;
        assert!(resid.abs() < 1e-12 * t.max(1.0), "{resid}");
    }
}
