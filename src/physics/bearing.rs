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
    /// Radial clearance Δ_k \[m\] (eq. 4.19).
    pub clearance: f64,
    /// Preload deflection p \[m\]: both rows in contact at rest (0 = none).
    pub preload: f64,
}

/// 2^(−r/9) for r = 0 … 8 (starting values of [`ninth_roots`]; Newton corrects their rounding).
const INVERSE_NINTH_ROOT_OF_POWERS_OF_TWO: [f64; 9] = [
    1.0,
    0.925_874_712_287_290_5,
    0.857_243_982_853_072_8,
    0.793_700_525_984_099_8,
    0.734_867_246_137_799_4,
    0.680_395_000_087_188_5,
    0.629_960_524_947_436_6,
    0.583_264_519_788_058_3,
    0.540_029_869_446_153,
];

/// x^(1/9) for finite x > 0 (the root of the Hertz law 4.16, x^(10/9) = x · x^(1/9)),
/// within 1e-15 of the exact root (tested over every binade). Zero, negative or non-finite x
/// give NaN. One lane of [`ninth_roots`]; a numerical kernel, not an equation of the thesis.
#[inline(always)]
pub fn ninth_root(x: f64) -> f64 {
    ninth_roots([x])[0]
}

/// x^(1/9) of every lane (see [`ninth_root`]). The eight row roots of one evaluation of the
/// equations of motion (two rows of four shaft coordinates) are taken together, so that
/// their Newton steps run as vector operations (the arithmetic after the exponent split is
/// the same for every lane); eight libm `pow` calls were a fifth of an evaluation.
///
/// Method: x = 2^(9k + r) m with m ∈ [1, 2), r ∈ 0 … 8, so x^(1/9) = 2^k z^(1/9) with
/// z = 2^r m ∈ [1, 512). The inverse root y ≈ z^(−1/9) starts from a degree-4 polynomial in m
/// (Chebyshev fit of m^(−1/9) on [1, 2], relative error e₀ below 1e-5) times 2^(−r/9), and
/// takes one Newton step y ← y + y (1 − z y⁹)/9, which needs no division and leaves the
/// relative error at −5 e₀² (below 5e-10). Then z^(1/9) = z y⁸, refined with the same
/// residual t = z y⁹: z^(1/9) = z y⁸ t^(−8/9) ≈ z y⁸ (1 − (8/9)(t − 1)), which leaves
/// −68 e₁² (below 2e-17, a sixth of an ulp) before the rounding of these few operations.
/// Subnormal x is scaled by 2^54 first (54 = 6 · 9).
///
/// The latency matters more than the operation count here: every evaluation waits for these
/// roots (about 60 dependent operations until session 22 cost 30 ns of a 240 ns thesis step
/// on a Zen 5 host, measured by leaving them out). So the work is arranged as a short chain:
/// the exponent's 2^(−r/9) is picked by a tree of selections rather than a row of them, the
/// polynomial is evaluated by Estrin's scheme rather than Horner's, the products that do not
/// depend on the Newton step (z y, y/9, z 2^k) are formed beside it, and the second Newton
/// step of the session-22 kernel is gone (the refinement above already brings one step's
/// error below rounding): about 25 dependent operations (docs/performance.md, "Session 23").
#[inline(always)]
pub fn ninth_roots<const L: usize>(x: [f64; L]) -> [f64; L] {
    const TWO52: f64 = 4_503_599_627_370_496.0;
    const MANTISSA: u64 = (1u64 << 52) - 1;
    const SEED: [f64; 9] = INVERSE_NINTH_ROOT_OF_POWERS_OF_TWO;
    let mut z = [1.0; L];
    let mut m = [1.0; L];
    let mut seed = [1.0; L];
    let mut scale = [f64::NAN; L];
    // Exponent split, branch-free (integer work on the bits and whole numbers held exactly as
    // f64, so that it vectorises like the rest).
    for i in 0..L {
        let xi = x[i];
        let valid = xi > 0.0 && xi < f64::INFINITY;
        let subnormal = xi < f64::MIN_POSITIVE;
        let xs = if !valid {
            1.0 // z = m = 1 (a harmless root), scale NaN
        } else if subnormal {
            xi * 18_014_398_509_481_984.0 // 2^54
        } else {
            xi
        };
        let bits = xs.to_bits();
        // The exponent e: the biased field e + 1023 ∈ [1, 2046] as the low bits of 2^52 + n,
        // minus 2^52 + 1023 (both whole numbers below 2^53: exact). Then e = 9k + r with
        // r ∈ 0 … 8 (e/9 is never within rounding of a whole number unless it is one).
        let field = f64::from_bits(((bits >> 52) & 0x7ff) | TWO52.to_bits());
        let exponent = field - (TWO52 + 1023.0);
        // Exact for every e in [−1082, 1023]: 9n · fl(1/9) rounds back to n (the root test
        // over every binade covers each exponent).
        let k = (exponent * (1.0 / 9.0)).floor();
        let r = exponent - 9.0 * k;
        // 2^j for a whole j with j + 1023 ∈ [1, 2046]: the low bits of 2^52 + j + 1023
        // shifted into the exponent field.
        let power_of_two = |j: f64| f64::from_bits((TWO52 + (j + 1023.0)).to_bits() << 52);
        let mantissa_bits = bits & MANTISSA;
        m[i] = f64::from_bits(mantissa_bits | (1023u64 << 52));
        // z = 2^r m, exactly.
        z[i] = m[i] * power_of_two(r);
        // 2^(−r/9) from the table by a tree of selections (three levels, from comparisons
        // made side by side). Spelled out on purpose: the two halves written as one closure
        // gave the same bits but +845 instructions per production substep in the AVX2 copy
        // (session 23's review).
        let low = if r >= 2.0 {
            if r >= 3.0 {
                SEED[3]
            } else {
                SEED[2]
            }
        } else if r >= 1.0 {
            SEED[1]
        } else {
            SEED[0]
        };
        let high = if r >= 6.0 {
            if r >= 7.0 {
                SEED[7]
            } else {
                SEED[6]
            }
        } else if r >= 5.0 {
            SEED[5]
        } else {
            SEED[4]
        };
        seed[i] = if r >= 8.0 {
            SEED[8]
        } else if r >= 4.0 {
            high
        } else {
            low
        };
        // 2^k (k ∈ [−114, 113], the scale ≥ 2^−120 after the 2^−6 of a scaled subnormal: a
        // normal power of two).
        let rescale = if subnormal { 1.0 / 64.0 } else { 1.0 };
        scale[i] = if valid {
            power_of_two(k) * rescale
        } else {
            f64::NAN
        };
    }
    // Floating-point work, the same for every lane.
    let mut root = [0.0; L];
    for i in 0..L {
        let mi = m[i];
        let zi = z[i];
        // m^(−1/9) on [1, 2]: Chebyshev fit (monomial form), |relative error| < 1e-5, by
        // Estrin's scheme: (c0 + c1 m) + m² ((c2 + c3 m) + c4 m²).
        let m2 = mi * mi;
        let poly = (1.202_930_759_148_142 + (-0.337_601_549_848_901_1) * mi)
            + m2 * ((0.184_199_376_732_866_74 + (-0.056_745_353_556_015_066) * mi)
                + 0.007_207_456_774_297_788 * m2);
        let y = poly * seed[i];
        // The Newton step: t = (z y) y⁸, y + (1 − t) (y / 9).
        let y2 = y * y;
        let y4 = y2 * y2;
        let t = (zi * y) * (y4 * y4);
        let y = y + (1.0 - t) * (y * (1.0 / 9.0));
        // The refinement, with z y⁸ 2^k formed beside t = (z y) y⁸ (the scaling by a power of
        // two is exact).
        let y2 = y * y;
        let y4 = y2 * y2;
        let y8 = y4 * y4;
        let t = (zi * y) * y8;
        let w = (zi * scale[i]) * y8;
        root[i] = w - (w * (8.0 / 9.0)) * (t - 1.0);
    }
    root
}

/// [`Bearing::force`] of `bearings[k]` at displacement `d[k]` for k = 0 … 3 (the four shaft
/// coordinates of one evaluation of the equations of motion), with the eight row roots taken
/// in one batch of [`ninth_roots`].
#[inline(always)]
pub fn forces4(bearings: [&Bearing; 4], d: [f64; 4]) -> [(f64, f64); 4] {
    forces::<4, 8>(bearings, d)
}

/// [`forces4`] for `L` bearings; `R` must be 2 L (the rows).
#[inline(always)]
fn forces<const L: usize, const R: usize>(bearings: [&Bearing; L], d: [f64; L]) -> [(f64, f64); L] {
    const { assert!(R == 2 * L) };
    let deflections: [[f64; 2]; L] = std::array::from_fn(|k| bearings[k].row_deflections(d[k]));
    // Rows not in contact take the root of 1 and are zeroed after.
    let mut arguments = [1.0; R];
    for k in 0..L {
        for row in 0..2 {
            if deflections[k][row] > 0.0 {
                arguments[2 * k + row] = deflections[k][row];
            }
        }
    }
    let roots = ninth_roots(arguments);
    std::array::from_fn(|k| {
        let mut root = [roots[2 * k], roots[2 * k + 1]];
        for (r, &deflection) in root.iter_mut().zip(&deflections[k]) {
            // Deflections are ≥ 0 (clamped), so "not in contact" is `<= 0`.
            if deflection <= 0.0 {
                *r = 0.0;
            }
        }
        bearings[k].law_from_rows(d[k], deflections[k], root)
    })
}

/// Eq. 4.18 from roller data, converted from Harris's units. Harris's constant (eq. 4.16–4.17)
/// is for newtons and millimetres: Λ\[N\] = (l\[mm\]^(8/9) m cos γ / 1.12e-4) · δ\[mm\]^(10/9).
/// With δ\[mm\] = 1000 δ\[m\]: K_SI = K_mm · 1000^(10/9) (thesis errata 6).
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

    /// Restoring force Λ(d) \[N\] and its derivative dΛ/dd [N/m] at shaft displacement d \[m\].
    ///
    /// With clearance (eq. 4.19, 4.21): Λ = −sign(d) K (|d| − Δ)^(10/9) for |d| > Δ, else 0 —
    /// continuous at the edge of the clearance, with zero slope there.
    /// With preload p (two rows pressed together by p at rest, each following eq. 4.18):
    /// Λ = −K [(p + d)₊^(10/9) − (p − d)₊^(10/9)].
    #[inline(always)]
    pub fn force(&self, d: f64) -> (f64, f64) {
        forces::<1, 2>([self], [d])[0]
    }

    /// The deflections of the two rows at displacement d: with clearance (|d| − Δ)₊ and 0, the
    /// dead zone of eq. 4.19; with preload (p + d)₊ and (p − d)₊, which is not a thesis
    /// equation (README departure 11), each row then following eq. 4.18.
    #[inline(always)]
    fn row_deflections(&self, d: f64) -> [f64; 2] {
        if self.preload > 0.0 {
            [(self.preload + d).max(0.0), (self.preload - d).max(0.0)]
        } else {
            [(d.abs() - self.clearance).max(0.0), 0.0]
        }
    }

    /// Λ(d) and dΛ/dd from the row deflections δ and their ninth roots ρ (0 for δ = 0), with
    /// x^(10/9) = x · x^(1/9): δ^(10/9) = δ ρ, d(δ^(10/9))/dδ = (10/9) ρ.
    #[inline(always)]
    fn law_from_rows(&self, d: f64, deflection: [f64; 2], root: [f64; 2]) -> (f64, f64) {
        let k = self.stiffness;
        if self.preload > 0.0 {
            let f = -k * (deflection[0] * root[0] - deflection[1] * root[1]);
            let df = -k * HERTZ_EXPONENT * (root[0] + root[1]);
            (f, df)
        } else if deflection[0] <= 0.0 {
            (0.0, 0.0)
        } else {
            let f = -d.signum() * k * deflection[0] * root[0];
            let df = -k * HERTZ_EXPONENT * root[0];
            (f, df)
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

    /// Relative error of [`ninth_root`] over every binade from the smallest subnormal to the
    /// largest finite number against cbrt(cbrt(x)) (two roots each within an ulp), and densely
    /// over the range of bearing penetrations (1e-12 … 1e-3 m) against `powf(1/9)`. (`powf`
    /// is not the reference at the extremes: 1/9 is not a double, and its rounding times
    /// |ln x| ≈ 700 costs `powf` about 4e-15 there.)
    #[test]
    fn ninth_root_matches_reference_roots_everywhere() {
        let check = |x: f64, exact: f64| {
            let err = (ninth_root(x) - exact).abs() / exact;
            assert!(
                err < 1e-15,
                "ninth_root({x:e}) = {:e}, reference {exact:e}",
                ninth_root(x)
            );
        };
        let mut x = f64::from_bits(1); // smallest subnormal
        while x.is_finite() {
            for m in [1.0, 1.000_000_1, 1.25, 1.5, 1.75, 1.999_999_999] {
                let v = x * m;
                if v.is_finite() && v > 0.0 {
                    check(v, v.cbrt().cbrt());
                }
            }
            x *= 2.0;
        }
        check(f64::MAX, f64::MAX.cbrt().cbrt());
        check(f64::MIN_POSITIVE, f64::MIN_POSITIVE.cbrt().cbrt());
        let n = 200_000;
        for i in 0..n {
            let v = 10f64.powf(-12.0 + 9.0 * (i as f64 + 0.5) / n as f64);
            check(v, v.powf(1.0 / 9.0));
        }
        // Exact ninth powers come back within two ulps.
        for base in [0.5f64, 2.0, 3.0, 1e-3, 7.0] {
            let v = base.powi(9);
            assert!(
                (ninth_root(v) - base).abs() <= 2.0 * f64::EPSILON * base,
                "{base}"
            );
        }
        for bad in [0.0, -1.0, f64::NAN, f64::INFINITY] {
            assert!(ninth_root(bad).is_nan(), "{bad}");
        }
    }

    /// The batch of four equals four single calls, for both laws and every contact case.
    #[test]
    fn batched_forces_equal_single_forces() {
        let preloaded = Bearing {
            stiffness: 5.44e8,
            clearance: 0.0,
            preload: 5e-6,
        };
        let loose = Bearing {
            stiffness: 5.12e8,
            clearance: 10e-6,
            preload: 0.0,
        };
        for d in [-2e-5, -6e-6, -5e-6, -1e-6, 0.0, 3e-7, 5e-6, 1.2e-5, 4e-5] {
            let batch = forces4(
                [&preloaded, &loose, &preloaded, &loose],
                [d, d, -d, 2.0 * d],
            );
            let single = [
                preloaded.force(d),
                loose.force(d),
                preloaded.force(-d),
                loose.force(2.0 * d),
            ];
            for (b, s) in batch.iter().zip(&single) {
                assert_eq!(b.0.to_bits(), s.0.to_bits(), "d = {d:e}");
                assert_eq!(b.1.to_bits(), s.1.to_bits(), "d = {d:e}");
            }
        }
    }

    /// Hand calculation of eq. 4.18: l = 15 mm, m = 20, γ = 15°:
    /// 15^(8/9) = 11.1023, × 20 × cos 15° (0.96593) / 1.12e-4 = 1.91501e6 N/mm^(10/9);
    /// × 1000^(10/9) = 2154.43 → 4.12576e9 N/m^(10/9).
    #[test]
    fn harris_units() {
        let k = harris_stiffness(0.015, 20, 15f64.to_radians());
        assert!((k / 4.12576e9 - 1.0).abs() < 1e-5, "{k}");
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
        // Hand value: 5 µm past the clearance: 1.2e9 · (5e-6)^(10/9) = 1.2e9 · 1.28815e-6
        // = 1545.78 N.
        let (f, df) = b.force(15e-6);
        assert!((f + 1545.78).abs() < 0.01, "{f}");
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
        // 2 · (10/9) · 5.7e8 · (5e-6)^(1/9) = 2 · 1.1111 · 5.7e8 · 0.257630 = 3.26332e8 N/m.
        assert!((b.stiffness_at_rest() / 3.26332e8 - 1.0).abs() < 1e-5);
        assert_eq!(b.force(0.0).0, 0.0);
        // Beyond the preload only one row carries load: eq. 4.18 with δ = p + d.
        let (f, _) = b.force(8e-6);
        assert!((f + 5.7e8 * 13e-6f64.powf(HERTZ_EXPONENT)).abs() < 1e-6);
    }
}
