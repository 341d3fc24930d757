//! Bearing restoring forces, thesis section 4.4 (eq. 4.16–4.21): Hertzian line contact of
//! tapered roller bearings, exponent 10/9, with radial clearance; plus a preloaded variant.

use crate::transmission::{BearingDef, DefinitionError};

/// The Hertz exponent 10/9 of eq. 4.16 (printed as 1.11).
pub const HERTZ_EXPONENT: f64 = 10.0 / 9.0;

/// A bearing's load–deflection law in one radial direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bearing {
    /// K_k of eq. 4.18 in SI: N / m^(10/9).
    pub stiffness: f64,
    /// Radial clearance Δ_k [m] (eq. 4.19).
    pub clearance: f64,
    /// Preload deflection p [m]: both rows in contact at rest (0 = none).
    pub preload: f64,
}

/// Eq. 4.18 from roller data, converted from Harris's units. Harris's constant (eq. 4.16–4.17)
/// is for newtons and millimetres: Λ[N] = (l[mm]^(8/9) m cos γ / 1.12e-4) · δ[mm]^(10/9).
/// With δ[mm] = 1000 δ[m]: K_SI = K_mm · 1000^(10/9) (thesis errata 6).
pub fn harris_stiffness(roller_length: f64, rollers: u32, contact_angle: f64) -> f64 {
    let l_mm = roller_length * 1e3;
    let k_mm = l_mm.powf(8.0 / 9.0) * f64::from(rollers) * contact_angle.cos() / 1.12e-4;
    k_mm * 1000f64.powf(HERTZ_EXPONENT)
}

impl Bearing {
    /// From a definition entry (`bearings[index]`).
    pub fn from_def(def: &BearingDef, index: usize, origin: &str) -> Result<Self, DefinitionError> {
        let field = |f: &str| format!("bearings[{index}] ({}).{f}", def.name);
        let err = |f: &str, v: String, rule: &str| DefinitionError {
            origin: origin.to_string(),
            field: field(f),
            value: v,
            rule: rule.to_string(),
        };
        let stiffness = match (def.stiffness, def.roller_length_mm, def.rollers, def.contact_angle_deg) {
            (Some(k), None, None, None) => k,
            (None, Some(l), Some(m), Some(g)) => {
                if !(l.is_finite() && l > 0.0) {
                    return Err(err("roller_length_mm", format!("{l}"), "must be finite and > 0"));
                }
                if m == 0 {
                    return Err(err("rollers", "0".into(), "must be at least 1"));
                }
                if !(g.is_finite() && (0.0..90.0).contains(&g)) {
                    return Err(err("contact_angle_deg", format!("{g}"), "must be in [0, 90) degrees"));
                }
                harris_stiffness(l * 1e-3, m, g.to_radians())
            }
            _ => {
                return Err(err(
                    "stiffness",
                    format!("{:?}", def.stiffness),
                    "give either `stiffness` alone or all of roller_length_mm, rollers, contact_angle_deg",
                ))
            }
        };
        if !(stiffness.is_finite() && stiffness > 0.0) {
            return Err(err(
                "stiffness",
                format!("{stiffness}"),
                "must be finite and > 0 [N/m^(10/9)]",
            ));
        }
        let clearance = def.radial_clearance_um * 1e-6;
        let preload = def.preload_um * 1e-6;
        if !(clearance.is_finite() && clearance >= 0.0) {
            return Err(err(
                "radial_clearance_um",
                format!("{}", def.radial_clearance_um),
                "must be finite and ≥ 0",
            ));
        }
        if !(preload.is_finite() && preload >= 0.0) {
            return Err(err(
                "preload_um",
                format!("{}", def.preload_um),
                "must be finite and ≥ 0",
            ));
        }
        if clearance > 0.0 && preload > 0.0 {
            return Err(err(
                "preload_um",
                format!("{}", def.preload_um),
                "a bearing has either a radial clearance or a preload, not both",
            ));
        }
        Ok(Self {
            stiffness,
            clearance,
            preload,
        })
    }

    /// Restoring force Λ(d) [N] and its derivative dΛ/dd [N/m] at shaft displacement d [m].
    ///
    /// With clearance (eq. 4.19, 4.21): Λ = −sign(d) K (|d| − Δ)^(10/9) for |d| > Δ, else 0 —
    /// continuous at the edge of the clearance, with zero slope there.
    /// With preload p (two rows pressed together by p at rest, each following eq. 4.18):
    /// Λ = −K [(p + d)₊^(10/9) − (p − d)₊^(10/9)].
    #[inline]
    pub fn force(&self, d: f64) -> (f64, f64) {
        let k = self.stiffness;
        // x^(10/9) = x · x^(1/9): one root per row serves the force and its slope.
        let ninth = |x: f64| {
            if x > 0.0 {
                x.powf(HERTZ_EXPONENT - 1.0)
            } else {
                0.0
            }
        };
        if self.preload > 0.0 {
            let a = (self.preload + d).max(0.0);
            let b = (self.preload - d).max(0.0);
            let (ra, rb) = (ninth(a), ninth(b));
            let f = -k * (a * ra - b * rb);
            let df = -k * HERTZ_EXPONENT * (ra + rb);
            (f, df)
        } else {
            let pen = d.abs() - self.clearance;
            if pen <= 0.0 {
                (0.0, 0.0)
            } else {
                let r = ninth(pen);
                let f = -d.signum() * k * pen * r;
                let df = -k * HERTZ_EXPONENT * r;
                (f, df)
            }
        }
    }

    /// Tangent stiffness −dΛ/dd at d = 0 [N/m] (used by the eigen-analysis, eq. 4.24).
    pub fn stiffness_at_rest(&self) -> f64 {
        -self.force(0.0).1
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Hand calculation of eq. 4.18: l = 15 mm, m = 20, γ = 15°:
    /// 15^(8/9) = 11.102, × 20 × cos 15° (0.96593) / 1.12e-4 = 1.9149e6 N/mm^(10/9);
    /// × 1000^(10/9) = 2154.43 → 4.1256e9 N/m^(10/9).
    #[test]
    fn harris_units() {
        let k = harris_stiffness(0.015, 20, 15f64.to_radians());
        assert!((k / 4.1256e9 - 1.0).abs() < 1e-3, "{k}");
    }

    #[test]
    fn clearance_zone_and_continuity() {
        let b = Bearing {
            stiffness: 1.2e9,
            clearance: 10e-6,
            preload: 0.0,
        };
        assert_eq!(b.force(0.0), (0.0, 0.0));
        assert_eq!(b.force(9.9e-6).0, 0.0);
        assert_eq!(b.force(-10e-6).0, 0.0);
        // Continuous at the edge: just outside, the force is tiny.
        let (f, _) = b.force(10e-6 + 1e-12);
        assert!(f < 0.0 && f.abs() < 1.2e9 * 1e-12f64.powf(HERTZ_EXPONENT) * 1.0001);
        // Hand value: 5 µm past the clearance: 1.2e9 · (5e-6)^(10/9) = 1.2e9 · 1.2879e-6 = 1545.5 N.
        let (f, df) = b.force(15e-6);
        assert!((f + 1545.5).abs() < 1.0, "{f}");
        // Derivative against a central difference.
        let e = 1e-10;
        let num = (b.force(15e-6 + e).0 - b.force(15e-6 - e).0) / (2.0 * e);
        assert!((df / num - 1.0).abs() < 1e-6);
        // Odd symmetry.
        assert_eq!(b.force(-15e-6).0, -f);
    }

    #[test]
    fn preload_has_stiffness_at_rest() {
        let b = Bearing {
            stiffness: 5.7e8,
            clearance: 0.0,
            preload: 5e-6,
        };
        // 2 · (10/9) · 5.7e8 · (5e-6)^(1/9) = 2 · 1.1111 · 5.7e8 · 0.25765 = 3.2636e8 N/m.
        assert!((b.stiffness_at_rest() / 3.2636e8 - 1.0).abs() < 1e-3);
        assert_eq!(b.force(0.0).0, 0.0);
        // Beyond the preload only one row carries load: eq. 4.18 with δ = p + d.
        let (f, _) = b.force(8e-6);
        assert!((f + 5.7e8 * 13e-6f64.powf(HERTZ_EXPONENT)).abs() < 1e-6);
    }
}
