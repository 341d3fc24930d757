//! Lubricant viscosity from temperature. The thesis gives four isoviscous operating points
//! (sections 3.8 and 6.3: 0.1154 Pa·s at 20 °C, 0.09512 at 24.2 °C, 0.05122 at 39.4 °C, 0.0152
//! at 80 °C) but no law; oils are specified by ν40, ν100 and density. Two laws are offered:
//!
//! - **Vogel** η = a · exp(b / (T + c)), T in °C, three parameters (fits the four thesis points
//!   within 0.03 % with a = 9.486e-5 Pa·s, b = 1067.45 °C, c = 130.27 °C);
//! - **Walther / ASTM D341** log10 log10(ν + 0.7) = A − B log10(T_K), from ν40 and ν100
//!   [mm²/s], with η = ν ρ(T) and ρ(T) = ρ15 (1 − α_ρ (T − 15 °C)), α_ρ = 6.4e-4 /K (a typical
//!   mineral/synthetic gear-oil expansion coefficient; an assumption of this crate, not from the
//!   thesis, which gives viscosities only: it moves η by 1.6 % between 15 and 40 °C, and the
//!   Vogel law, which the reference uses, does not use it).
//!
//! Each law has a stated validity range; a temperature outside it is an error, never an
//! extrapolation.

use crate::error::Error;
use crate::transmission::{DefinitionError, LubricantDef};

/// Thermal expansion coefficient of the density used with the Walther law [1/K].
pub const DENSITY_EXPANSION: f64 = 6.4e-4;

/// A viscosity law with its validity range.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ViscosityLaw {
    /// η = a exp(b / (T + c)) [Pa·s], T in °C.
    Vogel {
        a: f64,
        b: f64,
        c: f64,
        t_min: f64,
        t_max: f64,
    },
    /// ASTM D341: log10 log10(ν + 0.7) = a_w − b_w log10(T + 273.15), ν in mm²/s.
    Walther {
        a_w: f64,
        b_w: f64,
        density_15: f64,
        t_min: f64,
        t_max: f64,
    },
}

fn def_err(origin: &str, field: &str, value: f64, rule: &str) -> DefinitionError {
    DefinitionError {
        origin: origin.to_string(),
        field: format!("lubricant.{field}"),
        value: format!("{value}"),
        rule: rule.to_string(),
    }
}

impl ViscosityLaw {
    /// Build the law of a definition's `[lubricant]` table.
    pub fn from_def(def: &LubricantDef, origin: &str) -> Result<Self, DefinitionError> {
        match *def {
            LubricantDef::Vogel {
                a,
                b,
                c,
                t_min_c,
                t_max_c,
            } => {
                if !(a.is_finite() && a > 0.0) {
                    return Err(def_err(origin, "a", a, "must be finite and > 0 [Pa·s]"));
                }
                if !b.is_finite() {
                    return Err(def_err(origin, "b", b, "must be finite [°C]"));
                }
                if !(t_min_c.is_finite() && t_max_c.is_finite() && t_min_c < t_max_c) {
                    return Err(def_err(
                        origin,
                        "t_min_c",
                        t_min_c,
                        "validity range must be finite with t_min_c < t_max_c",
                    ));
                }
                if !(c.is_finite() && t_min_c + c > 0.0) {
                    return Err(def_err(
                        origin,
                        "c",
                        c,
                        "must be finite with t_min_c + c > 0 (the law has a pole at T = −c)",
                    ));
                }
                Ok(ViscosityLaw::Vogel {
                    a,
                    b,
                    c,
                    t_min: t_min_c,
                    t_max: t_max_c,
                })
            }
            LubricantDef::Walther {
                nu40_mm2s,
                nu100_mm2s,
                density_kg_m3,
                t_min_c,
                t_max_c,
            } => {
                if !(nu100_mm2s.is_finite() && nu100_mm2s >= 2.0) {
                    return Err(def_err(
                        origin,
                        "nu100_mm2s",
                        nu100_mm2s,
                        "must be finite and ≥ 2 mm²/s (ASTM D341's simple form)",
                    ));
                }
                if !(nu40_mm2s.is_finite() && nu40_mm2s > nu100_mm2s) {
                    return Err(def_err(
                        origin,
                        "nu40_mm2s",
                        nu40_mm2s,
                        "must be finite and greater than nu100_mm2s",
                    ));
                }
                if !(density_kg_m3.is_finite() && density_kg_m3 > 0.0) {
                    return Err(def_err(
                        origin,
                        "density_kg_m3",
                        density_kg_m3,
                        "must be finite and > 0",
                    ));
                }
                if !(t_min_c.is_finite() && t_max_c.is_finite() && t_min_c < t_max_c) {
                    return Err(def_err(
                        origin,
                        "t_min_c",
                        t_min_c,
                        "validity range must be finite with t_min_c < t_max_c",
                    ));
                }
                let z40 = (nu40_mm2s + 0.7).log10().log10();
                let z100 = (nu100_mm2s + 0.7).log10().log10();
                let l40 = (40.0f64 + 273.15).log10();
                let l100 = (100.0f64 + 273.15).log10();
                let b_w = (z40 - z100) / (l100 - l40);
                let a_w = z40 + b_w * l40;
                Ok(ViscosityLaw::Walther {
                    a_w,
                    b_w,
                    density_15: density_kg_m3,
                    t_min: t_min_c,
                    t_max: t_max_c,
                })
            }
        }
    }

    /// Validity range [°C].
    pub fn valid_range(&self) -> (f64, f64) {
        match *self {
            ViscosityLaw::Vogel { t_min, t_max, .. }
            | ViscosityLaw::Walther { t_min, t_max, .. } => (t_min, t_max),
        }
    }

    /// The error [`ViscosityLaw::viscosity`] gives for `temperature_c` [°C], without
    /// computing the viscosity: outside the validity range or not finite.
    #[inline]
    pub fn check_temperature(&self, temperature_c: f64) -> Result<(), Error> {
        let (lo, hi) = self.valid_range();
        if temperature_c.is_finite() && temperature_c >= lo && temperature_c <= hi {
            return Ok(());
        }
        Err(Error::value(
            "oil_temperature",
            format!("{temperature_c} °C"),
            format!("outside the viscosity law's validity range [{lo}, {hi}] °C"),
        ))
    }

    /// Dynamic viscosity η0 [Pa·s] at `temperature_c` [°C]; an error outside the validity
    /// range or for a non-finite temperature.
    pub fn viscosity(&self, temperature_c: f64) -> Result<f64, Error> {
        self.check_temperature(temperature_c)?;
        Ok(match *self {
            ViscosityLaw::Vogel { a, b, c, .. } => a * (b / (temperature_c + c)).exp(),
            ViscosityLaw::Walther {
                a_w,
                b_w,
                density_15,
                ..
            } => {
                let z = 10f64.powf(10f64.powf(a_w - b_w * (temperature_c + 273.15).log10()));
                let nu_mm2s = z - 0.7;
                let density = density_15 * (1.0 - DENSITY_EXPANSION * (temperature_c - 15.0));
                nu_mm2s * 1e-6 * density
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn thesis_vogel() -> ViscosityLaw {
        ViscosityLaw::from_def(
            &LubricantDef::Vogel {
                a: 9.486e-5,
                b: 1067.45,
                c: 130.27,
                t_min_c: -20.0,
                t_max_c: 150.0,
            },
            "test",
        )
        .unwrap()
    }

    /// The four thesis operating points (sections 3.8, 6.3) within 0.03 %, the fit's stated
    /// accuracy (measured −0.021 to −0.008 %).
    #[test]
    fn vogel_reproduces_thesis_points() {
        let law = thesis_vogel();
        for (t, eta) in [
            (20.0, 0.1154),
            (24.2, 0.09512),
            (39.4, 0.05122),
            (80.0, 0.0152),
        ] {
            let got = law.viscosity(t).unwrap();
            assert!(
                (got / eta - 1.0).abs() < 3e-4,
                "at {t} °C: {got} vs thesis {eta}"
            );
        }
    }

    #[test]
    fn out_of_range_is_an_error_naming_the_variable() {
        let law = thesis_vogel();
        for t in [-30.0, 151.0, f64::NAN, f64::INFINITY] {
            let e = law.viscosity(t).unwrap_err().to_string();
            assert!(
                e.contains("oil_temperature") && e.contains("validity range"),
                "{e}"
            );
        }
    }

    /// Walther with the ν40/ν100 quoted in the shared reference notes (59.5, 12 mm²/s, 860
    /// kg/m³) reproduces its own two defining points exactly and the thesis points within 1 %
    /// (a different law through the same oil: −0.3 to +0.5 % when written).
    #[test]
    fn walther_hits_its_defining_points() {
        let law = ViscosityLaw::from_def(
            &LubricantDef::Walther {
                nu40_mm2s: 59.5,
                nu100_mm2s: 12.0,
                density_kg_m3: 860.0,
                t_min_c: -20.0,
                t_max_c: 150.0,
            },
            "test",
        )
        .unwrap();
        let rho40 = 860.0 * (1.0 - DENSITY_EXPANSION * 25.0);
        let rho100 = 860.0 * (1.0 - DENSITY_EXPANSION * 85.0);
        let e40 = law.viscosity(40.0).unwrap();
        let e100 = law.viscosity(100.0).unwrap();
        assert!((e40 / (59.5e-6 * rho40) - 1.0).abs() < 1e-9);
        assert!((e100 / (12.0e-6 * rho100) - 1.0).abs() < 1e-9);
        for (t, eta) in [(20.0, 0.1154), (39.4, 0.05122), (80.0, 0.0152)] {
            let got = law.viscosity(t).unwrap();
            assert!((got / eta - 1.0).abs() < 0.01, "at {t} °C: {got} vs {eta}");
        }
    }

    #[test]
    fn bad_law_parameters_are_rejected() {
        let e = ViscosityLaw::from_def(
            &LubricantDef::Walther {
                nu40_mm2s: 10.0,
                nu100_mm2s: 12.0,
                density_kg_m3: 860.0,
                t_min_c: 0.0,
                t_max_c: 100.0,
            },
            "f.toml",
        )
        .unwrap_err();
        assert!(e.field.contains("nu40_mm2s"), "{e}");
    }
}
