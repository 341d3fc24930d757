//! Mesh geometry of a helical involute gear pair: the meshing sequence of thesis section 3.3
//! (eq. 3.4–3.17) and the contact-path quantities of section 3.4 (eq. 3.19–3.20).
//!
//! Everything here is derived once from a [`GearPairDef`] when a model is built
//! ([`PairGeometry::from_def`], [`TransmissionGeometry::from_def`]); the only per-substep call is
//! [`PairGeometry::contacts`], which neither allocates nor panics.
//!
//! # Conventions
//! - SI units (m, rad) throughout; the definition's mm/deg/µm are converted on entry.
//! - The pinion sits on the input shaft (for the reverse pair: the reverse pinion, one body
//!   with the 1st wheel), the wheel on an output shaft.
//! - Positions along the transverse path of contact are measured from its start (point A of
//!   thesis figure 3.3), which is where the wheel's tip circle cuts the line of action:
//!   at position `s` the wheel's transverse radius of curvature is `√(r_ow² − r_bw²) − s` and the
//!   pinion's is `c_c sin α_wt − ρ_w`.
//!
//! # Involute geometry the thesis takes as given
//! The thesis starts from a pair's radii and contact ratios; a definition gives teeth,
//! module, angles, profile shifts and centre distance. What connects them is standard
//! involute gear geometry (ISO 21771, DIN 3960), not numbered in the thesis, and cited here
//! as such: the working pressure angle's involute relation
//! inv α_wt = inv α_t + 2 tan α_n (x_p + x_w) / (z_p + z_w), the tip radius of an addendum
//! r_a = r + (h*_a + x) m_n, the transverse tooth thickness at the tip
//! s_at = 2 r_a [(π/2 + 2 x tan α_n) / z + inv α_t − inv α_at], the transverse contact ratio
//! ε_α = Z_act / p_tb (the path of contact of eq. 3.4 over the transverse base pitch) and the
//! overlap ratio ε_β = F_w sin β / (π m_n); and the angles ε1, ε2 between the shafts of the
//! thesis's figure 4.2, which it draws but does not give, from the triangle of the three
//! centre distances (the law of cosines).
//!
//! # Operating (working) pressure angle
//! The thesis writes α_t (the transverse pressure angle of the reference circle) in eq. 3.4,
//! 3.15, 3.19 and 3.20. That is exact only for a pair running at its standard centre distance
//! (x_p + x_w = 0). With profile shift the line of action is inclined at the working pressure
//! angle α_wt of the operating centre distance, cos α_wt = (r_bp + r_bw) / c_c, and the pitch
//! point lies on the operating pitch circles r = r_b / cos α_wt. This module uses α_wt and the
//! operating pitch radii everywhere the thesis writes α_t and r_p, r_w in these equations
//! (they coincide with the printed ones when x_p + x_w = 0).
//!
//! The same holds for the mapping between the transverse displacement s = r_w φ_w − r_p φ_p
//! and the normal gap, and between the normal film force and its transverse and radial parts
//! (eq. 3.2, 3.23, 3.26, 4.8). The thesis prints cos α_n cos β and sin α_n, which are
//! cos α_t cos β_b and sin α_t cos β_b: right at the reference pitch circles of a pair at its
//! standard centre distance. (The flank friction's transverse part, eq. 3.3, prints sin α_t;
//! this module uses sin α_wt there too.) At the operating pitch circles the normal approach of the flanks
//! is r_b Δφ cos β_b = s cos α_wt cos β_b, so [`PairGeometry::gap_factor`] is
//! cos α_wt cos β_b and the radial share is sin α_wt cos β_b
//! ([`PairGeometry::radial_force_factor`]). (Until session 15 the code used the printed
//! factors with the operating radii: on the reference transaxle that made the gap and the
//! film's torque arm 1.5–2.1 % too large on the 3rd and 6th pairs and 1.4 % too small on the
//! 5th, and their radial forces 13–17 % off; the 1st, 2nd, 4th and reverse pairs' gaps
//! were within 0.2 %, and their radial forces within 0.3 %, the 2nd's 1.5 %.)
//!
//! # Kinematics (eq. 3.19–3.20) in terms of the radii of curvature
//! With l_j = r_w sin α_wt − ρ_w,j (eq. 3.20, see [`PairGeometry::pitch_point_distance`]) and
//! r_p sin α_wt = r_bp tan α_wt, the bracket of eq. 3.19 is (sin α_wt + l_j / r_p) r_p = ρ_p,j,
//! so v_jp = ω_p ρ_p,j cos β_b and v_jw = ω_w ρ_w,j cos β_b: the rolling velocity of an
//! involute flank is its angular speed times its transverse radius of curvature.

#![allow(
    clippy::neg_cmp_op_on_partial_ord,
    reason = "`!(x > y)` is deliberate: it also rejects NaN, which `x <= y` would let through"
)]

use crate::transmission::{
    check_definition_fields, check_pair_fields, pair_field_prefix, DefinitionError, GearPairDef,
    TransmissionDef, REVERSE,
};
use std::f64::consts::PI;

/// Most teeth pairs a [`ContactSet`] holds. Definitions whose total contact ratio
/// ε_α + ε_β reaches this number are rejected (the diagonal scheme has at most
/// ⌊ε_α + ε_β⌋ + 1 teeth in contact).
pub const MAX_TEETH: usize = 6;

/// Tolerance on the centre distance implied by the profile shifts (involute function
/// relation) against the one given \[m\].
pub const CENTRE_DISTANCE_SHIFT_TOLERANCE: f64 = 0.05e-3;
/// Tolerance within which all pairs on one output shaft must share one centre distance \[m\].
pub const SHARED_CENTRE_DISTANCE_TOLERANCE: f64 = 0.01e-3;

/// One pair of teeth in contact.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ToothContact {
    /// Transverse radius of curvature of the pinion flank at the contact point = distance
    /// along the transverse line of action from the pinion's base-circle tangent point \[m\].
    pub rho_pinion: f64,
    /// Same for the wheel \[m\]. rho_pinion + rho_wheel = centre_distance · sin(α_wt).
    pub rho_wheel: f64,
    /// Equivalent radius of curvature in the normal plane, eq. 3.17 \[m\] (> 0).
    pub r_eq: f64,
}

/// The teeth in contact at one instant: `teeth[..count]` are valid, ordered from the start
/// of contact (wheel tip, thesis point A) towards its end (pinion tip, point B).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactSet {
    /// Number of teeth pairs in simultaneous contact, N_total of eq. 3.13 (≤ [`MAX_TEETH`]).
    pub count: usize,
    /// The teeth; entries from `count` on are unused (default).
    pub teeth: [ToothContact; MAX_TEETH],
}

/// Derived geometry of one gear pair (SI units). Built by [`PairGeometry::from_def`], which
/// validates every geometric rule.
#[derive(Debug, Clone, PartialEq)]
pub struct PairGeometry {
    /// Tooth number of the pinion z_p.
    pub pinion_teeth: u32,
    /// Tooth number of the wheel z_w.
    pub wheel_teeth: u32,
    /// Normal module m_n \[m\].
    pub normal_module: f64,
    /// Normal pressure angle α_n \[rad\].
    pub normal_pressure_angle: f64,
    /// Helix angle at the reference circle β \[rad\].
    pub helix_angle: f64,
    /// Base helix angle β_b, tan β_b = tan β cos α_t \[rad\].
    pub base_helix_angle: f64,
    /// Transverse pressure angle at the reference circle α_t, tan α_t = tan α_n / cos β \[rad\].
    pub transverse_pressure_angle: f64,
    /// Working transverse pressure angle α_wt at the operating centre distance,
    /// cos α_wt = (r_bp + r_bw) / c_c \[rad\].
    pub working_pressure_angle: f64,
    /// Operating centre distance c_c \[m\].
    pub centre_distance: f64,
    /// Operating pitch radius of the pinion r_p = r_bp / cos α_wt \[m\].
    pub pinion_pitch_radius: f64,
    /// Operating pitch radius of the wheel r_w = r_bw / cos α_wt \[m\].
    pub wheel_pitch_radius: f64,
    /// Base radius of the pinion r_bp = r cos α_t, r = z m_n / (2 cos β) \[m\].
    pub pinion_base_radius: f64,
    /// Base radius of the wheel r_bw \[m\].
    pub wheel_base_radius: f64,
    /// Tip radius of the pinion r_op \[m\].
    pub pinion_tip_radius: f64,
    /// Tip radius of the wheel r_ow \[m\].
    pub wheel_tip_radius: f64,
    /// Face width F_w = b \[m\].
    pub face_width: f64,
    /// Length of the transverse path of contact Z_act, eq. 3.4 \[m\].
    pub line_of_action_length: f64,
    /// Mesh cycle angle of the pinion φ_mp = Z_act / r_bp, eq. 3.5 \[rad\].
    pub pinion_mesh_angle: f64,
    /// Mesh cycle angle of the wheel φ_mw = Z_act / r_bw, eq. 3.5 \[rad\].
    pub wheel_mesh_angle: f64,
    /// Diagonal of the contact plane L_act = √(Z_act² + F_w²), eq. 3.7 \[m\].
    pub diagonal_length: f64,
    /// Gradient of the diagonal against the face-width line γ = atan(Z_act / F_w), eq. 3.8
    /// \[rad\].
    pub diagonal_gradient: f64,
    /// Transverse base pitch p_tb = 2π r_bp / z_p (= 2π r_bw / z_w) \[m\].
    pub transverse_base_pitch: f64,
    /// Diagonal pitch L_pitch = p_tb cos β_b / sin(γ + β_b), eq. 3.9 \[m\].
    pub diagonal_pitch: f64,
    /// Contact-line length L of eq. 3.25 = F_w / cos β_b \[m\]: the full-face length of one
    /// tooth's helical contact line. The thesis defines L only as the "length of contact line
    /// on the contacting gear tooth surfaces" and gives no formula for it; taking the full
    /// face for every tooth in contact is our modelling choice (README departure 17).
    pub contact_line_length: f64,
    /// Transverse contact ratio ε_α = Z_act / p_tb [-].
    pub transverse_contact_ratio: f64,
    /// Overlap ratio ε_β = F_w sin β / (π m_n) [-].
    pub overlap_ratio: f64,
    /// Normal backlash \[m\].
    pub normal_backlash: f64,
    /// cos α_wt cos β_b: maps the transverse displacement at the operating pitch circles,
    /// s = r_w φ_w − r_p φ_p, to the normal-plane gap, and the normal force to the tangential
    /// force at those circles (thesis errata 1, eq. 3.2, 3.23, 3.26) [-]. The normal approach
    /// of two involute flanks is r_b Δφ cos β_b and r = r_b / cos α_wt, so this is exact for
    /// any profile shift. The thesis's cos α_n cos β (= cos α_t cos β_b) is the same number
    /// only when x_p + x_w = 0 (α_wt = α_t); see the module's "Operating (working) pressure
    /// angle" and [`PairGeometry::printed_gap_factor`].
    pub gap_factor: f64,
    /// cos α_n cos β as printed in eq. 3.2, 3.23 and 3.26, for the printed gap mapping
    /// (`GapMapping::PrintedDivide`, which divides by it) [-].
    pub printed_gap_factor: f64,
    /// Constants of the per-substep functions, derived from the fields above by
    /// [`PairGeometry::from_def`] (like every derived field, not updated if a field is changed
    /// afterwards).
    hot: HotConstants,
    /// Which derivation these values came from (for memoising contact sets, see
    /// [`PairGeometry::derivation_id`]).
    derivation: DerivationId,
}

/// A number unique to each [`PairGeometry::from_def`] call (clones share it). It takes no
/// part in equality: two geometries derived from equal definitions are equal.
#[derive(Debug, Clone, Copy)]
struct DerivationId(u64);

impl PartialEq for DerivationId {
    fn eq(&self, _other: &Self) -> bool {
        true
    }
}

impl DerivationId {
    fn next() -> Self {
        use std::sync::atomic::{AtomicU64, Ordering};
        static NEXT: AtomicU64 = AtomicU64::new(1);
        Self(NEXT.fetch_add(1, Ordering::Relaxed))
    }
}

/// Values [`PairGeometry::contacts`] and the equations of motion need at every evaluation,
/// computed once (each with the same expression the per-substep code used, so the results
/// are bit for bit those of computing them on the fly).
#[derive(Debug, Clone, Copy, PartialEq)]
struct HotConstants {
    /// √(r_ow² − r_bw²): the wheel's transverse radius of curvature at the start of contact
    /// (eq. 3.4, 3.15) \[m\].
    wheel_path: f64,
    /// c_c sin α_wt: the length of the line of action between the base-circle tangent points,
    /// ρ_p + ρ_w (eq. 3.4, 3.15) \[m\].
    action_length: f64,
    /// cos β_b (eq. 3.17, 3.19–3.22, 3.25).
    cos_base_helix: f64,
    /// sin γ = Z_act / L_act (eq. 3.8, 3.10, 3.14).
    sin_gamma: f64,
    /// sin α_wt cos β_b: the radial share of the normal film force at the operating pitch
    /// point (eq. 4.8, which prints sin α_n = sin α_t cos β_b for the standard centre distance).
    radial_force_factor: f64,
    /// sin α_wt (transverse component of the flank friction, eq. 3.3, 3.40).
    sin_working_pressure: f64,
    /// 1 / (c_c sin α_wt cos β_b): eq. 3.17 as a product, with ρ_p + ρ_w = c_c sin α_wt.
    inverse_action_cos_base_helix: f64,
    /// 1 / φ_mp, and φ_mp split into a head of 26 significant bits and the rest, for the
    /// reduction of eq. 3.6 (see [`PairGeometry::truncated_remainder`]).
    inverse_cycle: f64,
    cycle_head: f64,
    cycle_tail: f64,
    /// r_bp / sin γ: diagonal position per radian of mesh phase (eq. 3.10).
    phase_to_diagonal: f64,
    /// 1 / L_pitch (eq. 3.11–3.12).
    inverse_diagonal_pitch: f64,
}

/// The constants of [`PairGeometry::for_each_contact`] (see
/// [`PairGeometry::contact_constants`]); fields as in that function.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactConstants {
    pub phase_to_diagonal: f64,
    pub inverse_diagonal_pitch: f64,
    pub diagonal_length: f64,
    pub diagonal_pitch: f64,
    pub sin_gamma: f64,
    pub path_end: f64,
    pub wheel_path: f64,
    pub action_length: f64,
    pub inverse_action_cos_base_helix: f64,
    pub cos_base_helix: f64,
    /// The contact-line length L of eq. 3.25 (for the film forces of `physics::lanes`).
    pub contact_line_length: f64,
}

/// tan α − α.
fn involute(angle: f64) -> f64 {
    angle.tan() - angle
}

/// The angle in (0, 1.5 rad) whose involute function is `value`, by bisection (init only).
/// `None` when there is none (value ≤ 0 or beyond inv(1.5 rad) ≈ 12.6).
fn inverse_involute(value: f64) -> Option<f64> {
    let (mut lo, mut hi) = (0.0_f64, 1.5_f64);
    if !(value > 0.0 && value < involute(hi)) {
        return None;
    }
    for _ in 0..100 {
        let mid = 0.5 * (lo + hi);
        if involute(mid) < value {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    Some(0.5 * (lo + hi))
}

/// ⌊x⌋ clamped at 0 (eq. 3.11–3.12), equal to `x.floor().max(0.0)` for every x (NaN gives
/// 0) but without a call into libm for the usual 0 ≤ x < 2⁵², where truncation is the floor.
#[inline]
fn floor_at_least_zero(x: f64) -> f64 {
    if (0.0..4.0e15).contains(&x) {
        // Signed conversions are single instructions on x86-64 (unsigned ones are not).
        (x as i64) as f64
    } else {
        x.floor().max(0.0)
    }
}

/// Metres as millimetres, for messages.
fn mm(metres: f64) -> f64 {
    metres * 1e3
}

impl PairGeometry {
    /// Derive the geometry of one pair and check every geometric rule. `field_prefix` names
    /// the pair in error messages (e.g. `pairs[2] (3rd)`, see
    /// [`crate::transmission::pair_field_prefix`]); `origin` names the definition's source.
    ///
    /// Rules (besides the field rules of the pair, which are checked first):
    /// - the wheel's bore radius is below its base radius;
    /// - c_c > r_bp + r_bw (else there is no working pressure angle);
    /// - the profile shifts agree with the centre distance: the involute relation
    ///   inv α_wt' = inv α_t + 2 tan α_n (x_p + x_w) / (z_p + z_w) gives a centre distance
    ///   (r_bp + r_bw) / cos α_wt' within 0.05 mm of c_c ("inconsistent centre distance");
    /// - tip radii above the base radii (r_a = r + (h*_a + x) m_n when given as addenda);
    /// - transverse contact ratio ε_α ≥ 1;
    /// - contact starts outside the pinion's base circle, ρ_p(A) = c_c sin α_wt −
    ///   √(r_ow² − r_bw²) > 0, and ends outside the wheel's, ρ_w(B) = c_c sin α_wt −
    ///   √(r_op² − r_bp²) > 0 (else r_eq of eq. 3.17 would be negative: interference);
    /// - total contact ratio ε_α + ε_β < [`MAX_TEETH`].
    pub fn from_def(
        def: &GearPairDef,
        field_prefix: &str,
        origin: &str,
    ) -> Result<Self, DefinitionError> {
        check_pair_fields(def, field_prefix, origin)?;
        let field = |name: &str| format!("{field_prefix}.{name}");
        let z_p = f64::from(def.pinion_teeth);
        let z_w = f64::from(def.wheel_teeth);
        let m_n = def.normal_module_mm * 1e-3;
        let alpha_n = def.normal_pressure_angle_deg.to_radians();
        let beta = def.helix_angle_deg.to_radians();
        let alpha_t = (alpha_n.tan() / beta.cos()).atan();
        let beta_b = (beta.tan() * alpha_t.cos()).atan();
        let reference_radius_p = z_p * m_n / (2.0 * beta.cos());
        let reference_radius_w = z_w * m_n / (2.0 * beta.cos());
        let r_bp = reference_radius_p * alpha_t.cos();
        let r_bw = reference_radius_w * alpha_t.cos();
        let c_c = def.centre_distance_mm * 1e-3;

        let bore_radius = def.bore_radius_mm * 1e-3;
        if !(bore_radius < r_bw) {
            return Err(DefinitionError::new(
                origin,
                field("bore_radius_mm"),
                def.bore_radius_mm,
                format!(
                    "the wheel's bore radius must be below its base radius r_bw = {:.4} mm \
                     (the bore lies inside the gear body)",
                    mm(r_bw)
                ),
            ));
        }
        if !(c_c > r_bp + r_bw) {
            return Err(DefinitionError::new(
                origin,
                field("centre_distance_mm"),
                def.centre_distance_mm,
                format!(
                    "the centre distance must exceed the sum of the base radii r_bp + r_bw = \
                     {:.4} mm (cos α_wt = (r_bp + r_bw) / c_c)",
                    mm(r_bp + r_bw)
                ),
            ));
        }
        let alpha_wt = ((r_bp + r_bw) / c_c).acos();

        // Centre distance implied by the profile shifts (the involute function relation of
        // ISO 21771 / DIN 3960; not in the thesis, see the module doc).
        let x_sum = def.pinion_profile_shift + def.wheel_profile_shift;
        let inv_from_shifts = involute(alpha_t) + 2.0 * alpha_n.tan() * x_sum / (z_p + z_w);
        let shift_for_given =
            (involute(alpha_wt) - involute(alpha_t)) * (z_p + z_w) / (2.0 * alpha_n.tan());
        let Some(alpha_wt_shifts) = inverse_involute(inv_from_shifts) else {
            return Err(DefinitionError::new(
                origin,
                field("pinion_profile_shift"),
                format!(
                    "{} (x_p + x_w = {x_sum})",
                    def.pinion_profile_shift
                ),
                format!(
                    "the profile shifts admit no working pressure angle (inv α_wt = {inv_from_shifts:.6} \
                     must be in (0, 12.6)); for the given centre distance x_p + x_w = {shift_for_given:.4}"
                ),
            ));
        };
        let c_from_shifts = (r_bp + r_bw) / alpha_wt_shifts.cos();
        if (c_from_shifts - c_c).abs() > CENTRE_DISTANCE_SHIFT_TOLERANCE {
            return Err(DefinitionError::new(
                origin,
                field("centre_distance_mm"),
                def.centre_distance_mm,
                format!(
                    "inconsistent centre distance: the profile shifts x_p + x_w = {x_sum:.4} give \
                     {:.4} mm by the involute relation inv α_wt = inv α_t + 2 tan α_n (x_p + x_w) / \
                     (z_p + z_w) (difference {:.4} mm, tolerance {:.2} mm); this centre distance \
                     needs x_p + x_w = {shift_for_given:.4}",
                    mm(c_from_shifts),
                    mm(c_from_shifts - c_c),
                    mm(CENTRE_DISTANCE_SHIFT_TOLERANCE)
                ),
            ));
        }

        // Tip radii: given, or r_a = r + (h*_a + x) m_n.
        let (r_op, r_ow, pinion_tip_field, wheel_tip_field) = match (
            def.pinion_tip_radius_mm,
            def.wheel_tip_radius_mm,
            def.pinion_addendum,
            def.wheel_addendum,
        ) {
            (Some(rp), Some(rw), None, None) => (
                rp * 1e-3,
                rw * 1e-3,
                "pinion_tip_radius_mm",
                "wheel_tip_radius_mm",
            ),
            (None, None, Some(hp), Some(hw)) => (
                reference_radius_p + (hp + def.pinion_profile_shift) * m_n,
                reference_radius_w + (hw + def.wheel_profile_shift) * m_n,
                "pinion_addendum",
                "wheel_addendum",
            ),
            _ => {
                return Err(DefinitionError::new(
                    origin,
                    field("pinion_tip_radius_mm"),
                    "(tip radii and addenda mixed or missing)",
                    "give either both tip radii or both addendum coefficients",
                ))
            }
        };
        for (tip, base, name, gear) in [
            (r_op, r_bp, pinion_tip_field, "pinion"),
            (r_ow, r_bw, wheel_tip_field, "wheel"),
        ] {
            if !(tip > base) {
                return Err(DefinitionError::new(
                    origin,
                    field(name),
                    format!("tip radius {:.4} mm", mm(tip)),
                    format!(
                        "the {gear}'s tip radius must be above its base radius r_b = {:.4} mm",
                        mm(base)
                    ),
                ));
            }
        }
        // Pointed teeth: the transverse tooth thickness at the tip circle (ISO 21771; not in
        // the thesis), s_at = 2 r_a [(π/2 + 2 x tan α_n)/z + inv α_t − inv α_at], cos α_at = r_b / r_a,
        // must be positive (a tip beyond the point where the two flanks meet is impossible).
        for (tip, base, z, x, name, gear) in [
            (
                r_op,
                r_bp,
                z_p,
                def.pinion_profile_shift,
                pinion_tip_field,
                "pinion",
            ),
            (
                r_ow,
                r_bw,
                z_w,
                def.wheel_profile_shift,
                wheel_tip_field,
                "wheel",
            ),
        ] {
            let alpha_at = (base / tip).acos();
            let s_at = 2.0
                * tip
                * ((PI / 2.0 + 2.0 * x * alpha_n.tan()) / z + involute(alpha_t)
                    - involute(alpha_at));
            if !(s_at > 0.0) {
                return Err(DefinitionError::new(
                    origin,
                    field(name),
                    format!("tip radius {:.4} mm", mm(tip)),
                    format!(
                        "the {gear}'s teeth would be pointed: the transverse tooth thickness at \
                         the tip circle is {:.4} mm (must be > 0); lower the tip radius or addendum",
                        mm(s_at)
                    ),
                ));
            }
        }

        // Eq. 3.4 with the working pressure angle; ε_α = Z_act / p_tb, the transverse contact
        // ratio's definition (ISO 21771; the thesis uses it, e.g. in table 6.1, without a formula).
        let action_length = c_c * alpha_wt.sin();
        let pinion_path = (r_op * r_op - r_bp * r_bp).sqrt();
        let wheel_path = (r_ow * r_ow - r_bw * r_bw).sqrt();
        let z_act = pinion_path + wheel_path - action_length;
        let p_tb = 2.0 * PI * r_bp / z_p;
        let eps_alpha = z_act / p_tb;
        if !(eps_alpha >= 1.0) {
            return Err(DefinitionError::new(
                origin,
                field_prefix,
                format!("transverse contact ratio ε_α = {eps_alpha:.4}"),
                format!(
                    "the transverse contact ratio must be at least 1 (Z_act = {:.4} mm, \
                     p_tb = {:.4} mm): raise the tip radii or addenda",
                    mm(z_act),
                    mm(p_tb)
                ),
            ));
        }
        let rho_pinion_at_start = action_length - wheel_path;
        if !(rho_pinion_at_start > 0.0) {
            return Err(DefinitionError::new(
                origin,
                field(wheel_tip_field),
                format!(
                    "pinion radius of curvature at the start of contact {:.3} mm",
                    mm(rho_pinion_at_start)
                ),
                format!(
                    "contact must start outside the pinion's base circle (> 0 mm): the wheel's \
                     tip (√(r_ow² − r_bw²) = {:.3} mm) reaches past the pinion's interference \
                     point (c_c sin α_wt = {:.3} mm); shorten the wheel's tip or shift the pinion \
                     positively (x_p > 0, x_w < 0)",
                    mm(wheel_path),
                    mm(action_length)
                ),
            ));
        }
        let rho_wheel_at_end = action_length - pinion_path;
        if !(rho_wheel_at_end > 0.0) {
            return Err(DefinitionError::new(
                origin,
                field(pinion_tip_field),
                format!(
                    "wheel radius of curvature at the end of contact {:.3} mm",
                    mm(rho_wheel_at_end)
                ),
                format!(
                    "contact must end outside the wheel's base circle (> 0 mm): the pinion's tip \
                     (√(r_op² − r_bp²) = {:.3} mm) reaches past the wheel's interference point \
                     (c_c sin α_wt = {:.3} mm); shorten the pinion's tip or shift the wheel \
                     positively",
                    mm(pinion_path),
                    mm(action_length)
                ),
            ));
        }

        let face_width = def.face_width_mm * 1e-3;
        // Eq. 3.7–3.9.
        // (not f64::hypot: it needs glibc 2.35 and would raise the FMU's glibc baseline)
        let diagonal_length = (z_act * z_act + face_width * face_width).sqrt();
        let diagonal_gradient = z_act.atan2(face_width);
        let diagonal_pitch = p_tb * beta_b.cos() / (diagonal_gradient + beta_b).sin();
        // The overlap ratio ε_β = F_w sin β / (π m_n) (ISO 21771; not in the thesis).
        let overlap_ratio = face_width * beta.sin() / (PI * m_n);
        if !(eps_alpha + overlap_ratio < MAX_TEETH as f64) {
            return Err(DefinitionError::new(
                origin,
                field_prefix,
                format!(
                    "total contact ratio ε_α + ε_β = {:.4}",
                    eps_alpha + overlap_ratio
                ),
                format!(
                    "the total contact ratio must be below {MAX_TEETH} (the most teeth pairs the \
                     model holds in contact at once)"
                ),
            ));
        }

        let cycle = z_act / r_bp;
        let cycle_head = f64::from_bits(cycle.to_bits() & !((1u64 << 27) - 1));
        let hot = HotConstants {
            wheel_path: (r_ow * r_ow - r_bw * r_bw).sqrt(),
            action_length: c_c * alpha_wt.sin(),
            cos_base_helix: beta_b.cos(),
            sin_gamma: z_act / diagonal_length,
            radial_force_factor: alpha_wt.sin() * beta_b.cos(),
            sin_working_pressure: alpha_wt.sin(),
            inverse_action_cos_base_helix: 1.0 / (c_c * alpha_wt.sin() * beta_b.cos()),
            inverse_cycle: 1.0 / cycle,
            cycle_head,
            cycle_tail: cycle - cycle_head,
            phase_to_diagonal: r_bp / (z_act / diagonal_length),
            inverse_diagonal_pitch: 1.0 / diagonal_pitch,
        };
        Ok(Self {
            pinion_teeth: def.pinion_teeth,
            wheel_teeth: def.wheel_teeth,
            normal_module: m_n,
            normal_pressure_angle: alpha_n,
            helix_angle: beta,
            base_helix_angle: beta_b,
            transverse_pressure_angle: alpha_t,
            working_pressure_angle: alpha_wt,
            centre_distance: c_c,
            pinion_pitch_radius: r_bp / alpha_wt.cos(),
            wheel_pitch_radius: r_bw / alpha_wt.cos(),
            pinion_base_radius: r_bp,
            wheel_base_radius: r_bw,
            pinion_tip_radius: r_op,
            wheel_tip_radius: r_ow,
            face_width,
            line_of_action_length: z_act,
            pinion_mesh_angle: cycle,
            wheel_mesh_angle: z_act / r_bw,
            diagonal_length,
            diagonal_gradient,
            transverse_base_pitch: p_tb,
            diagonal_pitch,
            contact_line_length: face_width / beta_b.cos(),
            transverse_contact_ratio: eps_alpha,
            overlap_ratio,
            normal_backlash: def.backlash_um * 1e-6,
            gap_factor: alpha_wt.cos() * beta_b.cos(),
            printed_gap_factor: alpha_n.cos() * beta.cos(),
            hot,
            derivation: DerivationId::next(),
        })
    }

    /// A number unique to the [`PairGeometry::from_def`] call that derived this geometry
    /// (clones share it): contact sets memoised for one id are those of this geometry's
    /// derived constants.
    #[inline]
    pub fn derivation_id(&self) -> u64 {
        self.derivation.0
    }

    /// The constants [`PairGeometry::for_each_contact`] reads, for evaluating the contacts of
    /// several flanks at once (`physics::lanes`): the same values, so the same bits.
    #[inline]
    pub fn contact_constants(&self) -> ContactConstants {
        ContactConstants {
            phase_to_diagonal: self.hot.phase_to_diagonal,
            inverse_diagonal_pitch: self.hot.inverse_diagonal_pitch,
            diagonal_length: self.diagonal_length,
            diagonal_pitch: self.diagonal_pitch,
            sin_gamma: self.hot.sin_gamma,
            path_end: self.line_of_action_length,
            wheel_path: self.hot.wheel_path,
            action_length: self.hot.action_length,
            inverse_action_cos_base_helix: self.hot.inverse_action_cos_base_helix,
            cos_base_helix: self.hot.cos_base_helix,
            contact_line_length: self.contact_line_length,
        }
    }

    /// cos β_b of the base helix angle (precomputed).
    #[inline]
    pub fn cos_base_helix(&self) -> f64 {
        self.hot.cos_base_helix
    }

    /// sin α_wt cos β_b (precomputed): the radial share of the normal film force (eq. 4.8 at
    /// the operating pitch point; the printed sin α_n is the same number only when
    /// x_p + x_w = 0).
    #[inline]
    pub fn radial_force_factor(&self) -> f64 {
        self.hot.radial_force_factor
    }

    /// sin α_wt of the working pressure angle (precomputed; flank friction, eq. 3.3, 3.40).
    #[inline]
    pub fn sin_working_pressure(&self) -> f64 {
        self.hot.sin_working_pressure
    }

    /// Eq. 3.6: the pinion angle reduced to the pinion's mesh cycle [0, φ_mp) (`rem_euclid`,
    /// so negative angles work; a non-finite angle, or a rounding up to φ_mp, gives 0).
    #[inline]
    pub fn mesh_phase(&self, pinion_angle: f64) -> f64 {
        let cycle = self.pinion_mesh_angle;
        if !(pinion_angle.is_finite() && cycle > 0.0) {
            return 0.0;
        }
        Self::euclid_phase(self.truncated_remainder(pinion_angle), cycle)
    }

    /// The phases of eq. 3.6 of φ_p and of its mirror image −φ_p (the coast flank, see
    /// [`crate::physics::dynamics::Dynamics::contacts`]) with one remainder: the remainder
    /// is odd, (−φ) rem c = −(φ rem c), so this equals
    /// `(self.mesh_phase(φ), self.mesh_phase(-φ))` bit for bit.
    #[inline]
    pub fn mirrored_mesh_phases(&self, pinion_angle: f64) -> (f64, f64) {
        let cycle = self.pinion_mesh_angle;
        if !(pinion_angle.is_finite() && cycle > 0.0) {
            return (0.0, 0.0);
        }
        let r = self.truncated_remainder(pinion_angle);
        (Self::euclid_phase(r, cycle), Self::euclid_phase(-r, cycle))
    }

    /// φ − k φ_mp with k = trunc(φ / φ_mp): the remainder of a truncating division (the sign
    /// of φ, magnitude below φ_mp), as `φ % φ_mp` but without the libm call. The product
    /// k φ_mp is formed in two parts (Cody–Waite): k times the 26-bit head of φ_mp is exact
    /// for |k| < 2²⁶ and its difference from φ is exact (Sterbenz), so the only roundings
    /// are those of k times the tail and of the final sum — the result is within an ulp of
    /// φ_mp of the exact remainder. Beyond |k| ≥ 2²⁶ (φ above 10⁷ rad, days of running) it
    /// falls back to `%`. `φ` must be finite.
    #[inline]
    fn truncated_remainder(&self, pinion_angle: f64) -> f64 {
        let cycle = self.pinion_mesh_angle;
        let quotient = pinion_angle * self.hot.inverse_cycle;
        if !(quotient.abs() < 6.7e7) {
            return pinion_angle % cycle;
        }
        // Truncation (|quotient| < 2⁶³: the conversion is exact).
        let k = (quotient as i64) as f64;
        let mut r = (pinion_angle - k * self.hot.cycle_head) - k * self.hot.cycle_tail;
        // The rounded quotient may be one off: bring r into (−φ_mp, φ_mp) with φ's sign.
        if pinion_angle >= 0.0 {
            if r < 0.0 {
                r += cycle;
            } else if r >= cycle {
                r -= cycle;
            }
        } else if r > 0.0 {
            r -= cycle;
        } else if r <= -cycle {
            r += cycle;
        }
        r
    }

    /// `rem_euclid` from the truncated remainder `r` = φ % cycle (as in `f64::rem_euclid`),
    /// with a rounding up to `cycle` (tiny negative r) mapped to 0.
    #[inline]
    fn euclid_phase(r: f64, cycle: f64) -> f64 {
        let phi = if r < 0.0 { r + cycle } else { r };
        if phi < cycle {
            phi
        } else {
            0.0
        }
    }

    /// The teeth in contact at pinion angle φ_p (any real value; normalised by eq. 3.6).
    /// Eq. 3.6 and 3.10–3.17. Must not allocate; must not panic for any finite input.
    ///
    /// The scheme, as in the thesis:
    /// - eq. 3.6: φ_p is reduced to the pinion's mesh cycle [0, φ_mp) (`rem_euclid`, so
    ///   negative angles work; a non-finite angle is treated as 0);
    /// - eq. 3.10: the considered tooth sits at l_l = φ_p r_bp / sin γ on the contact-plane
    ///   diagonal, i.e. at transverse position φ_p r_bp along the path of contact;
    /// - eq. 3.11–3.13: N_beh = ⌊l_l / L_pitch⌋ teeth behind it and N_front =
    ///   ⌊(L_act − l_l) / L_pitch⌋ in front, N_total = N_beh + N_front + 1;
    /// - eq. 3.14: tooth n = 0..=N_beh + N_front is at diagonal position
    ///   l_l + (n − N_beh) L_pitch, i.e. at transverse position (l_l + (n − N_beh) L_pitch) sin γ
    ///   (eq. 3.14's φ_jp r_bp; written without the division by l_l so that l_l = 0 is fine);
    /// - eq. 3.15: ρ_w = √(r_ow² − r_bw²) − φ_jp r_bp, ρ_p = c_c sin α_wt − ρ_w (the printed
    ///   root also spans − φ_jp r_bp, which adds a length to areas: a typesetting slip, read as
    ///   the distance along the path of contact from its start, as figure 3.3 draws it);
    /// - eq. 3.17: r_eq = ρ_p ρ_w / ((ρ_p + ρ_w) cos β_b).
    ///
    /// Deviation from eq. 3.15 as printed: the thesis divides both transverse radii of
    /// curvature by cos β and then divides the equivalent radius by cos β_b again in eq. 3.17.
    /// The normal-plane equivalent radius of a helical involute pair is
    /// ρ_p ρ_w / ((ρ_p + ρ_w) cos β_b) with ρ the transverse radii (distances along the line of
    /// action), which is eq. 3.17 applied to the transverse radii. Applying 3.15's 1/cos β as
    /// well would count the helix twice (r_eq too large by 1/cos β, 1.10–1.16 on the
    /// reference transaxle), so the `rho_*` returned here are transverse and 3.15's 1/cos β
    /// is not applied.
    ///
    /// What the scheme implies (see tests/geometry.rs): L_act / L_pitch = ε_α + ε_β exactly, so
    /// `count` is ⌊ε_α + ε_β⌋ or ⌊ε_α + ε_β⌋ + 1. Because eq. 3.6 restarts the considered tooth
    /// at the start of the diagonal every φ_mp (not every base pitch 2π / z_p), the contact
    /// pattern repeats with the pinion mesh angle φ_mp = ε_α · 2π / z_p — the "rolling
    /// frequency" f_mesh / ε_α of thesis section 6.2 — and the mean of `count` over a cycle is
    /// 1 + 2 Σ_{k=1..⌊ε⌋} (1 − k/ε) with ε = ε_α + ε_β, not ε itself (a physical helical mesh
    /// would average ε_α + ε_β and repeat every base pitch).
    #[inline]
    pub fn contacts(&self, pinion_angle: f64) -> ContactSet {
        self.contacts_at_phase(self.mesh_phase(pinion_angle))
    }

    /// [`PairGeometry::contacts`] from the phase φ of eq. 3.6 already reduced to [0, φ_mp)
    /// (see [`PairGeometry::mesh_phase`]); eq. 3.10–3.17. A phase outside that range is not
    /// an error (positions are clamped to the path of contact) but is not a mesh position.
    #[inline]
    pub fn contacts_at_phase(&self, phi: f64) -> ContactSet {
        let mut set = ContactSet::default();
        let mut count = 0;
        self.for_each_contact(phi, |tooth| {
            if let Some(slot) = set.teeth.get_mut(count) {
                *slot = tooth;
                count += 1;
            }
        });
        set.count = count;
        set
    }

    /// Calls `visit` for each tooth in contact at the reduced phase φ of eq. 3.6, in the
    /// order of [`ContactSet::teeth`] (at most [`MAX_TEETH`] times): the scheme of
    /// [`PairGeometry::contacts`] (eq. 3.10–3.17) without building the set (the scalar form;
    /// `physics::lanes` repeats these operations for all flanks at once, tested bit for bit
    /// against `FlankSums::at_phase` in `physics::film`, which uses this).
    #[inline(always)]
    pub fn for_each_contact(&self, phi: f64, visit: impl FnMut(ToothContact)) {
        let (behind, _, total) = self.tooth_counts(phi);
        self.for_each_tooth_of(self.main_diagonal(phi), behind, total, visit);
    }

    /// The tooth counts of eq. 3.11–3.13 at the reduced phase φ: (N_beh, N_front, N_total).
    #[inline(always)]
    pub fn tooth_counts(&self, phi: f64) -> (f64, f64, usize) {
        // Eq. 3.10 (products with precomputed factors: the chain phase → tooth count is on
        // the critical path of every evaluation).
        let l_main = self.main_diagonal(phi);
        // Eq. 3.11–3.13.
        let inverse_pitch = self.hot.inverse_diagonal_pitch;
        let behind = floor_at_least_zero(l_main * inverse_pitch);
        let in_front = floor_at_least_zero((self.diagonal_length - l_main) * inverse_pitch);
        // Both counts are whole numbers ≥ 0, so the sum converts exactly (`as` saturates;
        // capped at MAX_TEETH, which also bounds the conversion).
        let total =
            ((behind + in_front).min(MAX_TEETH as f64) as i64 + 1).min(MAX_TEETH as i64) as usize;
        (behind, in_front, total)
    }

    /// The diagonal position l_l of eq. 3.10 of the considered tooth at phase φ (which may lie
    /// outside the mesh cycle: the jump correction continues a phase past its boundaries).
    #[inline(always)]
    pub fn main_diagonal(&self, phi: f64) -> f64 {
        phi * self.hot.phase_to_diagonal
    }

    /// Eq. 3.14–3.17 for `total` teeth around the considered tooth at diagonal position
    /// `l_main` with `behind` teeth behind it (the second half of
    /// [`PairGeometry::for_each_contact`]; called with the counts of another mesh position, it
    /// gives the teeth of that position carried to `l_main`, see
    /// `Dynamics::jump_times`).
    #[inline(always)]
    pub fn for_each_tooth_of(
        &self,
        l_main: f64,
        behind: f64,
        total: usize,
        mut visit: impl FnMut(ToothContact),
    ) {
        let sin_gamma = self.hot.sin_gamma;
        let wheel_path = self.hot.wheel_path;
        let action_length = self.hot.action_length;
        let inverse_action_cos = self.hot.inverse_action_cos_base_helix;
        let path_end = self.line_of_action_length;
        // n − N_beh of eq. 3.14 as a float (whole numbers, so exact).
        let mut offset = -behind;
        for _ in 0..total {
            // Eq. 3.14: diagonal position, mapped to the transverse path of contact.
            let diagonal = l_main + offset * self.diagonal_pitch;
            offset += 1.0;
            // Clamped to [0, Z_act] as `f64::clamp` does (its bounds are valid by
            // construction, so its assertion is left out).
            let mut position = diagonal * sin_gamma;
            if position < 0.0 {
                position = 0.0;
            }
            if position > path_end {
                position = path_end;
            }
            // Eq. 3.15 (transverse, see the doc comment of `contacts`) and 3.17, whose
            // ρ_p + ρ_w is the constant c_c sin α_wt.
            let rho_wheel = wheel_path - position;
            let rho_pinion = action_length - rho_wheel;
            let r_eq = rho_pinion * rho_wheel * inverse_action_cos;
            visit(ToothContact {
                rho_pinion,
                rho_wheel,
                r_eq,
            });
        }
    }

    /// l_j of eq. 3.20: signed distance of a contact point from the pitch point along the
    /// transverse line of action, l_j = r_w sin α_wt − ρ_w,j (positive towards the pinion's
    /// tip, i.e. on the recess side) \[m\].
    pub fn pitch_point_distance(&self, tooth: &ToothContact) -> f64 {
        self.wheel_pitch_radius * self.working_pressure_angle.sin() - tooth.rho_wheel
    }

    /// f_mesh = z_p · ω_p / 2π \[Hz\].
    pub fn mesh_frequency_hz(&self, pinion_speed: f64) -> f64 {
        f64::from(self.pinion_teeth) * pinion_speed / (2.0 * PI)
    }

    /// f_roll = f_mesh / ε_α \[Hz\] (thesis section 6.2).
    pub fn rolling_frequency_hz(&self, pinion_speed: f64) -> f64 {
        self.mesh_frequency_hz(pinion_speed) / self.transverse_contact_ratio
    }

    /// The harmonics of the film's mesh forcing at n · f_roll, n = 1 … H: the amplitude of the
    /// n-th harmonic over the mean (see [`PairGeometry::mesh_cycle_harmonics`]) of Σ r_eq u
    /// (eq. 3.19–3.21, the rolling sum of eq. 3.25's entraining term) at steady rolling
    /// (ω_p = 1, ω_w = z_p / z_w). The contact pattern of eq. 3.6 repeats every φ_mp (see
    /// [`PairGeometry::contacts`]), so this is the whole forcing spectrum of a pair turning
    /// steadily.
    ///
    /// It tells which harmonic of f_roll a pair's film ripples at. The count of teeth in
    /// contact steps ε = ε_α + ε_β times per φ_mp (at l = k L_p and L − k L_p), so the forcing
    /// gathers at the harmonics next to ε, and where ε is close to a whole number the steps
    /// nearly cancel (the count is then almost constant) and only the r_eq variation along the
    /// path is left. For the reference transaxle the strongest harmonic is the 3rd for the
    /// 4th, 5th and 6th pairs (ε = 3.27, 2.99, 3.04; the 5th's and 6th's are small, 0.02 and
    /// 0.04 of the mean) and the 2nd for the 3rd and reverse pairs (ε = 2.35, 2.51), which is
    /// where converged runs put the 4th–6th and reverse pairs' film peaks (README "Above
    /// idle"; the 3rd pair's is at f_roll, the 1st and 2nd, where the 2nd and 3rd harmonics
    /// are equal within 0.02, at 2 f_roll at 1500 rpm).
    pub fn rolling_forcing_harmonics<const H: usize>(&self, samples: usize) -> [f64; H] {
        let (w_p, w_w) = (1.0, self.ratio());
        let half_cos = 0.5 * self.cos_base_helix();
        self.mesh_cycle_harmonics(samples, |c| {
            c.teeth[..c.count]
                .iter()
                .map(|t| t.r_eq * half_cos * (w_p * t.rho_pinion + w_w * t.rho_wheel))
                .sum()
        })
    }

    /// The harmonics n = 1 … H of a quantity of the contact set over one pinion mesh angle
    /// φ_mp: 2 |c_n| / c_0, with c_n = (1/S) Σ_k x_k e^(−2πi n k / S) the discrete Fourier
    /// coefficients of x_k = `quantity`(contacts at φ = k φ_mp / S), k = 0 … S − 1 (S =
    /// `samples`). Zeros for fewer than two samples or a mean of zero.
    pub fn mesh_cycle_harmonics<const H: usize>(
        &self,
        samples: usize,
        quantity: impl Fn(&ContactSet) -> f64,
    ) -> [f64; H] {
        let mut out = [0.0; H];
        if samples < 2 {
            return out;
        }
        let values: Vec<f64> = (0..samples)
            .map(|k| quantity(&self.contacts(self.pinion_mesh_angle * k as f64 / samples as f64)))
            .collect();
        let mean = values.iter().sum::<f64>() / samples as f64;
        if mean == 0.0 {
            return out;
        }
        // e^(−2πi j / S) for j = 0 … S − 1, indexed by n k mod S.
        let twiddles: Vec<(f64, f64)> = (0..samples)
            .map(|j| (2.0 * PI * j as f64 / samples as f64).sin_cos())
            .collect();
        for (n, slot) in out.iter_mut().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, x) in values.iter().enumerate() {
                let (sin, cos) = twiddles[(n + 1) * k % samples];
                re += x * cos;
                im += x * sin;
            }
            *slot = 2.0 * re.hypot(im) / samples as f64 / mean.abs();
        }
        out
    }

    /// Speed ratio r_p / r_w = z_p / z_w.
    pub fn ratio(&self) -> f64 {
        f64::from(self.pinion_teeth) / f64::from(self.wheel_teeth)
    }
}

/// The whole gearbox's derived geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct TransmissionGeometry {
    /// The seven pairs, thesis order (1st..6th, reverse).
    pub pairs: [PairGeometry; 7],
    /// ε1, ε2 of figure 4.2 \[rad\] (from the definition if given, else from the triangle of
    /// centre distances: input–shaft 1 (pairs 1–4), input–shaft 2 (pairs 5–6), shaft 1–shaft 2
    /// (reverse pair), by the law of cosines: ε1 is the angle at shaft 1 between the line to
    /// the input shaft and the line to shaft 2, ε2 likewise at shaft 2).
    pub epsilon: [f64; 2],
    /// The angles ε1, ε2 the centre-distance triangle gives \[rad\] (what `epsilon` is when the
    /// definition gives no `epsilon_deg`).
    pub epsilon_from_centres: [f64; 2],
}

impl TransmissionGeometry {
    /// Check the whole definition (field rules first, then each pair's geometry, then that the
    /// pairs on one output shaft share one centre distance within 0.01 mm and that the three
    /// shaft axes form a triangle) and derive the geometry.
    pub fn from_def(def: &TransmissionDef, origin: &str) -> Result<Self, DefinitionError> {
        check_definition_fields(def, origin)?;
        let mut derived = Vec::with_capacity(def.pairs.len());
        for (index, pair) in def.pairs.iter().enumerate() {
            derived.push(PairGeometry::from_def(
                pair,
                &pair_field_prefix(index),
                origin,
            )?);
        }
        let pairs: [PairGeometry; 7] = derived.try_into().map_err(|v: Vec<PairGeometry>| {
            DefinitionError::new(
                origin,
                "pairs",
                format!("{} entries", v.len()),
                "exactly 7 gear pairs are required (1st..6th, reverse)",
            )
        })?;

        // Pairs on one output shaft share one centre distance.
        for (index, pair) in def.pairs.iter().enumerate() {
            if index == REVERSE {
                continue;
            }
            let first = def
                .pairs
                .iter()
                .enumerate()
                .find(|(i, p)| *i != REVERSE && p.output_shaft == pair.output_shaft);
            if let Some((first_index, first_pair)) = first {
                let diff = (pair.centre_distance_mm - first_pair.centre_distance_mm) * 1e-3;
                if diff.abs() > SHARED_CENTRE_DISTANCE_TOLERANCE {
                    return Err(DefinitionError::new(
                        origin,
                        format!("{}.centre_distance_mm", pair_field_prefix(index)),
                        pair.centre_distance_mm,
                        format!(
                            "pairs on output shaft {} must share one centre distance (within \
                             {:.2} mm): {}.centre_distance_mm = {}",
                            pair.output_shaft,
                            mm(SHARED_CENTRE_DISTANCE_TOLERANCE),
                            pair_field_prefix(first_index),
                            first_pair.centre_distance_mm
                        ),
                    ));
                }
            }
        }

        // The triangle of shaft axes: input–shaft 1, input–shaft 2, shaft 1–shaft 2. Its angles
        // (law of cosines) are the ε1, ε2 of thesis figure 4.2 and eq. 4.15, which the thesis
        // draws but gives no values for.
        let [p1, _, _, _, p5, _, p_rev] = &pairs;
        let input_to_1 = p1.centre_distance;
        let input_to_2 = p5.centre_distance;
        let shaft_to_shaft = p_rev.centre_distance;
        let sides = [input_to_1, input_to_2, shaft_to_shaft];
        let longest = sides.iter().copied().fold(0.0_f64, f64::max);
        let sum: f64 = sides.iter().sum();
        if !(longest < sum - longest) {
            return Err(DefinitionError::new(
                origin,
                format!("{}.centre_distance_mm", pair_field_prefix(REVERSE)),
                def.pairs
                    .get(REVERSE)
                    .map_or(mm(shaft_to_shaft), |p| p.centre_distance_mm),
                format!(
                    "the three shaft axes must form a triangle: input–shaft 1 = {:.3} mm \
                     (pairs 1–4), input–shaft 2 = {:.3} mm (pairs 5–6), shaft 1–shaft 2 = \
                     {:.3} mm (reverse); each side must be shorter than the sum of the others",
                    mm(input_to_1),
                    mm(input_to_2),
                    mm(shaft_to_shaft)
                ),
            ));
        }
        let law_of_cosines = |adjacent_a: f64, adjacent_b: f64, opposite: f64| {
            ((adjacent_a * adjacent_a + adjacent_b * adjacent_b - opposite * opposite)
                / (2.0 * adjacent_a * adjacent_b))
                .clamp(-1.0, 1.0)
                .acos()
        };
        let triangle = [
            law_of_cosines(input_to_1, shaft_to_shaft, input_to_2),
            law_of_cosines(input_to_2, shaft_to_shaft, input_to_1),
        ];
        let mut epsilon = triangle;
        for (eps, shaft) in epsilon.iter_mut().zip(&def.shafts) {
            if let Some(deg) = shaft.epsilon_deg {
                *eps = deg.to_radians();
            }
        }
        Ok(Self {
            pairs,
            epsilon,
            epsilon_from_centres: triangle,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two-part reduction of eq. 3.6 agrees with the exact IEEE remainder `%` to within
    /// two ulps of the cycle, for angles of either sign up to 10⁶ rad, on every pair of the
    /// reference transaxle; and it keeps the remainder's sign and range.
    #[test]
    fn truncated_remainder_matches_the_exact_remainder() {
        let def = crate::transmission::TransmissionDef::reference().unwrap();
        let geometry = TransmissionGeometry::from_def(&def, "reference").unwrap();
        for g in &geometry.pairs {
            let c = g.pinion_mesh_angle;
            let mut x = 1e-9_f64;
            while x < 1e6 {
                for angle in [x, -x, x * 1.000_000_1, 7.0 * c, -3.0 * c, c, -c] {
                    let exact = angle % c;
                    let r = g.truncated_remainder(angle);
                    assert!(
                        (r - exact).abs() <= 2.0 * f64::EPSILON * c,
                        "{angle} rem {c}: {r} vs {exact}"
                    );
                    assert!(r.abs() < c && (r == 0.0 || r.signum() == angle.signum()));
                }
                x *= 1.37;
            }
        }
    }

    /// inv 20° = tan 20° − 20° π/180 = 0.363970 − 0.349066 = 0.014904 (gear tables).
    #[test]
    fn involute_and_its_inverse() {
        let twenty = 20.0_f64.to_radians();
        assert!((involute(twenty) - 0.014904).abs() < 1e-6);
        let back = inverse_involute(0.014904).unwrap();
        assert!((back.to_degrees() - 20.0).abs() < 1e-3);
        assert_eq!(inverse_involute(0.0), None);
        assert_eq!(inverse_involute(-0.01), None);
        assert_eq!(inverse_involute(f64::NAN), None);
        assert_eq!(inverse_involute(1e6), None);
    }
}
