//! Input-shaft excitation of a four-cylinder diesel at idle: a mean speed plus engine orders
//! (thesis section 3.8, figure 3.10: 2nd, 4th and 6th orders, about 26, 53 and 80 Hz, with
//! modulation at the 13 Hz rotational frequency), with mutually consistent angle, speed,
//! acceleration and jerk (analytic integration). Used by tests, benchmarks and the CLI; the
//! Python examples carry the same defaults (examples/idlerattle/signals.py).

use crate::simulation::Inputs;

/// One engine order: acceleration amplitude A [rad/s²] at order n of the crank speed, phase θ.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EngineOrder {
    /// Order (multiple of the crank rotational frequency).
    pub order: f64,
    /// Amplitude of the input-shaft angular acceleration [rad/s²].
    pub amplitude: f64,
    /// Phase \[rad\].
    pub phase: f64,
}

/// Mean speed plus engine orders: α(t) = Σ A_n cos(n Ω t + θ_n).
#[derive(Debug, Clone, PartialEq)]
pub struct IdleExcitation {
    /// Mean input speed Ω [rad/s].
    pub mean_speed: f64,
    /// The orders.
    pub orders: Vec<EngineOrder>,
    /// Oil temperature [°C] (constant).
    pub oil_temperature: f64,
}

/// Default amplitudes of the input-shaft acceleration [rad/s²] by order: (order, amplitude).
/// 2nd order dominant as in the thesis's figure 3.10; the 1st (rotational, 13.5 Hz at 810 rpm)
/// order gives the 13 Hz modulation; the 4th and 6th fall off. The values are chosen with the
/// drag data of the reference transaxle so that the first vehicle case reproduces the
/// thesis's picture (section 6.3; see README "Calibration").
pub const DEFAULT_ORDERS: [(f64, f64); 4] = [(1.0, 25.0), (2.0, 420.0), (4.0, 60.0), (6.0, 20.0)];

impl IdleExcitation {
    /// The thesis's first vehicle case: 810 rpm, default orders, 39.4 °C.
    pub fn thesis_case_1() -> Self {
        Self::new(810.0, 39.4)
    }

    /// Default orders at `mean_rpm` and `oil_temperature` [°C].
    pub fn new(mean_rpm: f64, oil_temperature: f64) -> Self {
        Self {
            mean_speed: mean_rpm * std::f64::consts::PI / 30.0,
            orders: DEFAULT_ORDERS
                .iter()
                .map(|&(order, amplitude)| EngineOrder {
                    order,
                    amplitude,
                    phase: 0.0,
                })
                .collect(),
            oil_temperature,
        }
    }

    /// The largest input-shaft speed the excitation can reach \[rad/s\]: Ω + Σ |A_n| / (n Ω),
    /// the mean speed plus each order's speed amplitude (α = A_n cos(n Ω t + θ_n) integrates
    /// to a speed swing of A_n / (n Ω)), all in phase at worst. NaN when Ω or an order is 0.
    pub fn peak_speed(&self) -> f64 {
        let omega = self.mean_speed;
        let swing: f64 = self
            .orders
            .iter()
            .map(|o| o.amplitude.abs() / (o.order * omega))
            .sum();
        let peak = omega.abs() + swing;
        if peak.is_finite() {
            peak
        } else {
            f64::NAN
        }
    }

    /// Scale every order's amplitude by `factor`.
    pub fn scaled(mut self, factor: f64) -> Self {
        for o in &mut self.orders {
            o.amplitude *= factor;
        }
        self
    }

    /// The communication points 0, `step`, …, `n` · `step` with the inputs at each (the rows
    /// of [`crate::convergence::summarise`]: the inputs of point k apply from t_k to t_(k+1)).
    pub fn communication_points(&self, step: f64, n: usize) -> Vec<(f64, Inputs)> {
        (0..=n)
            .map(|k| (k as f64 * step, self.at(k as f64 * step)))
            .collect()
    }

    /// Angle, speed, acceleration and jerk at time t (angle 0 at t = 0).
    pub fn at(&self, t: f64) -> Inputs {
        let mut angle = self.mean_speed * t;
        let mut speed = self.mean_speed;
        let mut acceleration = 0.0;
        let mut jerk = 0.0;
        for o in &self.orders {
            let w = o.order * self.mean_speed;
            if w == 0.0 {
                continue;
            }
            let arg = w * t + o.phase;
            acceleration += o.amplitude * arg.cos();
            speed += o.amplitude / w * arg.sin();
            angle += o.amplitude / (w * w) * (o.phase.cos() - arg.cos());
            jerk -= o.amplitude * w * arg.sin();
        }
        Inputs {
            angle,
            speed,
            acceleration,
            jerk,
            oil_temperature: self.oil_temperature,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The peak speed by hand at 810 rpm with the default orders: 84.823 rad/s +
    /// 25/84.823 + 420/169.646 + 60/339.292 + 20/508.938 = 87.810 rad/s; a single order in
    /// phase reaches it (sampled), and a zero mean speed has none.
    #[test]
    fn peak_speed_by_hand() {
        let x = IdleExcitation::thesis_case_1();
        assert!(
            (x.peak_speed() - 87.8100).abs() < 1e-3,
            "{}",
            x.peak_speed()
        );
        let one = IdleExcitation {
            mean_speed: 100.0,
            orders: vec![EngineOrder {
                order: 2.0,
                amplitude: 400.0,
                phase: 0.3,
            }],
            oil_temperature: 40.0,
        };
        let sampled = (0..20_000)
            .map(|k| one.at(k as f64 * 1e-6 * std::f64::consts::PI).speed)
            .fold(f64::MIN, f64::max);
        assert!((one.peak_speed() - 102.0).abs() < 1e-12);
        assert!((sampled - 102.0).abs() < 1e-3, "{sampled}");
        let none = IdleExcitation {
            mean_speed: 0.0,
            ..x
        };
        assert!(none.peak_speed().is_nan());
    }

    /// Angle, speed and acceleration are consistent: central differences of the angle give the
    /// speed, of the speed the acceleration.
    #[test]
    fn consistent_derivatives() {
        let x = IdleExcitation::thesis_case_1();
        let e = 1e-6;
        for t in [0.0, 0.0123, 0.5] {
            let (a, b, c) = (x.at(t - e), x.at(t), x.at(t + e));
            assert!(((c.angle - a.angle) / (2.0 * e) - b.speed).abs() < 1e-5);
            assert!(((c.speed - a.speed) / (2.0 * e) - b.acceleration).abs() < 1e-3);
            assert!(((c.acceleration - a.acceleration) / (2.0 * e) - b.jerk).abs() < 1.0);
        }
        assert_eq!(x.at(0.0).angle, 0.0);
    }
}
