//! Checking one case of a study against a converged run of the same case.
//!
//! Production mode's defaults are measured within 1 % of converged runs on the idle case and
//! on most cases above idle, but not on all (README "Above idle": 1200 rpm with 60 °C oil is
//! 1.6 % off; with hot oil the motion is chaotic and no step converges a short window). So the
//! advice for a study is to check one case of it against a run with converged settings. This
//! module does that check: it drives the same inputs through two [`Simulation`]s, one with
//! the settings under test and one with [`converged_settings`], and compares the two figures
//! the accuracy statements of the README and docs/performance.md are made on, per pair:
//! - the RMS wheel acceleration, over the communication points of the window;
//! - the minimum drive film over the window (`Outputs::min_drive_film`, the minimum over the
//!   substeps of each interval, so over every substep of the window).
//!
//! The CLI's `idle-rattle converge` is this module with a command line; tests/physics.rs and
//! the accuracy bench make the same comparison.

use crate::simulation::PAIRS;
use crate::simulation::{Config, Inputs, Simulation, SolverMethod};
use crate::solver::StepStats;
use crate::Error;

/// Local error tolerance of the converged run \[m\] (100× tighter than the default 1e-9 m).
pub const CONVERGED_TOLERANCE: f64 = 1e-11;

/// Substep cap of the converged run \[s\]: against a 1e-6 s run it is within 0.14 % on the
/// hardest case the README names (1200 rpm, 60 °C) and within the 0.03 % floor at idle.
pub const CONVERGED_MAX_STEP: f64 = 2e-6;

/// `config` with converged solver settings: production mode, tolerance
/// [`CONVERGED_TOLERANCE`], `max_step` [`CONVERGED_MAX_STEP`], no jump correction (the plain
/// Newmark scheme, so that the reference does not lean on the departure it checks). The
/// model, the gearbox and the initial conditions are `config`'s.
pub fn converged_settings(config: &Config) -> Config {
    let mut reference = config.clone();
    reference.solver.method = SolverMethod::Adaptive;
    reference.solver.tolerance = CONVERGED_TOLERANCE;
    reference.solver.max_step = CONVERGED_MAX_STEP;
    reference.solver.jump_correction = false;
    reference
}

/// The figures of one run over its window.
#[derive(Debug, Clone, PartialEq)]
pub struct CaseSummary {
    /// RMS of each wheel's angular acceleration at the communication points of the window
    /// \[rad/s²\].
    pub rms_wheel_acceleration: [f64; PAIRS],
    /// Minimum drive film of each pair over the window \[m\].
    pub min_drive_film: [f64; PAIRS],
    /// Communication intervals in the window.
    pub window_intervals: usize,
    /// Solver counts of the whole run (settling and window).
    pub stats: StepStats,
    /// Whether each pair is in the model (false outside a 1-DOF model's pair).
    pub active: [bool; PAIRS],
}

/// Run `config` through `rows` and summarise the window.
///
/// `rows[k] = (t_k, inputs)`: the inputs apply from t_k to t_(k+1), as the FMU's inputs over
/// a communication step (`idle-rattle run`'s CSV). The run starts at t_0; the window is the
/// intervals that start `settle` seconds or more after t_0 (to 1 ns).
pub fn summarise(
    config: Config,
    rows: &[(f64, Inputs)],
    settle: f64,
) -> Result<CaseSummary, Error> {
    if rows.len() < 2 {
        return Err(Error::value(
            "rows",
            rows.len(),
            "need at least two communication points",
        ));
    }
    if !(settle >= 0.0 && settle.is_finite()) {
        return Err(Error::value("settle", settle, "must be finite and ≥ 0 s"));
    }
    let t0 = rows[0].0;
    let mut sim = Simulation::new(config)?;
    sim.initialize(t0, &rows[0].1)?;
    let mut sum_of_squares = [0.0; PAIRS];
    let mut min_film = [f64::INFINITY; PAIRS];
    let mut window_intervals = 0;
    let mut stats = StepStats::default();
    for k in 0..rows.len() - 1 {
        sim.advance(rows[k + 1].0, &rows[k].1)?;
        stats += *sim.stats();
        if rows[k].0 - t0 >= settle - 1e-9 {
            window_intervals += 1;
            let o = sim.outputs();
            for i in 0..PAIRS {
                sum_of_squares[i] += o.wheel_acceleration[i].powi(2);
                min_film[i] = min_film[i].min(o.min_drive_film[i]);
            }
        }
    }
    if window_intervals == 0 {
        return Err(Error::value(
            "settle",
            settle,
            format!(
                "leaves no interval in the window: the inputs end {} s after they start",
                rows[rows.len() - 1].0 - t0
            ),
        ));
    }
    Ok(CaseSummary {
        rms_wheel_acceleration: sum_of_squares.map(|s| (s / window_intervals as f64).sqrt()),
        min_drive_film: min_film,
        window_intervals,
        stats,
        active: sim.dynamics().pairs.each_ref().map(|p| p.active),
    })
}

/// Relative deviations of a run from the converged run, per pair: (run − converged) /
/// converged. A pair whose converged figure is 0 (an inactive pair of a reduced model) or not
/// finite gets 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Deviations {
    /// Of the RMS wheel acceleration.
    pub rms_wheel_acceleration: [f64; PAIRS],
    /// Of the minimum drive film.
    pub min_drive_film: [f64; PAIRS],
}

impl Deviations {
    /// The deviations of `run` from `converged`.
    pub fn between(run: &CaseSummary, converged: &CaseSummary) -> Self {
        let relative = |a: f64, b: f64| {
            if b != 0.0 && b.is_finite() && a.is_finite() {
                a / b - 1.0
            } else {
                0.0
            }
        };
        let mut out = Self {
            rms_wheel_acceleration: [0.0; PAIRS],
            min_drive_film: [0.0; PAIRS],
        };
        for i in 0..PAIRS {
            out.rms_wheel_acceleration[i] = relative(
                run.rms_wheel_acceleration[i],
                converged.rms_wheel_acceleration[i],
            );
            out.min_drive_film[i] = relative(run.min_drive_film[i], converged.min_drive_film[i]);
        }
        out
    }

    /// The largest |deviation| of the RMS accelerations and the pair it is at.
    pub fn worst_rms(&self) -> (f64, usize) {
        worst(&self.rms_wheel_acceleration)
    }

    /// The largest |deviation| of the minimum films and the pair it is at.
    pub fn worst_min_film(&self) -> (f64, usize) {
        worst(&self.min_drive_film)
    }
}

fn worst(x: &[f64; PAIRS]) -> (f64, usize) {
    let mut out = (0.0, 0);
    for (i, d) in x.iter().enumerate() {
        if d.abs() > out.0 {
            out = (d.abs(), i);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::excitation::IdleExcitation;
    use crate::transmission::TransmissionDef;

    fn rows(dt: f64, n: usize) -> Vec<(f64, Inputs)> {
        IdleExcitation::thesis_case_1().communication_points(dt, n)
    }

    /// The window is the intervals from `settle` on; a run compared with itself deviates by
    /// nothing; the reference settings are the documented ones.
    #[test]
    fn window_self_comparison_and_settings() {
        let config = Config::new(TransmissionDef::reference().unwrap());
        let r = rows(1e-4, 30);
        let s = summarise(config.clone(), &r, 1e-3).unwrap();
        assert_eq!(s.window_intervals, 20);
        // The solver counts are the whole run's: at least one substep per interval.
        assert!(s.stats.accepted >= 30, "{:?}", s.stats);
        assert!(s.min_drive_film.iter().all(|h| *h > 0.0 && *h < 1e-3));
        let d = Deviations::between(&s, &s);
        assert_eq!(d.worst_rms(), (0.0, 0));
        assert_eq!(d.worst_min_film(), (0.0, 0));
        let mut other = s.clone();
        other.min_drive_film[5] *= 1.02;
        other.rms_wheel_acceleration[2] *= 0.99;
        let d = Deviations::between(&other, &s);
        assert_eq!(d.worst_min_film().1, 5);
        assert!((d.worst_min_film().0 - 0.02).abs() < 1e-12);
        assert_eq!(d.worst_rms().1, 2);
        assert!((d.rms_wheel_acceleration[2] + 0.01).abs() < 1e-12);
        let c = converged_settings(&config);
        assert_eq!(c.solver.tolerance, 1e-11);
        assert_eq!(c.solver.max_step, 2e-6);
        assert!(!c.solver.jump_correction);
        assert_eq!(c.solver.method, SolverMethod::Adaptive);
    }

    #[test]
    fn errors_name_the_rule() {
        let config = Config::new(TransmissionDef::reference().unwrap());
        let e = summarise(config.clone(), &rows(1e-4, 1)[..1], 0.0).unwrap_err();
        assert!(e.to_string().contains("at least two"), "{e}");
        let e = summarise(config.clone(), &rows(1e-4, 3), 1.0).unwrap_err();
        assert!(e.to_string().contains("no interval in the window"), "{e}");
        let e = summarise(config, &rows(1e-4, 3), f64::NAN).unwrap_err();
        assert!(e.to_string().contains("`settle`"), "{e}");
    }
}
