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
//!
//! **Whether a window's figures can be converged at all** ([`Spread`]). Where the motion is
//! chaotic (hot oil, README "Warm and hot oil"), a window's RMS acceleration is not a smooth
//! function of the inputs: the converged run itself moves by more than the 1 % limit when the
//! oil temperature is changed by a thousandth of a kelvin (measured in session 17: the narrow
//! gearbox at 810 rpm / 55 °C, 1st wheel, +12.5 % and −11.4 % at ±1e-3 K over a 1 s window,
//! where at 45 °C the same offsets move every figure by less than 0.05 %, in proportion to the
//! offset and with its sign). Then no solver setting can be checked against that figure: the
//! difference between two settings is itself such a perturbation. The spread runs repeat the
//! converged run with the oil temperature offset by ±δ, ±2δ, … ([`spread_offsets`]); a
//! deviation outside the limit but within the spread is reported as not resolvable over the
//! window ([`Verdict::Unresolved`]) rather than as a solver error.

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
    /// Standard deviation of each output-shaft coordinate (x1, y1, x2, y2) at the
    /// communication points of the window \[m\]; `None` where the model holds the shafts (7 and
    /// 1 DOF). Not part of the verdict: the shafts' fast modes (1.7–2.1 kHz) are resolved more
    /// coarsely than the wheels' motion (README "What the outputs mean").
    pub shaft_std: Option<[f64; 4]>,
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
    let (mut shaft_sum, mut shaft_sum_of_squares) = ([0.0; 4], [0.0; 4]);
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
            for (j, x) in o.shaft_displacement.iter().enumerate() {
                shaft_sum[j] += x;
                shaft_sum_of_squares[j] += x * x;
            }
        }
    }
    let n = window_intervals as f64;
    let shafts_free = sim.config().variant == crate::simulation::Variant::Full;
    let shaft_std = (shafts_free && window_intervals > 0).then(|| {
        std::array::from_fn(|j| {
            let mean = shaft_sum[j] / n;
            (shaft_sum_of_squares[j] / n - mean * mean).max(0.0).sqrt()
        })
    });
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
        shaft_std,
    })
}

/// Relative deviations of a run from the converged run, per pair: (run − converged) /
/// converged. Equal figures deviate by 0 (so does a pair that is inactive in both runs, whose
/// figures are 0 and +∞); a pair where only one of the two is finite, or whose converged
/// figure is 0 while the run's is not, deviates by +∞, so that it reads as outside every limit
/// rather than as within it.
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

    /// The relative deviations of the shafts' standard deviations (x1, y1, x2, y2) of `run`
    /// from `converged`, where both let the shafts move (informational: not in the verdict).
    pub fn shafts(run: &CaseSummary, converged: &CaseSummary) -> Option<[f64; 4]> {
        let (a, b) = (run.shaft_std?, converged.shaft_std?);
        Some(std::array::from_fn(|j| relative(a[j], b[j])))
    }

    /// The largest |deviation| of the minimum films and the pair it is at.
    pub fn worst_min_film(&self) -> (f64, usize) {
        worst(&self.min_drive_film)
    }
}

/// (a − b) / b, the deviation of [`Deviations`]: 0 for equal figures, +∞ where only one is
/// finite or b is 0 and a is not.
fn relative(a: f64, b: f64) -> f64 {
    if a == b {
        0.0
    } else if b != 0.0 && b.is_finite() && a.is_finite() {
        a / b - 1.0
    } else {
        f64::INFINITY
    }
}

/// Default oil-temperature step δ of the spread runs \[K\]: far below what a thermocouple
/// resolves, and small enough that where the motion is regular it moves the figures by less
/// than 0.05 % (the smooth dependence on the temperature: 0.01–0.05 % at ±1e-3 K on the
/// reference and the narrow gearbox at 45 °C, session 17), so that a larger spread means the
/// window's figure is not reproducible, not that the temperature matters.
pub const SPREAD_OIL_OFFSET: f64 = 1e-3;

/// The oil-temperature offsets \[K\] of `n` spread runs: +δ, −δ, +2δ, −2δ, …
pub fn spread_offsets(delta: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|j| {
            let k = (j / 2 + 1) as f64;
            if j % 2 == 0 {
                k * delta
            } else {
                -k * delta
            }
        })
        .collect()
}

/// `rows` with every oil temperature raised by `offset` \[K\] (the inputs of a spread run).
pub fn with_oil_offset(rows: &[(f64, Inputs)], offset: f64) -> Vec<(f64, Inputs)> {
    rows.iter()
        .map(|(t, inputs)| {
            let mut shifted = *inputs;
            shifted.oil_temperature += offset;
            (*t, shifted)
        })
        .collect()
}

/// How far the converged run's figures move when its oil temperature is offset slightly (the
/// spread runs, [`spread_offsets`]): per pair the largest |x_j / x_0 − 1| over the runs j, with
/// x_0 the converged run's figure. It bounds from below how reproducible the window's figures
/// are; see the module documentation.
#[derive(Debug, Clone, PartialEq)]
pub struct Spread {
    /// Of the RMS wheel acceleration.
    pub rms_wheel_acceleration: [f64; PAIRS],
    /// Of the minimum drive film.
    pub min_drive_film: [f64; PAIRS],
}

impl Spread {
    /// The spread of `perturbed` runs about `converged` (all zero without perturbed runs).
    pub fn of(converged: &CaseSummary, perturbed: &[CaseSummary]) -> Self {
        let mut out = Self {
            rms_wheel_acceleration: [0.0; PAIRS],
            min_drive_film: [0.0; PAIRS],
        };
        for run in perturbed {
            let d = Deviations::between(run, converged);
            for i in 0..PAIRS {
                out.rms_wheel_acceleration[i] =
                    out.rms_wheel_acceleration[i].max(d.rms_wheel_acceleration[i].abs());
                out.min_drive_film[i] = out.min_drive_film[i].max(d.min_drive_film[i].abs());
            }
        }
        out
    }

    /// The largest spread of the RMS accelerations and the pair it is at.
    pub fn worst_rms(&self) -> (f64, usize) {
        worst(&self.rms_wheel_acceleration)
    }

    /// The largest spread of the minimum films and the pair it is at.
    pub fn worst_min_film(&self) -> (f64, usize) {
        worst(&self.min_drive_film)
    }
}

/// The outcome of a check.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Verdict {
    /// Every deviation is within the limit.
    Within,
    /// Some deviation exceeds the limit and the spread of the converged runs: the settings
    /// under test are off.
    Outside,
    /// Some deviations exceed the limit, but none exceeds the spread of the converged runs
    /// (on the same pair and figure): the window's figures are not reproducible to the limit,
    /// so the settings cannot be judged on them (lengthen the window, or compare statistics
    /// over several runs).
    Unresolved,
}

impl Verdict {
    /// The verdict on `deviations` against `limit` (a fraction) and `spread` (all zero when no
    /// spread runs were made, which makes every miss [`Verdict::Outside`]).
    pub fn of(deviations: &Deviations, spread: &Spread, limit: f64) -> Self {
        let mut verdict = Verdict::Within;
        for i in 0..PAIRS {
            for (d, s) in [
                (
                    deviations.rms_wheel_acceleration[i],
                    spread.rms_wheel_acceleration[i],
                ),
                (deviations.min_drive_film[i], spread.min_drive_film[i]),
            ] {
                if d.abs() <= limit {
                    continue;
                }
                if d.abs() > s {
                    return Verdict::Outside;
                }
                verdict = Verdict::Unresolved;
            }
        }
        verdict
    }

    /// Lower-case name, as in the JSON report.
    pub fn name(self) -> &'static str {
        match self {
            Verdict::Within => "within",
            Verdict::Outside => "outside",
            Verdict::Unresolved => "unresolved",
        }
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
        // A figure that is not finite, or a converged 0 against a run's non-zero figure, is
        // outside every limit (it used to read as a deviation of 0, "within").
        for (bad, good) in [
            (f64::NAN, 1.0),
            (f64::INFINITY, 1.0),
            (1.0, f64::NAN),
            (1.0, 0.0),
        ] {
            let mut run = s.clone();
            let mut converged = s.clone();
            run.rms_wheel_acceleration[4] = bad;
            converged.rms_wheel_acceleration[4] = good;
            let d = Deviations::between(&run, &converged);
            assert_eq!(d.worst_rms(), (f64::INFINITY, 4), "{bad} against {good}");
            let verdict = Verdict::of(&d, &Spread::of(&converged, &[]), 0.01);
            assert_eq!(verdict, Verdict::Outside, "{bad} against {good}");
        }
        // Equal figures, also 0 and +∞ (a pair inactive in both runs), deviate by nothing.
        let mut inactive = s.clone();
        inactive.rms_wheel_acceleration[6] = 0.0;
        inactive.min_drive_film[6] = f64::INFINITY;
        let d = Deviations::between(&inactive, &inactive);
        assert_eq!((d.worst_rms(), d.worst_min_film()), ((0.0, 0), (0.0, 0)));
        let c = converged_settings(&config);
        assert_eq!(c.solver.tolerance, 1e-11);
        assert_eq!(c.solver.max_step, 2e-6);
        assert!(!c.solver.jump_correction);
        assert_eq!(c.solver.method, SolverMethod::Adaptive);
    }

    /// The spread runs' offsets alternate in sign and grow by δ; the rows keep their times and
    /// every other input; the spread is the largest |deviation| over the runs; the verdict
    /// separates misses within the spread from misses beyond it, by hand-made figures.
    #[test]
    fn spread_offsets_rows_and_verdicts() {
        assert_eq!(spread_offsets(1e-3, 0), Vec::<f64>::new());
        assert_eq!(spread_offsets(0.5, 5), vec![0.5, -0.5, 1.0, -1.0, 1.5]);
        let r = rows(1e-4, 3);
        let shifted = with_oil_offset(&r, 0.25);
        for ((t, a), (u, b)) in r.iter().zip(&shifted) {
            assert_eq!(t, u);
            assert_eq!(b.oil_temperature, a.oil_temperature + 0.25);
            assert_eq!(
                (b.angle, b.speed, b.acceleration),
                (a.angle, a.speed, a.acceleration)
            );
        }

        let base = CaseSummary {
            rms_wheel_acceleration: [100.0; PAIRS],
            min_drive_film: [1e-6; PAIRS],
            window_intervals: 1,
            stats: StepStats::default(),
            active: [true; PAIRS],
            shaft_std: None,
        };
        let mut up = base.clone();
        up.rms_wheel_acceleration[0] = 112.0; // +12 %
        up.min_drive_film[3] = 1.001e-6; // +0.1 %
        let mut down = base.clone();
        down.rms_wheel_acceleration[0] = 85.0; // −15 %, the larger
        let spread = Spread::of(&base, &[up, down]);
        assert!((spread.rms_wheel_acceleration[0] - 0.15).abs() < 1e-12);
        assert!((spread.min_drive_film[3] - 1e-3).abs() < 1e-12);
        assert_eq!(spread.rms_wheel_acceleration[1], 0.0);
        assert_eq!(spread.worst_rms().1, 0);
        assert_eq!(Spread::of(&base, &[]).worst_rms(), (0.0, 0));

        let deviation = |pair: usize, rms: f64, film: f64| {
            let mut d = Deviations {
                rms_wheel_acceleration: [0.0; PAIRS],
                min_drive_film: [0.0; PAIRS],
            };
            d.rms_wheel_acceleration[pair] = rms;
            d.min_drive_film[pair] = film;
            d
        };
        let limit = 0.01;
        assert_eq!(
            Verdict::of(&deviation(0, 0.009, -0.01), &spread, limit),
            Verdict::Within
        );
        // 10 % on the 1st wheel's RMS: a miss, but within its 15 % spread.
        assert_eq!(
            Verdict::of(&deviation(0, -0.10, 0.0), &spread, limit),
            Verdict::Unresolved
        );
        // The same miss on the 2nd wheel, whose spread is 0, is the settings' error.
        assert_eq!(
            Verdict::of(&deviation(1, -0.10, 0.0), &spread, limit),
            Verdict::Outside
        );
        // One unresolvable and one resolvable miss: outside.
        let mut both = deviation(0, 0.10, 0.0);
        both.min_drive_film[3] = 0.02;
        assert_eq!(Verdict::of(&both, &spread, limit), Verdict::Outside);
        // No spread runs: every miss is outside.
        let none = Spread::of(&base, &[]);
        assert_eq!(
            Verdict::of(&deviation(0, 0.10, 0.0), &none, limit),
            Verdict::Outside
        );
        assert_eq!(Verdict::Unresolved.name(), "unresolved");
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
