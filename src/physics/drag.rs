//! Resistive forces, thesis section 3.6: Petrov drag in the loose wheel's bore (eq. 3.27–3.28)
//! and hydrodynamic flank friction (eq. 3.40).

use crate::transmission::PetrovForm;

/// Petrov drag coefficient c_d [N·m·s/rad] such that the drag torque on the wheel is
/// T_drag = −c_d φ̇_w, linear in the wheel speed. Eq. 3.28 as printed also has an output-shaft
/// term, T_drag = −c_d (φ̇_w + φ̇_os/(2π)·r_os/(r_os + C)). The output shafts do not turn at
/// idle (φ̇_os = 0), so the model leaves it out, together with the question its sign and its
/// 1/(2π) raise: a journal's shear follows the relative speed φ̇_w − φ̇_os.
///
/// - Printed form, eq. 3.27–3.28: F_p = π η0 v l1 r_os / C with
///   v = ½ [(r_os + C) φ̇_w + r_os φ̇_os / (2π)], applied at r_os (eq. 3.1):
///   T = F_p r_os = (π/2) η0 (r_os + C) l1 r_os² φ̇_w / C (output shaft at rest at idle).
/// - Textbook concentric journal (Petrov): T = 2π η0 r_os³ l1 φ̇_w / C, about 4× the printed
///   form (thesis errata 5).
///
/// The default form (`PetrovForm`'s default, a transmission file without `[drag]`) is the
/// printed one; the reference transaxle declares `petrov = "textbook"` and was calibrated with
/// it (README departure 5 and *Calibration*).
pub fn petrov_coefficient(
    form: PetrovForm,
    viscosity: f64,
    bore_radius: f64,
    bore_length: f64,
    clearance: f64,
) -> f64 {
    match form {
        PetrovForm::Printed => {
            0.5 * std::f64::consts::PI
                * viscosity
                * (bore_radius + clearance)
                * bore_length
                * bore_radius
                * bore_radius
                / clearance
        }
        PetrovForm::Textbook => {
            2.0 * std::f64::consts::PI * viscosity * bore_radius.powi(3) * bore_length / clearance
        }
    }
}

/// Hydrodynamic flank friction of one tooth pair, eq. 3.40 (fully flooded, half-Sommerfeld):
/// F_f = π η0 L |u_s| √r_eq / √(2h) \[N\]. `sliding_speed` is u_s of eq. 3.22.
///
/// The scalar form, one tooth at a time. The model sums the same per flank in its lanes
/// (π η0 L Σ |u_s| √r_eq / √(2h), [`crate::physics::film::FlankSums::slide`]);
/// `tests/physics.rs::flank_friction_matches_eq_3_40_tooth_by_tooth` checks the two against
/// each other.
#[inline]
pub fn flank_friction(
    viscosity: f64,
    contact_length: f64,
    sliding_speed: f64,
    r_eq: f64,
    film: f64,
) -> f64 {
    std::f64::consts::PI * viscosity * contact_length * sliding_speed.abs() * r_eq.sqrt()
        / (2.0 * film).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand calculation from the shared reference notes: the 1st wheel (R = 24 mm, L = 19 mm,
    /// C = 30 µm) at 217 rpm has about 0.14 N·m of textbook Petrov drag at 20 °C
    /// (η = 0.1154 Pa·s) and 0.019 N·m at 80 °C (η = 0.0152 Pa·s).
    #[test]
    fn petrov_matches_hand_calculation() {
        let w = 217.0 * std::f64::consts::PI / 30.0;
        // 2π · 0.1154 · 0.024³ · 0.019 · 22.72 / 30e-6 = 0.1443 N·m (by hand).
        let t20 = petrov_coefficient(PetrovForm::Textbook, 0.1154, 0.024, 0.019, 30e-6) * w;
        assert!((t20 - 0.1443).abs() < 0.002, "{t20}");
        let t80 = petrov_coefficient(PetrovForm::Textbook, 0.0152, 0.024, 0.019, 30e-6) * w;
        assert!((t80 - 0.0190).abs() < 0.0005, "{t80}");
        // Printed form: (π/2) η (R + C) L R² ω / C = 0.03612 N·m at 20 °C (by hand),
        // i.e. (R + C)/(4R) = 0.2503 of the textbook value.
        let p20 = petrov_coefficient(PetrovForm::Printed, 0.1154, 0.024, 0.019, 30e-6) * w;
        assert!((p20 / t20 - 0.024030 / (4.0 * 0.024)).abs() < 1e-9);
        assert!((p20 - 0.03612).abs() < 0.0005, "{p20}");
    }

    /// Eq. 3.40 by hand: π · 0.05 · 0.02 · 1.0 · √0.005 / √(2·5e-6) = 0.07025 N.
    #[test]
    fn flank_friction_matches_hand_calculation() {
        let f = flank_friction(0.05, 0.02, -1.0, 0.005, 5e-6);
        assert!((f - 0.070248).abs() < 1e-5, "{f}");
    }
}
