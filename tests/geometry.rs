//! Mesh geometry of thesis section 3.3 (eq. 3.4–3.17): hand calculations from the reference
//! definition's raw numbers, closed-form properties of the diagonal scheme, and the shaft
//! triangle of figure 4.2.
//!
//! Run: `cargo test --test geometry`.

use idle_rattle::physics::mesh::{PairGeometry, TransmissionGeometry, MAX_TEETH};
use idle_rattle::transmission::{GearPairDef, TransmissionDef};
use std::f64::consts::PI;

fn reference() -> TransmissionDef {
    TransmissionDef::reference().expect("the reference definition loads")
}

fn geometry() -> TransmissionGeometry {
    TransmissionGeometry::from_def(&reference(), "reference").expect("reference geometry")
}

/// Raw gear numbers of a pair, computed by hand (textbook involute relations) from the
/// definition's fields, independently of `PairGeometry`.
struct Hand {
    r_bp: f64,
    r_bw: f64,
    r_ow: f64,
    alpha_wt: f64,
    beta_b: f64,
    c: f64,
}

fn hand(def: &GearPairDef) -> Hand {
    let m = def.normal_module_mm / 1000.0;
    let an = def.normal_pressure_angle_deg * PI / 180.0;
    let b = def.helix_angle_deg * PI / 180.0;
    let at = (an.tan() / b.cos()).atan();
    let rp = f64::from(def.pinion_teeth) * m / (2.0 * b.cos());
    let rw = f64::from(def.wheel_teeth) * m / (2.0 * b.cos());
    let c = def.centre_distance_mm / 1000.0;
    let r_bp = rp * at.cos();
    let r_bw = rw * at.cos();
    let hw = def.wheel_addendum.expect("reference gives addenda");
    Hand {
        r_bp,
        r_bw,
        r_ow: rw + (hw + def.wheel_profile_shift) * m,
        alpha_wt: ((r_bp + r_bw) / c).acos(),
        beta_b: (b.tan() * at.cos()).atan(),
        c,
    }
}

/// Hand calculation of r_eq at the pitch point of the 1st pair: the transverse radii of
/// curvature there are the base-circle tangent lengths r_b tan α_wt, and eq. 3.17 gives
/// r_eq = ρ_p ρ_w / ((ρ_p + ρ_w) cos β_b). The pinion angle that puts the considered tooth
/// at the pitch point is its distance from the start of contact (the wheel's tip) divided by
/// r_bp (eq. 3.10 mapped back to the path).
#[test]
fn r_eq_at_the_pitch_point_matches_hand_calculation() {
    let def = reference();
    for index in [0, 3, 6] {
        let pair = &def.pairs[index];
        let h = hand(pair);
        let rho_p = h.r_bp * h.alpha_wt.tan();
        let rho_w = h.r_bw * h.alpha_wt.tan();
        let r_eq = rho_p * rho_w / ((rho_p + rho_w) * h.beta_b.cos());
        let start_to_pitch = (h.r_ow * h.r_ow - h.r_bw * h.r_bw).sqrt() - rho_w;
        let g = PairGeometry::from_def(pair, "p", "test").unwrap();
        let set = g.contacts(start_to_pitch / h.r_bp);
        let tooth = set.teeth[..set.count]
            .iter()
            .find(|t| (t.rho_wheel - rho_w).abs() < 1e-9)
            .unwrap_or_else(|| panic!("pair {index}: no tooth at the pitch point: {set:?}"));
        assert!(
            (tooth.rho_pinion - rho_p).abs() < 1e-9,
            "pair {index}: {} vs {rho_p}",
            tooth.rho_pinion
        );
        assert!(
            (tooth.r_eq / r_eq - 1.0).abs() < 1e-9,
            "pair {index}: r_eq {} vs hand {r_eq}",
            tooth.r_eq
        );
        // Eq. 3.20: l_j = 0 at the pitch point.
        assert!(g.pitch_point_distance(tooth).abs() < 1e-9);
    }
    // The numbers themselves for the 1st pair, worked out on paper from the TOML's data
    // (13/48 teeth, m_n 2.35 mm, β 26.5°, α_n 17.5°, 80.1 mm): r_bp = 16.0984 mm,
    // r_bw = 59.4402 mm, α_wt = 19.4291° (the TOML comments' 19.429°), ρ = r_b tan α_wt:
    // ρ_p = 5.6783 mm, ρ_w = 20.9661 mm, cos β_b = 0.90494 → r_eq = 4.9376 mm.
    let h = hand(&def.pairs[0]);
    for (what, value, paper) in [
        ("r_bp", h.r_bp, 16.0984),
        ("r_bw", h.r_bw, 59.4402),
        ("ρ_p", h.r_bp * h.alpha_wt.tan(), 5.6783),
        ("ρ_w", h.r_bw * h.alpha_wt.tan(), 20.9661),
    ] {
        assert!(
            (value * 1e3 - paper).abs() < 2e-4,
            "{what}: {} mm against {paper} mm",
            value * 1e3
        );
    }
    assert!((h.alpha_wt.to_degrees() - 19.4291).abs() < 1e-4);
    assert!((h.beta_b.cos() - 0.90494).abs() < 1e-5);
    // The loop above holds the model's tooth to this r_eq within 1e-9 m.
    let (rho_p, rho_w) = (h.r_bp * h.alpha_wt.tan(), h.r_bw * h.alpha_wt.tan());
    let r_eq = rho_p * rho_w / ((rho_p + rho_w) * h.beta_b.cos());
    assert!(
        (r_eq * 1e3 - 4.9376).abs() < 2e-4,
        "r_eq {} mm against 4.9376 mm",
        r_eq * 1e3
    );
}

/// At φ_p = 0 the considered tooth is at the start of contact (thesis point A, the wheel's
/// tip): ρ_w = √(r_ow² − r_bw²), and ρ_p = c_c sin α_wt − ρ_w > 0 (contact starts outside
/// the pinion's base circle; 1.875 mm for the 1st pair with its V-zero shift).
#[test]
fn contact_starts_at_the_wheel_tip() {
    let def = reference();
    let g = geometry();
    for (index, pair) in def.pairs.iter().enumerate() {
        let h = hand(pair);
        let wheel_path = (h.r_ow * h.r_ow - h.r_bw * h.r_bw).sqrt();
        let first = g.pairs[index].contacts(0.0).teeth[0];
        assert!((first.rho_wheel - wheel_path).abs() < 1e-12, "pair {index}");
        let rho_p = h.c * h.alpha_wt.sin() - wheel_path;
        assert!((first.rho_pinion - rho_p).abs() < 1e-12, "pair {index}");
        assert!(
            rho_p > 0.0,
            "pair {index}: contact starts inside the base circle"
        );
    }
    let first = g.pairs[0].contacts(0.0).teeth[0];
    assert!((first.rho_pinion * 1e3 - 1.875).abs() < 0.001);
}

/// L_act / L_pitch = ε_α + ε_β exactly (eq. 3.7–3.9: L_act sin(γ + β_b) / cos β_b =
/// Z_act + F_w tan β_b, and F_w tan β_b / p_tb = F_w sin β / (π m_n)); ε_β by hand from the
/// definition.
#[test]
fn diagonal_holds_total_contact_ratio_pitches() {
    let def = reference();
    let g = geometry();
    for (index, (pair, geo)) in def.pairs.iter().zip(&g.pairs).enumerate() {
        let eps_beta = pair.face_width_mm * (pair.helix_angle_deg * PI / 180.0).sin()
            / (PI * pair.normal_module_mm);
        assert!((geo.overlap_ratio - eps_beta).abs() < 1e-12, "pair {index}");
        let ratio = geo.diagonal_length / geo.diagonal_pitch;
        assert!(
            (ratio - (geo.transverse_contact_ratio + eps_beta)).abs() < 1e-9,
            "pair {index}: L_act/L_pitch = {ratio}"
        );
    }
}

/// Mean of `count` over one mesh cycle for the thesis's scheme. With ε = L_act / L_pitch and
/// the considered tooth at l uniform in [0, L_act) (eq. 3.6, 3.10), N(l) = 1 + ⌊l/L_pitch⌋ +
/// ⌊(L_act − l)/L_pitch⌋ (eq. 3.11–3.13), and E⌊l/d⌋ = (1/L) Σ_k (L − k d)⁺, so
/// E[N] = 1 + 2 Σ_{k=1..⌊ε⌋} (1 − k/ε). This is NOT ε = ε_α + ε_β (what a physical helical
/// mesh averages): every cycle restarts a tooth at the start of the diagonal. The count is
/// always ⌊ε⌋ or ⌊ε⌋ + 1.
#[test]
fn mean_contact_count_over_a_cycle_matches_the_diagonal_scheme() {
    let def = reference();
    let g = geometry();
    const SAMPLES: usize = 100_000;
    for (index, (pair, geo)) in def.pairs.iter().zip(&g.pairs).enumerate() {
        let eps_beta = pair.face_width_mm * (pair.helix_angle_deg * PI / 180.0).sin()
            / (PI * pair.normal_module_mm);
        let eps = geo.transverse_contact_ratio + eps_beta;
        let lower = eps.floor() as usize;
        let mut sum = 0usize;
        for i in 0..SAMPLES {
            let phi = (i as f64 + 0.5) / SAMPLES as f64 * geo.pinion_mesh_angle;
            let count = geo.contacts(phi).count;
            assert!(
                count == lower || count == lower + 1,
                "pair {index}: count {count} at φ = {phi}, ε = {eps}"
            );
            sum += count;
        }
        let mean = sum as f64 / SAMPLES as f64;
        let expected = 1.0 + 2.0 * (1..=lower).map(|k| 1.0 - k as f64 / eps).sum::<f64>();
        assert!(
            (mean - expected).abs() < 1e-3,
            "pair {index}: mean count {mean}, hand {expected}, ε = {eps}"
        );
        // The scheme averages ε_α + ε_β only when ε is an integer; the 1st pair
        // (ε = 1.45 + 1.148 = 2.598) averages 2.691, clearly more.
        if index == 0 {
            assert!(
                (mean - 2.691).abs() < 0.002 && mean - eps > 0.09,
                "{mean} {eps}"
            );
        }
    }
}

/// Every tooth: ρ_p + ρ_w = c_c sin α_wt, the position is on the path, r_eq > 0 follows
/// eq. 3.17, teeth are one diagonal pitch apart (L_pitch sin γ along the path) and ordered
/// from the start of contact.
#[test]
fn teeth_lie_on_the_path_one_diagonal_pitch_apart() {
    let def = reference();
    let g = geometry();
    for (index, (pair, geo)) in def.pairs.iter().zip(&g.pairs).enumerate() {
        let h = hand(pair);
        let action = h.c * h.alpha_wt.sin();
        let wheel_path = (h.r_ow * h.r_ow - h.r_bw * h.r_bw).sqrt();
        let z_act = geo.line_of_action_length;
        let spacing = geo.diagonal_pitch * z_act / geo.diagonal_length;
        for i in 0..97 {
            let phi = i as f64 / 97.0 * geo.pinion_mesh_angle;
            let set = geo.contacts(phi);
            let teeth = &set.teeth[..set.count];
            for t in teeth {
                assert!((t.rho_pinion + t.rho_wheel - action).abs() < 1e-12);
                let position = wheel_path - t.rho_wheel;
                assert!(position >= -1e-12 && position <= z_act + 1e-12);
                let r_eq = t.rho_pinion * t.rho_wheel / (action * h.beta_b.cos());
                assert!(
                    t.r_eq > 0.0 && (t.r_eq - r_eq).abs() < 1e-15,
                    "pair {index}"
                );
            }
            for w in teeth.windows(2) {
                let step = w[0].rho_wheel - w[1].rho_wheel;
                assert!((step - spacing).abs() < 1e-12, "pair {index}: step {step}");
            }
            // The considered tooth (eq. 3.10) is among them, at φ_p r_bp from the start.
            assert!(teeth
                .iter()
                .any(|t| (wheel_path - t.rho_wheel - phi * h.r_bp).abs() < 1e-12));
        }
    }
}

/// Eq. 3.6: the contact set depends only on φ_p modulo φ_mp, negative angles included.
#[test]
fn contacts_are_periodic_in_the_mesh_cycle() {
    let g = geometry();
    let geo = &g.pairs[1];
    let cycle = geo.pinion_mesh_angle;
    for i in 0..50 {
        let phi = (i as f64 + 0.3) / 50.0 * cycle;
        let base = geo.contacts(phi);
        for k in [-7.0, -1.0, 1.0, 3.0, 1000.0] {
            let other = geo.contacts(phi + k * cycle);
            assert_eq!(base.count, other.count, "φ = {phi}, k = {k}");
            for (a, b) in base.teeth.iter().zip(&other.teeth) {
                assert!((a.r_eq - b.r_eq).abs() < 1e-9 * a.r_eq.max(1e-3));
            }
        }
    }
}

/// Must not panic (nor give nonsense counts) for any input.
#[test]
fn contacts_never_panic() {
    let g = geometry();
    for geo in &g.pairs {
        for phi in [
            0.0,
            -0.0,
            -1e-300,
            -1e-18,
            f64::MIN_POSITIVE,
            1e300,
            -1e300,
            f64::MAX,
            f64::MIN,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            geo.pinion_mesh_angle,
            -geo.pinion_mesh_angle,
            geo.pinion_mesh_angle * (1.0 - f64::EPSILON),
        ] {
            let set = geo.contacts(phi);
            assert!(set.count >= 1 && set.count <= MAX_TEETH, "φ = {phi}");
            for t in &set.teeth[..set.count] {
                assert!(t.r_eq.is_finite() && t.r_eq > 0.0, "φ = {phi}: {t:?}");
            }
        }
    }
}

/// A spur pair (β = 0): ε_β = 0, L_pitch = p_tb / sin γ, count ⌊ε_α⌋ or ⌊ε_α⌋ + 1, r_eq is the
/// transverse one (cos β_b = 1).
#[test]
fn spur_pair_is_the_special_case() {
    let mut pair = reference().pairs[6].clone();
    pair.helix_angle_deg = 0.0;
    // Standard centre distance of a spur pair: (z_p + z_w) m / 2 = 66 mm.
    pair.centre_distance_mm = 66.0;
    let g = PairGeometry::from_def(&pair, "p", "test").unwrap();
    assert_eq!(g.overlap_ratio, 0.0);
    assert_eq!(g.base_helix_angle, 0.0);
    let sin_gamma = g.line_of_action_length / g.diagonal_length;
    assert!((g.diagonal_pitch - g.transverse_base_pitch / sin_gamma).abs() < 1e-15);
    let eps = g.transverse_contact_ratio;
    for i in 0..1000 {
        let set = g.contacts(i as f64 / 1000.0 * g.pinion_mesh_angle);
        assert!(set.count == eps.floor() as usize || set.count == eps.floor() as usize + 1);
        let t = set.teeth[0];
        let r_eq = t.rho_pinion * t.rho_wheel / (t.rho_pinion + t.rho_wheel);
        assert!((t.r_eq - r_eq).abs() < 1e-15);
    }
}

/// Figure 4.2: ε1 (at shaft 1), ε2 (at shaft 2) and the angle at the input shaft, computed
/// here independently by the law of cosines from the three centre distances, add up to π.
#[test]
fn epsilon_triangle_angles_sum_to_pi() {
    let def = reference();
    let g = geometry();
    let a1 = def.pairs[0].centre_distance_mm; // input – shaft 1
    let a2 = def.pairs[4].centre_distance_mm; // input – shaft 2
    let a3 = def.pairs[6].centre_distance_mm; // shaft 1 – shaft 2
    let at_input = ((a1 * a1 + a2 * a2 - a3 * a3) / (2.0 * a1 * a2)).acos();
    let [e1, e2] = g.epsilon;
    assert!(
        (e1 + e2 + at_input - PI).abs() < 1e-12,
        "{e1} {e2} {at_input}"
    );
    // Law of sines: sin ε1 / a2 = sin ε2 / a1 (each angle faces the other shaft's side).
    assert!((e1.sin() / a2 - e2.sin() / a1).abs() < 1e-12);
    // The values stated in the data file's comments.
    assert!(
        (e1.to_degrees() - 58.16).abs() < 0.01,
        "{}",
        e1.to_degrees()
    );
    assert!(
        (e2.to_degrees() - 65.81).abs() < 0.01,
        "{}",
        e2.to_degrees()
    );
}

/// Given ε in the definition overrides the triangle.
#[test]
fn epsilon_from_the_definition_wins() {
    let mut def = reference();
    def.shafts[1].epsilon_deg = Some(40.0);
    let g = TransmissionGeometry::from_def(&def, "test").unwrap();
    assert!((g.epsilon[1] - 40.0_f64.to_radians()).abs() < 1e-15);
    assert!((g.epsilon[0].to_degrees() - 58.16).abs() < 0.01);
}

/// Derived scalars against their definitions: base pitch equal on both gears, operating
/// pitch radii in the tooth ratio summing to the centre distance, mesh angles (eq. 3.5),
/// gap factor, contact-line length.
#[test]
fn derived_scalars_are_consistent() {
    let def = reference();
    let g = geometry();
    for (pair, geo) in def.pairs.iter().zip(&g.pairs) {
        let h = hand(pair);
        assert!((geo.pinion_base_radius - h.r_bp).abs() < 1e-15);
        assert!((geo.wheel_base_radius - h.r_bw).abs() < 1e-15);
        let p_w = 2.0 * PI * h.r_bw / f64::from(pair.wheel_teeth);
        assert!((geo.transverse_base_pitch - p_w).abs() < 1e-15);
        assert!(
            (geo.pinion_pitch_radius + geo.wheel_pitch_radius - h.c).abs() < 1e-12,
            "operating pitch radii add up to the centre distance"
        );
        assert!((geo.pinion_pitch_radius / geo.wheel_pitch_radius - geo.ratio()).abs() < 1e-12);
        assert!((geo.pinion_mesh_angle * h.r_bp - geo.wheel_mesh_angle * h.r_bw).abs() < 1e-15);
        // The gap per radian of the wheel is the normal approach of involute flanks,
        // r_bw cos β_b (transverse r_bw Δφ along the line of action, into the normal plane by
        // cos β_b), whatever the profile shift; s is taken at the operating pitch radius.
        assert!(
            (geo.gap_factor * geo.wheel_pitch_radius - h.r_bw * h.beta_b.cos()).abs() < 1e-15,
            "{}: gap per wheel radian",
            pair.name
        );
        assert!((geo.gap_factor - h.alpha_wt.cos() * h.beta_b.cos()).abs() < 1e-15);
        // The radial share of the normal force at the operating pitch point.
        assert!((geo.radial_force_factor() - h.alpha_wt.sin() * h.beta_b.cos()).abs() < 1e-15);
        // The printed factor cos α_n cos β is cos α_t cos β_b; it is the same number at the
        // standard centre distance (the reverse pair, no profile shift), and not on the
        // profile-shifted 3rd pair (α_wt 22.7° against α_t 19.7°).
        let an = pair.normal_pressure_angle_deg.to_radians();
        let b = pair.helix_angle_deg.to_radians();
        assert!((geo.printed_gap_factor - an.cos() * b.cos()).abs() < 1e-15);
        let at = (an.tan() / b.cos()).atan();
        assert!((geo.printed_gap_factor - at.cos() * h.beta_b.cos()).abs() < 1e-15);
        assert!(
            (geo.contact_line_length - pair.face_width_mm / 1000.0 / h.beta_b.cos()).abs() < 1e-15
        );
        assert!((geo.normal_backlash - pair.backlash_um * 1e-6).abs() < 1e-18);
    }
    let (reverse, third) = (&g.pairs[6], &g.pairs[2]);
    assert!((reverse.gap_factor / reverse.printed_gap_factor - 1.0).abs() < 1e-4);
    assert!(third.gap_factor / third.printed_gap_factor < 0.99);
}

/// The harmonics of the contact count over one mesh cycle against their closed form. With
/// x = φ / φ_mp uniform in [0, 1) the count is N(x) = 1 + ⌊ε x⌋ + ⌊ε (1 − x)⌋ (eq. 3.10–3.13,
/// ε = ε_α + ε_β), a sum of unit steps at x = k/ε and x = 1 − k/ε (k = 1 … ⌊ε⌋), whose Fourier
/// coefficients are c_n = −Σ_k sin(2π n k / ε) / (π n) for n ≥ 1, and c_0 = E[N] of
/// `mean_contact_count_over_a_cycle_matches_the_diagonal_scheme`. So the count ripples at the
/// harmonics of f_roll next to ε, and hardly at all where ε is close to a whole number.
#[test]
fn contact_count_harmonics_match_the_closed_form() {
    let g = geometry();
    for (index, geo) in g.pairs.iter().enumerate() {
        let eps = geo.diagonal_length / geo.diagonal_pitch;
        let steps = eps.floor() as usize;
        let mean = 1.0 + 2.0 * (1..=steps).map(|k| 1.0 - k as f64 / eps).sum::<f64>();
        let measured = geo.mesh_cycle_harmonics::<6>(20_000, |c| c.count as f64);
        for (n, &a) in (1..=6).zip(&measured) {
            let c_n: f64 = -(1..=steps)
                .map(|k| (2.0 * PI * n as f64 * k as f64 / eps).sin())
                .sum::<f64>()
                / (PI * n as f64);
            let expected = 2.0 * c_n.abs() / mean;
            assert!(
                (a - expected).abs() < 2e-3,
                "pair {index}, harmonic {n}: {a} against the closed form {expected} (ε = {eps})"
            );
        }
    }
}

/// On the reference transaxle the film's mesh forcing Σ r_eq u
/// (`PairGeometry::rolling_forcing_harmonics`) is strongest at the harmonic of f_roll where
/// converged runs put each pair's film peak: the 3rd for the 4th, 5th and 6th pairs and the 2nd
/// for the reverse pair (docs/performance.md, "Session 11": film spectra at 810 and 1500 rpm,
/// computed by integrating the model, not from this function; on other gearboxes the film's
/// response can pick another of the candidates, README "Which harmonic, and why"). For every
/// pair it is one of the two whole numbers next to ε = ε_α + ε_β.
#[test]
fn film_forcing_is_strongest_where_converged_films_peak() {
    let g = geometry();
    let strongest = |a: [f64; 6]| {
        (1..=6).zip(a).fold(
            (0, 0.0),
            |best, (n, x)| if x > best.1 { (n, x) } else { best },
        )
    };
    for (index, geo) in g.pairs.iter().enumerate() {
        let eps = geo.diagonal_length / geo.diagonal_pitch;
        let (n, a) = strongest(geo.rolling_forcing_harmonics::<6>(4096));
        assert!(
            n == eps.floor() as usize || n == eps.ceil() as usize,
            "pair {index}: strongest harmonic {n} ({a}), ε = {eps}"
        );
        let expected = match index {
            3..=5 => Some(3),
            6 => Some(2),
            _ => None,
        };
        if let Some(e) = expected {
            assert_eq!(n, e, "pair {index}: strongest harmonic {n} ({a})");
        }
        // Sampling converges: 4096 and 16 384 positions agree.
        let finer = geo.rolling_forcing_harmonics::<6>(16_384);
        let coarse = geo.rolling_forcing_harmonics::<6>(4096);
        for (x, y) in coarse.iter().zip(&finer) {
            assert!(
                (x - y).abs() < 2e-3,
                "pair {index}: {coarse:?} against {finer:?}"
            );
        }
    }
}
