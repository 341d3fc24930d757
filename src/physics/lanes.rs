//! The per-flank work of [`crate::physics::dynamics::Dynamics::evaluate`] as
//! structure-of-arrays loops across the 14 flanks (7 pairs × drive/coast, padded to 16 lanes),
//! so that the compiler vectorises them: the contact geometry of eq. 3.10–3.17 of all flanks
//! at once (lanes = flanks, a loop over the tooth slots), the sums of eq. 3.19–3.22, and the
//! film forces of eq. 3.25 and friction of eq. 3.40 ([`films_body`]).
//!
//! Bit for bit: every lane performs exactly the floating-point operations of the scalar code
//! ([`PairGeometry::for_each_contact`], `FlankTeeth::push`, `FlankTeeth::sums` and
//! `film_force_at` in `physics::film`) in the same order (the friction of [`films_body`] has
//! no scalar twin: it is tested against eq. 3.40 written out); teeth slots beyond a lane's count are computed but
//! selected away (stored as 0, adding +0, which changes no sum that starts from +0). The
//! kernels are `#[inline(always)]` into `Dynamics::evaluate`, which is compiled twice,
//! portable and with AVX2 (selected at run time); no FMA, so both give the same bits (Rust
//! never contracts `a * b + c` by itself).
//!
//! [`PairGeometry::for_each_contact`]: crate::physics::mesh::PairGeometry::for_each_contact

#[cfg(test)]
use super::film::FlankSums;
use super::film::{FilmForce, FlankForce};
use super::mesh::{ContactConstants, MAX_TEETH};

/// Lanes: flank 2i is the drive flank of pair i, 2i + 1 its coast flank; 14 and 15 are padding.
pub const LANES: usize = 16;

/// One value per lane.
pub type Lanes = [f64; LANES];

/// [`ContactConstants`] per lane.
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneConstants {
    pub phase_to_diagonal: Lanes,
    pub inverse_diagonal_pitch: Lanes,
    pub diagonal_length: Lanes,
    pub diagonal_pitch: Lanes,
    pub sin_gamma: Lanes,
    pub path_end: Lanes,
    pub wheel_path: Lanes,
    pub action_length: Lanes,
    pub inverse_action_cos_base_helix: Lanes,
    pub cos_base_helix: Lanes,
    pub contact_line_length: Lanes,
    /// 1 where the pair's pinion is coordinate 0 (the reverse pinion, one body with the 1st
    /// wheel), 0 where it is the input shaft.
    pub pinion_is_first_wheel: Lanes,
}

impl LaneConstants {
    /// Set lane `l` from one pair's constants.
    #[inline]
    pub fn set(&mut self, l: usize, c: &ContactConstants) {
        self.phase_to_diagonal[l] = c.phase_to_diagonal;
        self.inverse_diagonal_pitch[l] = c.inverse_diagonal_pitch;
        self.diagonal_length[l] = c.diagonal_length;
        self.diagonal_pitch[l] = c.diagonal_pitch;
        self.sin_gamma[l] = c.sin_gamma;
        self.path_end[l] = c.path_end;
        self.wheel_path[l] = c.wheel_path;
        self.action_length[l] = c.action_length;
        self.inverse_action_cos_base_helix[l] = c.inverse_action_cos_base_helix;
        self.cos_base_helix[l] = c.cos_base_helix;
        self.contact_line_length[l] = c.contact_line_length;
    }
}

/// The teeth in contact of every flank (the lane form of `FlankTeeth`): slot k of lane l is
/// valid when k < `count[l]`, and holds 0 beyond.
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneTeeth {
    /// Teeth in contact (a whole number, as f64).
    pub count: Lanes,
    /// At least the largest count (slots from here on hold 0 in every lane).
    pub slots: usize,
    pub rho_pinion: [Lanes; MAX_TEETH],
    pub rho_wheel: [Lanes; MAX_TEETH],
    pub sqrt_req: [Lanes; MAX_TEETH],
    /// Σ r_eq ρ_p, Σ r_eq ρ_w, Σ r_eq^{3/2}, Σ r_eq.
    pub req_rho_p: Lanes,
    pub req_rho_w: Lanes,
    pub req_15: Lanes,
    pub req: Lanes,
}

/// [`FlankSums`](super::film::FlankSums) per lane (without its mean r_eq).
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneSums {
    pub req_u: Lanes,
    pub req_u_d_wp: Lanes,
    pub req_u_d_ww: Lanes,
    pub req_15: Lanes,
    pub slide: Lanes,
    pub slide_d_wp: Lanes,
    pub slide_d_ww: Lanes,
}

impl LaneSums {
    /// The sums of lane `l`, with the mean r_eq of [`FlankSums`] from the teeth `t` the sums
    /// were formed from (the evaluation never reads it, so the lanes do not form it; the
    /// tests compare every field with the scalar sums).
    #[cfg(test)]
    pub fn get(&self, l: usize, t: &LaneTeeth) -> FlankSums {
        let n = t.count[l];
        let mean = t.req[l] / n;
        FlankSums {
            req_u: self.req_u[l],
            req_u_d_wp: self.req_u_d_wp[l],
            req_u_d_ww: self.req_u_d_ww[l],
            req_15: self.req_15[l],
            slide: self.slide[l],
            slide_d_wp: self.slide_d_wp[l],
            slide_d_ww: self.slide_d_ww[l],
            mean_req: if n > 0.0 { mean } else { 0.0 },
        }
    }
}

/// `floor_at_least_zero` of `physics::mesh` without the integer conversion (which has no
/// vector form before AVX-512): ⌊x⌋ for x ≥ 0 (−0 gives +0) by rounding with 2⁵², x itself
/// from 2⁵² on (whole already, and +∞), 0 for x < 0 and NaN. Exact, so equal to the
/// scalar function for every x.
#[inline(always)]
fn floor_at_least_zero(x: f64) -> f64 {
    const TWO52: f64 = 4_503_599_627_370_496.0;
    let t = (x + TWO52) - TWO52; // x rounded to a whole number (0 ≤ x < 2⁵²)
    let t = if t > x { t - 1.0 } else { t };
    let r = if x < TWO52 { t } else { x };
    if x >= 0.0 {
        r
    } else {
        0.0
    }
}

/// The largest of non-negative lanes (NaN-free), as a short tree.
#[inline(always)]
fn lanes_max(x: &Lanes) -> f64 {
    let mut m = [0.0; 4];
    for c in 0..LANES / 4 {
        for j in 0..4 {
            let y = x[4 * c + j];
            m[j] = if y > m[j] { y } else { m[j] };
        }
    }
    let a = if m[1] > m[0] { m[1] } else { m[0] };
    let b = if m[3] > m[2] { m[3] } else { m[2] };
    if b > a {
        b
    } else {
        a
    }
}

/// One tooth of lane `l` at diagonal position `diagonal` (eq. 3.14): the transverse radii of
/// curvature ρ_p, ρ_w (eq. 3.15, transverse as in `PairGeometry::contacts`), r_eq (eq. 3.17)
/// and √r_eq — the operations of `PairGeometry::for_each_contact` and `FlankTeeth::push`.
#[inline(always)]
fn tooth(c: &LaneConstants, l: usize, diagonal: f64) -> (f64, f64, f64, f64) {
    // Clamped to the path of contact [0, Z_act].
    let mut position = diagonal * c.sin_gamma[l];
    if position < 0.0 {
        position = 0.0;
    }
    if position > c.path_end[l] {
        position = c.path_end[l];
    }
    let rho_wheel = c.wheel_path[l] - position;
    let rho_pinion = c.action_length[l] - rho_wheel;
    let r = rho_pinion * rho_wheel * c.inverse_action_cos_base_helix[l];
    (rho_pinion, rho_wheel, r, r.sqrt())
}

/// Eq. 3.10–3.17 (the body of `PairGeometry::for_each_contact` and `FlankTeeth::push`) for
/// every lane at reduced phases `phase` (lanes without a pair: anything).
#[inline(always)]
pub fn contacts_body(c: &LaneConstants, phase: &Lanes, t: &mut LaneTeeth) {
    let mut l_main = [0.0; LANES];
    let mut offset = [0.0; LANES];
    let mut total = [0.0; LANES];
    for l in 0..LANES {
        let lm = phase[l] * c.phase_to_diagonal[l];
        let ip = c.inverse_diagonal_pitch[l];
        let behind = floor_at_least_zero(lm * ip);
        let in_front = floor_at_least_zero((c.diagonal_length[l] - lm) * ip);
        // ((behind + in_front).min(6) as i64 + 1).min(6): whole numbers, so exact as f64.
        let n = (behind + in_front).min(MAX_TEETH as f64) + 1.0;
        total[l] = n.min(MAX_TEETH as f64);
        l_main[l] = lm;
        offset[l] = -behind;
    }
    let slots = (lanes_max(&total) as usize).min(MAX_TEETH);
    let mut req_rho_p = [0.0; LANES];
    let mut req_rho_w = [0.0; LANES];
    let mut req_15 = [0.0; LANES];
    let mut req = [0.0; LANES];
    for k in 0..slots {
        let slot = k as f64;
        for l in 0..LANES {
            let diagonal = l_main[l] + offset[l] * c.diagonal_pitch[l];
            offset[l] += 1.0;
            let (rho_pinion, rho_wheel, r, sr) = tooth(c, l, diagonal);
            // Dead slots hold 0 (see `sums_body`) and add +0 · 0 = +0, which changes no sum
            // (a sum from +0 is never −0).
            let live = slot < total[l];
            let rho_pinion = if live { rho_pinion } else { 0.0 };
            let rho_wheel = if live { rho_wheel } else { 0.0 };
            let r = if live { r } else { 0.0 };
            let sr = if live { sr } else { 0.0 };
            req_rho_p[l] += r * rho_pinion;
            req_rho_w[l] += r * rho_wheel;
            req_15[l] += r * sr;
            req[l] += r;
            t.rho_pinion[k][l] = rho_pinion;
            t.rho_wheel[k][l] = rho_wheel;
            t.sqrt_req[k][l] = sr;
        }
    }
    for k in slots..MAX_TEETH {
        t.rho_pinion[k] = [0.0; LANES];
        t.rho_wheel[k] = [0.0; LANES];
        t.sqrt_req[k] = [0.0; LANES];
    }
    t.count = total;
    t.slots = slots;
    t.req_rho_p = req_rho_p;
    t.req_rho_w = req_rho_w;
    t.req_15 = req_15;
    t.req = req;
}

/// `FlankTeeth::sums` for every lane at speeds ω_p, ω_w. Slots beyond a lane's count hold 0
/// (see `contacts_body`, `contacts_one`; initially all 0): their terms are ±0, which
/// change no sum (a sum from +0 is never −0), so no mask is needed.
/// The speeds: ω_p = q̇_0 or the input speed `w_in` (see
/// [`LaneConstants::pinion_is_first_wheel`]), ω_w = q̇_i for the lanes of pair i (`v`: the
/// first eight coordinates; the padding lanes read q̇_7).
#[inline(always)]
pub fn sums_body(c: &LaneConstants, t: &LaneTeeth, w_in: f64, v: &[f64; 8], s: &mut LaneSums) {
    // Built in registers from v and w_in (not stored lane by lane first: a vector load of
    // narrower stores just made cannot be forwarded and stalls).
    let mut wp = [0.0; LANES];
    let mut ww = [0.0; LANES];
    for l in 0..LANES {
        ww[l] = v[l / 2];
        wp[l] = if c.pinion_is_first_wheel[l] != 0.0 {
            v[0]
        } else {
            w_in
        };
    }
    let cos_bb = &c.cos_base_helix;
    let mut sp = [0.0; LANES];
    let mut sw = [0.0; LANES];
    for k in 0..t.slots.min(MAX_TEETH) {
        for l in 0..LANES {
            let rho_p = t.rho_pinion[k][l];
            let rho_w = t.rho_wheel[k][l];
            let sr = t.sqrt_req[k][l];
            let sliding = wp[l] * rho_p - ww[l] * rho_w;
            let signed_sr = if sliding >= 0.0 { sr } else { -sr };
            sp[l] += rho_p * signed_sr;
            sw[l] += rho_w * signed_sr;
        }
    }
    for l in 0..LANES {
        let cb = cos_bb[l];
        let req_u_d_wp = 0.5 * cb * t.req_rho_p[l];
        let req_u_d_ww = 0.5 * cb * t.req_rho_w[l];
        let slide_d_wp = cb * sp[l];
        let slide_d_ww = -cb * sw[l];
        // Reversed entrainment carries the film as forward entrainment does (README
        // departure 10): |Σ r_eq u| and its derivatives times the sign (1 forward, so the
        // forward bits are unchanged).
        let req_u = wp[l] * req_u_d_wp + ww[l] * req_u_d_ww;
        let sign = if req_u < 0.0 { -1.0 } else { 1.0 };
        s.req_u[l] = sign * req_u;
        s.req_u_d_wp[l] = sign * req_u_d_wp;
        s.req_u_d_ww[l] = sign * req_u_d_ww;
        s.req_15[l] = t.req_15[l];
        s.slide[l] = (wp[l] * slide_d_wp + ww[l] * slide_d_ww).max(0.0);
        s.slide_d_wp[l] = slide_d_wp;
        s.slide_d_ww[l] = slide_d_ww;
    }
}

/// [`contacts_body`] for lane `l` alone (live slots only): the same operations.
#[inline]
pub fn contacts_one(c: &LaneConstants, l: usize, phase: f64, t: &mut LaneTeeth) {
    let lm = phase * c.phase_to_diagonal[l];
    let ip = c.inverse_diagonal_pitch[l];
    let behind = floor_at_least_zero(lm * ip);
    let in_front = floor_at_least_zero((c.diagonal_length[l] - lm) * ip);
    let total = ((behind + in_front).min(MAX_TEETH as f64) + 1.0).min(MAX_TEETH as f64);
    let mut offset = -behind;
    let (mut req_rho_p, mut req_rho_w, mut req_15, mut req) = (0.0, 0.0, 0.0, 0.0);
    for k in 0..(total as usize).min(MAX_TEETH) {
        let diagonal = lm + offset * c.diagonal_pitch[l];
        offset += 1.0;
        let (rho_pinion, rho_wheel, r, sr) = tooth(c, l, diagonal);
        req_rho_p += r * rho_pinion;
        req_rho_w += r * rho_wheel;
        req_15 += r * sr;
        req += r;
        t.rho_pinion[k][l] = rho_pinion;
        t.rho_wheel[k][l] = rho_wheel;
        t.sqrt_req[k][l] = sr;
    }
    for k in (total as usize).min(MAX_TEETH)..MAX_TEETH {
        t.rho_pinion[k][l] = 0.0;
        t.rho_wheel[k][l] = 0.0;
        t.sqrt_req[k][l] = 0.0;
    }
    t.count[l] = total;
    t.slots = t.slots.max((total as usize).min(MAX_TEETH));
    t.req_rho_p[l] = req_rho_p;
    t.req_rho_w[l] = req_rho_w;
    t.req_15[l] = req_15;
    t.req[l] = req;
}

/// The film reaction of eq. 3.25 and the flank friction of eq. 3.40 of every lane, with their
/// partial derivatives (the film part is the lane form of `film_force_at`).
#[derive(Debug, Clone, Copy, Default)]
pub struct LaneFilms {
    /// `FilmForce` per lane: W, its rolling and squeeze parts, ∂W/∂h, ∂W/∂ḣ, ∂W/∂(Σ r_eq u).
    pub force: Lanes,
    pub rolling: Lanes,
    pub squeeze: Lanes,
    pub d_h: Lanes,
    pub d_hdot: Lanes,
    pub d_req_u: Lanes,
    /// Friction F = π η0 L Σ |u_s| √r_eq / √(2h) of eq. 3.40 \[N\], ∂F/∂h = −F/(2h) and
    /// ∂F/∂ω_p, ∂F/∂ω_w.
    pub friction: Lanes,
    pub friction_d_h: Lanes,
    pub friction_d_wp: Lanes,
    pub friction_d_ww: Lanes,
}

impl LaneFilms {
    /// W and its rolling and squeeze parts of lane `l` (the diagnostics' share of
    /// [`LaneFilms::get`]).
    #[inline]
    pub fn flank(&self, l: usize) -> FlankForce {
        FlankForce {
            force: self.force[l],
            rolling: self.rolling[l],
            squeeze: self.squeeze[l],
        }
    }

    /// The film reaction of lane `l` (as `film_force_at` gives it).
    #[inline]
    pub fn get(&self, l: usize) -> FilmForce {
        FilmForce {
            force: self.force[l],
            rolling: self.rolling[l],
            squeeze: self.squeeze[l],
            d_h: self.d_h[l],
            d_hdot: self.d_hdot[l],
            d_req_u: self.d_req_u[l],
        }
    }
}

/// 3π/√2 of the squeeze term of eq. 3.25, formed as `film_force_at` forms it.
const SQUEEZE_FACTOR: f64 = 3.0 * std::f64::consts::PI / std::f64::consts::SQRT_2;

/// Eq. 3.25 and 3.40 for every lane: contact-line lengths L from `c`, viscosity η0,
/// `inverse_sqrt_h` = 1/√h, `hdot` = ∂h/∂t, `closing_only` as in `film_force_at`. The film
/// part performs exactly the operations of `film_force_at` (its branches as selections), so
/// each lane equals it bit for bit. `DERIVATIVES`: also the partial derivatives (`d_h`,
/// `d_hdot`, `d_req_u`, `friction_d_*`), which only an evaluation with the Jacobian reads;
/// without, those fields keep what they held (the force, its parts and the friction are the
/// same bits either way).
#[inline(always)]
pub fn films_body<const DERIVATIVES: bool>(
    c: &LaneConstants,
    s: &LaneSums,
    viscosity: f64,
    inverse_sqrt_h: &Lanes,
    hdot: &Lanes,
    closing_only: bool,
    out: &mut LaneFilms,
) {
    let friction_per_length = std::f64::consts::PI * viscosity;
    for l in 0..LANES {
        let length = c.contact_line_length[l];
        // L η0 as `film_force_at` forms it.
        let le = length * viscosity;
        let ish = inverse_sqrt_h[l];
        let hd = hdot[l];
        let inverse_h = ish * ish;
        // Rolling term: 2 L η0 Σ r_eq u / h.
        let d_rolling_d_requ = 2.0 * le * inverse_h;
        let rolling = d_rolling_d_requ * s.req_u[l];
        let d_rolling_d_h = -rolling * inverse_h;
        // Squeeze term: 3π L η0 r_eq^{3/2} (−ḣ) / (√2 h^{3/2}), while the film closes.
        let c = SQUEEZE_FACTOR * le * s.req_15[l] * inverse_h * ish;
        let sq = -c * hd;
        let squeezing = hd < 0.0 || (!closing_only && hd != 0.0);
        let squeeze = if squeezing { sq } else { 0.0 };
        let d_sq_d_h = if squeezing {
            -1.5 * sq * inverse_h
        } else {
            0.0
        };
        let d_sq_d_hdot = if squeezing { -c } else { 0.0 };
        let total = rolling + squeeze;
        // Cavitated (total ≤ 0): no tension. Written as "not ≤ 0" so that a NaN total is
        // carried, as in `film_force_at` (the evaluation then rejects the state).
        let carried = total > 0.0 || total.is_nan();
        out.force[l] = if carried { total } else { 0.0 };
        out.rolling[l] = if carried { rolling } else { rolling.max(0.0) };
        out.squeeze[l] = squeeze;
        if DERIVATIVES {
            out.d_h[l] = if carried {
                d_rolling_d_h + d_sq_d_h
            } else {
                0.0
            };
            out.d_hdot[l] = if carried { d_sq_d_hdot } else { 0.0 };
            out.d_req_u[l] = if carried { d_rolling_d_requ } else { 0.0 };
        }
        // Friction, eq. 3.40, F = π η0 L Σ|u_s|√r_eq / √(2h), with 1/√(2h) = (1/√h)/√2;
        // ∂F/∂h = −F/(2h).
        let kf = friction_per_length * length;
        let inverse_sqrt_2h = ish * std::f64::consts::FRAC_1_SQRT_2;
        let friction = kf * s.slide[l] * inverse_sqrt_2h;
        out.friction[l] = friction;
        if DERIVATIVES {
            out.friction_d_h[l] = -friction * inverse_sqrt_2h * inverse_sqrt_2h;
            out.friction_d_wp[l] = kf * s.slide_d_wp[l] * inverse_sqrt_2h;
            out.friction_d_ww[l] = kf * s.slide_d_ww[l] * inverse_sqrt_2h;
        }
    }
}

/// [`films_body`] with its partial derivatives if `derivatives` (an evaluation with the
/// Jacobian), else without.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn films_with(
    derivatives: bool,
    c: &LaneConstants,
    s: &LaneSums,
    viscosity: f64,
    inverse_sqrt_h: &Lanes,
    hdot: &Lanes,
    closing_only: bool,
    out: &mut LaneFilms,
) {
    if derivatives {
        films_body::<true>(c, s, viscosity, inverse_sqrt_h, hdot, closing_only, out);
    } else {
        films_body::<false>(c, s, viscosity, inverse_sqrt_h, hdot, closing_only, out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::physics::film::FlankTeeth;
    use crate::simulation::{Config, PAIRS};
    use crate::Simulation;

    fn sums_bits(s: &FlankSums) -> [u64; 8] {
        [
            s.req_u,
            s.req_u_d_wp,
            s.req_u_d_ww,
            s.req_15,
            s.slide,
            s.slide_d_wp,
            s.slide_d_ww,
            s.mean_req,
        ]
        .map(f64::to_bits)
    }

    /// The lane kernels give, bit for bit, the scalar `FlankTeeth::at_phase(..).sums(..)` of
    /// `physics::film` (which the rest of the model and its tests use) for every pair of the
    /// reference transaxle, at phases across the whole mesh cycle (the ends included), on the
    /// batched path (all flanks at once) and the one-lane path, for pinion and wheel speeds
    /// around the idle case (which flip the signs of the sliding velocities of eq. 3.22).
    #[test]
    fn lane_kernels_equal_the_scalar_flank_sums_bit_for_bit() {
        let sim = Simulation::new(Config::reference().unwrap()).unwrap();
        let pairs = &sim.dynamics().pairs;
        let mut constants = LaneConstants::default();
        for (i, p) in pairs.iter().enumerate() {
            let c = p.geometry.contact_constants();
            constants.set(2 * i, &c);
            constants.set(2 * i + 1, &c);
        }
        let samples = 997; // not a divisor of any tooth count: phases off the pattern
        let mut compared = 0;
        for k in 0..=samples {
            let fraction = k as f64 / samples as f64;
            let mut phase = [0.0; LANES];
            for (i, p) in pairs.iter().enumerate() {
                let cycle = p.geometry.pinion_mesh_angle;
                // Drive at the fraction, coast at its mirror; the last sample is just below
                // the cycle.
                phase[2 * i] = (fraction * cycle).min(cycle * (1.0 - f64::EPSILON));
                phase[2 * i + 1] = ((1.0 - fraction) * cycle).min(cycle * (1.0 - f64::EPSILON));
            }
            let mut batched = LaneTeeth::default();
            contacts_body(&constants, &phase, &mut batched);
            let mut one = LaneTeeth::default();
            for (l, &ph) in phase.iter().enumerate().take(2 * PAIRS) {
                contacts_one(&constants, l, ph, &mut one);
            }
            for (w_in, scale) in [(84.8, 1.0), (84.8, 1.02), (84.8, 0.97), (-30.0, 1.0)] {
                let v: [f64; 8] = std::array::from_fn(|i| {
                    if i < PAIRS {
                        w_in * pairs[i].geometry.ratio() * scale
                    } else {
                        0.0
                    }
                });
                let mut from_batch = LaneSums::default();
                sums_body(&constants, &batched, w_in, &v, &mut from_batch);
                let mut from_one = LaneSums::default();
                sums_body(&constants, &one, w_in, &v, &mut from_one);
                for (i, p) in pairs.iter().enumerate() {
                    // The reference pinion is the input shaft for every lane here
                    // (`pinion_is_first_wheel` = 0).
                    let g = &p.geometry;
                    for l in [2 * i, 2 * i + 1] {
                        let scalar =
                            FlankTeeth::at_phase(g, phase[l]).sums(g.cos_base_helix(), w_in, v[i]);
                        let expected = sums_bits(&scalar);
                        assert_eq!(
                            sums_bits(&from_batch.get(l, &batched)),
                            expected,
                            "pair {i} lane {l} phase {}",
                            phase[l]
                        );
                        assert_eq!(
                            sums_bits(&from_one.get(l, &one)),
                            expected,
                            "pair {i} lane {l} (one lane)"
                        );
                        compared += 1;
                    }
                }
            }
        }
        assert_eq!(compared, (samples + 1) * 4 * 2 * PAIRS);
    }

    /// The lane film forces equal `film_force_at` (eq. 3.25) bit for bit, on every branch:
    /// closing, opening and still films, with and without the squeeze of an opening film,
    /// carried and cavitated (negative entraining sums); the friction lanes equal eq. 3.40
    /// written out (F = π η0 L Σ|u_s|√r_eq / √(2h), ∂F/∂h = −F/(2h)) to rounding.
    #[test]
    fn lane_films_equal_the_scalar_film_force_bit_for_bit() {
        use crate::physics::film::film_force_at;
        let eta = 0.012;
        let length = 0.0185;
        let (mut compared, mut cavitated, mut squeezed, mut pulled) = (0, 0, 0, 0);
        let mut non_finite = 0;
        for closing_only in [true, false] {
            for round in 0..40 {
                let mut sums = LaneSums::default();
                let mut h = [0.0; LANES];
                let mut hdot = [0.0; LANES];
                for l in 0..LANES {
                    let x = (round * LANES + l) as f64;
                    // Entraining sums of both signs (cavitation when negative and not
                    // outweighed by the squeeze), film 0.2–40 µm, squeeze rates of both signs
                    // and exactly 0.
                    sums.req_u[l] = 1e-4 * ((0.37 * x).sin() + 0.3);
                    sums.req_15[l] = 1e-5 * (1.1 + (0.71 * x).cos());
                    sums.slide[l] = 1e-4 * (1.0 + (0.13 * x).sin()).abs();
                    sums.slide_d_wp[l] = 2e-6 * (0.29 * x).cos();
                    sums.slide_d_ww[l] = -3e-6 * (0.41 * x).sin();
                    h[l] = 2e-7 + 4e-5 * (0.5 + 0.5 * (0.23 * x).sin());
                    hdot[l] = if l % 5 == 0 {
                        0.0
                    } else {
                        1e-3 * (0.57 * x).sin()
                    };
                }
                let special = round == 0;
                if special {
                    // Non-finite inputs: a NaN total is carried (not cavitated) on both paths.
                    sums.req_u[0] = f64::NAN;
                    hdot[1] = f64::NAN;
                    (sums.req_15[2], hdot[2]) = (0.0, f64::NEG_INFINITY);
                    hdot[3] = f64::NEG_INFINITY;
                    sums.req_u[4] = f64::INFINITY;
                    sums.req_u[6] = f64::NEG_INFINITY;
                }
                let inverse_sqrt_h = h.map(|h| 1.0 / h.sqrt());
                let constants = LaneConstants {
                    contact_line_length: [length; LANES],
                    ..LaneConstants::default()
                };
                let kf = [std::f64::consts::PI * eta * length; LANES];
                let [mut films, mut forces_only] = [LaneFilms::default(); 2];
                // With the derivatives, and without: the same forces, parts and friction, bit
                // for bit.
                for (derivatives, out) in [(true, &mut films), (false, &mut forces_only)] {
                    films_with(
                        derivatives,
                        &constants,
                        &sums,
                        eta,
                        &inverse_sqrt_h,
                        &hdot,
                        closing_only,
                        out,
                    );
                }
                for (a, b) in [
                    (films.force, forces_only.force),
                    (films.rolling, forces_only.rolling),
                    (films.squeeze, forces_only.squeeze),
                    (films.friction, forces_only.friction),
                ] {
                    assert_eq!(a.map(f64::to_bits), b.map(f64::to_bits));
                }
                for l in 0..LANES {
                    let f = film_force_at(
                        &sums.get(l, &LaneTeeth::default()),
                        eta,
                        length,
                        inverse_sqrt_h[l],
                        hdot[l],
                        closing_only,
                    );
                    let lane = [
                        films.force[l],
                        films.rolling[l],
                        films.squeeze[l],
                        films.d_h[l],
                        films.d_hdot[l],
                        films.d_req_u[l],
                    ];
                    let scalar = [f.force, f.rolling, f.squeeze, f.d_h, f.d_hdot, f.d_req_u];
                    // Bits, with any NaN equal to any NaN.
                    let bits = |x: [f64; 6]| x.map(|v| if v.is_nan() { 1 } else { v.to_bits() });
                    assert_eq!(
                        bits(lane),
                        bits(scalar),
                        "lane {l} round {round} closing_only {closing_only}"
                    );
                    compared += 1;
                    non_finite += usize::from(scalar.iter().any(|v| !v.is_finite()));
                    if special && l < 7 {
                        continue; // the friction check below is for finite inputs
                    }
                    let friction = kf[l] * sums.slide[l] / (2.0 * h[l]).sqrt();
                    let close = |a: f64, b: f64| (a - b).abs() <= 1e-14 * b.abs().max(1e-300);
                    assert!(close(films.friction[l], friction), "friction lane {l}");
                    assert!(
                        close(films.friction_d_h[l], -friction / (2.0 * h[l])),
                        "∂F/∂h lane {l}"
                    );
                    assert!(close(
                        films.friction_d_wp[l],
                        kf[l] * sums.slide_d_wp[l] / (2.0 * h[l]).sqrt()
                    ));
                    assert!(close(
                        films.friction_d_ww[l],
                        kf[l] * sums.slide_d_ww[l] / (2.0 * h[l]).sqrt()
                    ));
                    cavitated += usize::from(f.force == 0.0);
                    squeezed += usize::from(f.squeeze > 0.0);
                    pulled += usize::from(f.squeeze < 0.0);
                }
            }
        }
        assert_eq!(compared, 2 * 40 * LANES);
        // Every branch taken: cavitated films, closing films squeezed, opening films pulled
        // (only without `closing_only`).
        assert!(
            cavitated > 20 && squeezed > 100 && pulled > 50,
            "{cavitated} {squeezed} {pulled}"
        );
        assert!(non_finite >= 8, "non-finite cases exercised: {non_finite}");
    }

    /// The floor of the lanes equals the scalar one for the values that matter and the edges.
    #[test]
    fn lane_floor_is_exact() {
        for x in [
            0.0,
            -0.0,
            0.4,
            0.5,
            0.999_999_999_999_9,
            1.0,
            1.5,
            2.5,
            3.5,
            7.0 - 1e-15,
            1e15 + 0.5,
            4.0e15,
            4_503_599_627_370_495.5,
            4_503_599_627_370_496.0,
            1e300,
            f64::INFINITY,
            -1.0,
            -1e-300,
            f64::NAN,
        ] {
            let expected = if x.is_nan() { 0.0 } else { x.floor().max(0.0) };
            assert_eq!(
                floor_at_least_zero(x).to_bits(),
                expected.to_bits(),
                "x = {x:e}"
            );
        }
    }
}
