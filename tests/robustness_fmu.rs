//! Robustness of the FMU through its C ABI (issue 6): what the FMU logs and returns for
//! inconsistent inputs, thin films and numerical dead ends, how a master rolls back and goes
//! on, malformed transmission files, and absurd times. Every check compares with a number
//! worked out by hand here (geometry, the documented thresholds, the file lines the test
//! itself wrote), not with a value copied from the code's output.
//!
//! Run: `cargo test --release --test robustness_fmu` (about 2 s).

mod robustness_support;

use std::f64::consts::PI;
use std::path::PathBuf;

use idle_rattle::excitation::{EngineOrder, IdleExcitation};
use idle_rattle::fmi2::ffi::*;
use idle_rattle::fmi2::types::*;
use idle_rattle::simulation::Inputs;
use robustness_support::*;

const IDLE_SPEED: f64 = 810.0 * PI / 30.0;

/// Constant idle speed from angle 0 at t = 0.
fn steady(t: f64) -> Inputs {
    Inputs {
        angle: IDLE_SPEED * t,
        speed: IDLE_SPEED,
        ..Inputs::default()
    }
}

fn do_step_status(f: &Fmu) -> fmi2Status {
    let mut status = 99;
    let s = unsafe { fmi2GetStatus(f.c, fmi2StatusKind_fmi2DoStepStatus, &mut status) };
    assert_eq!(s, OK);
    status
}

fn terminated(f: &Fmu) -> bool {
    let mut flag = -1;
    let s = unsafe { fmi2GetBooleanStatus(f.c, fmi2StatusKind_fmi2Terminated, &mut flag) };
    assert_eq!(s, OK);
    flag != 0
}

// ---------------------------------------------------------------------------------------
// Inputs that contradict each other
// ---------------------------------------------------------------------------------------

/// An input angle 0.2 mrad behind the integral of the speed: fmi2DoStep returns fmi2Warning
/// (the step is computed: the jump opens the drive films and closes the wide coast films by
/// a few µm, which the films survive) and logs under logStatusWarning the jump in rad, in µm
/// at the pitch line, and the pair. By hand: the largest input pinion at its operating pitch
/// circle is the 6th's, r = a z_p / (z_p + z_w) = 74.6 mm × 38 / 67 = 42.3104 mm (4th:
/// 80.1 × 38 / 73 = 41.696 mm), so 2e-4 rad is 8.462 µm, above the 1 µm threshold. A jump
/// of 0.5 µm (below the threshold) passes without a word.
#[test]
fn input_angle_jump_warns_with_rad_um_and_pair() {
    let f = Fmu::new("jump", false);
    let h = 1e-4;
    assert_eq!(f.init(0.0, &steady(0.0)), OK, "{:?}", f.messages());
    assert_eq!(f.step(0.0, h, &steady(0.0)), OK, "{:?}", f.messages());
    assert!(f.messages_with(WARNING, "logStatusWarning").is_empty());

    let jump = -2e-4;
    let jumped = Inputs {
        angle: steady(h).angle + jump,
        ..steady(h)
    };
    assert_eq!(f.step(h, h, &jumped), WARNING, "{:?}", f.messages());
    assert_eq!(do_step_status(&f), WARNING);
    assert!(
        (f.last_successful_time() - 2.0 * h).abs() < 1e-15,
        "a warning still completes the step"
    );
    let warnings = f.messages_with(WARNING, "logStatusWarning");
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    let w = &warnings[0];
    // By hand: the 6th pinion's pitch radius r_p = 74.6 mm · 38/67 = 42.31 mm, so the
    // 2e-4 rad jump moves its pitch line by 8.462 µm.
    let r_6th_mm = 74.6 * 38.0 / 67.0;
    let pitch_line = format!("{:.3} um", jump.abs() * r_6th_mm * 1e3);
    for needle in [
        "input_shaft.angle",
        "-2.000e-4 rad",
        pitch_line.as_str(),
        "mesh[6] (6th)",
        "1 um threshold",
    ] {
        assert!(w.contains(needle), "`{needle}` not in: {w}");
    }

    // Going on from the jumped angle is consistent again: no warning.
    f.clear();
    let on = |t: f64| Inputs {
        angle: steady(t).angle + jump,
        ..steady(t)
    };
    assert_eq!(f.step(2.0 * h, h, &on(2.0 * h)), OK, "{:?}", f.messages());
    // 0.5 µm at the 6th pinion's pitch line: below the threshold.
    let small = 0.5e-6 / (r_6th_mm * 1e-3);
    let nudged = Inputs {
        angle: on(3.0 * h).angle + small,
        ..on(3.0 * h)
    };
    assert_eq!(f.step(3.0 * h, h, &nudged), OK, "{:?}", f.messages());
    assert!(f.messages_with(WARNING, "logStatusWarning").is_empty());
    assert!(f.messages().iter().all(|m| m.format == "%s"));
}

// ---------------------------------------------------------------------------------------
// Bad values after initialisation
// ---------------------------------------------------------------------------------------

/// NaN, an absurd speed, a temperature outside the transmission's viscosity law: each
/// fmi2SetReal returns fmi2Error with the variable, the value and the valid range in the log
/// and changes no value. As FMI 2.0 prescribes, the instance then accepts only reads, reset,
/// free and fmi2SetFMUstate; rolled back to the state saved before, a valid value works and
/// the run is bit for bit the one that never saw the bad value.
#[test]
fn bad_values_are_errors_and_a_saved_state_recovers() {
    let h = 1e-4;
    let reference = Fmu::new("bad-values-reference", false);
    assert_eq!(reference.init(0.0, &steady(0.0)), OK);
    let f = Fmu::new("bad-values", false);
    assert_eq!(f.init(0.0, &steady(0.0)), OK);
    for fmu in [&reference, &f] {
        assert_eq!(fmu.step(0.0, h, &steady(0.0)), OK);
    }
    // (variable, bad value, words of the log line): the reference file's Vogel law is valid
    // on [-20, 150] °C; the speed limit is ±2000 rad/s.
    let cases: [(&str, f64, &[&str]); 4] = [
        (
            "input_shaft.angle",
            f64::NAN,
            &["`input_shaft.angle` = NaN", "finite"],
        ),
        (
            "input_shaft.speed",
            5000.0,
            &["`input_shaft.speed` = 5000", "[-2000, 2000] rad/s"],
        ),
        (
            "oil_temperature",
            180.0,
            &["`oil_temperature` = 180", "[-20, 150] °C"],
        ),
        (
            "input_shaft.acceleration",
            f64::NEG_INFINITY,
            &["`input_shaft.acceleration` = -inf", "finite"],
        ),
    ];
    for (name, bad, words) in cases {
        let saved = f.get_state();
        let before = f.outputs();
        let prior = {
            let mut v = f64::NAN;
            assert_eq!(unsafe { fmi2GetReal(f.c, &vr(name), 1, &mut v) }, OK);
            v
        };
        f.clear();
        assert_eq!(f.set_real(name, bad), ERROR, "{name} = {bad}");
        let log = f.messages_with(ERROR, "logStatusError").join("\n");
        for w in words {
            assert!(log.contains(w), "`{w}` not in: {log}");
        }
        // The value was not taken; the instance is in the error state until rolled back.
        let (status, value) = {
            let mut v = f64::NAN;
            let s = unsafe { fmi2GetReal(f.c, &vr(name), 1, &mut v) };
            (s, v)
        };
        assert_eq!(status, OK);
        assert_eq!(
            value.to_bits(),
            prior.to_bits(),
            "{name}: {value} after the refused {bad}, {prior} before"
        );
        assert_eq!(unsafe { fmi2DoStep(f.c, h, h, fmi2False) }, ERROR);
        f.set_state(saved);
        f.free_state(saved);
        assert_eq!(f.outputs(), before);
    }
    // A later valid value works, and the run is the undisturbed one.
    for k in 1..5 {
        let t = k as f64 * h;
        for fmu in [&reference, &f] {
            assert_eq!(fmu.step(t, h, &steady(t)), OK, "{:?}", fmu.messages());
        }
    }
    assert_eq!(f.outputs(), reference.outputs());
}

// ---------------------------------------------------------------------------------------
// The rig case and the lubrication-regime flag
// ---------------------------------------------------------------------------------------

/// The thesis's rig case (section 6.4): 616.4 rpm mean input speed with a 10 Hz sinusoidal
/// fluctuation, oil at 28.51 °C. The thesis finds films below 1 µm there. Starting from an
/// acceleration amplitude of 100 rad/s², doubled until a film falls below 1 µm: at every
/// communication point `mesh[i].regime_warning` must equal "the minimum film of the interval
/// (either flank) < 1 µm" (the documented rule, with the documented threshold), at 100
/// rad/s² no film may be that thin (else the scaling proves nothing), and every time a flag
/// turns on, logEvents must name the mesh and that minimum film.
#[test]
fn rig_case_regime_flag_and_event_follow_the_1um_rule() {
    let mean_rpm = 616.4;
    let frequency_hz = 10.0;
    let order = frequency_hz / (mean_rpm / 60.0);
    let h = 1e-3;
    let steps = 300; // 0.3 s: three periods after the start-up transient
    let mut amplitude = 100.0;
    let mut fired_at = None;
    for round in 0..7 {
        let excitation = IdleExcitation {
            mean_speed: mean_rpm * PI / 30.0,
            orders: vec![EngineOrder {
                order,
                amplitude,
                phase: 0.0,
            }],
            oil_temperature: 28.51,
        };
        let f = Fmu::new(&format!("rig-{amplitude}"), false);
        f.debug_categories(&["logEvents"]);
        assert_eq!(f.init(0.0, &excitation.at(0.0)), OK, "{:?}", f.messages());
        let mut flag_was = [false; 7];
        let mut any = false;
        for k in 0..steps {
            let t = k as f64 * h;
            f.clear();
            let s = f.step(t, h, &excitation.at(t));
            assert_eq!(s, OK, "A = {amplitude}, t = {t}: {:?}", f.messages());
            let events = f.messages_with(OK, "logEvents");
            for i in 1..=7 {
                let drive = f.get_real(&format!("mesh[{i}].min_film_thickness"));
                let coast = f.get_real(&format!("mesh[{i}].min_coast_film_thickness"));
                let flag = f.get_boolean(&format!("mesh[{i}].regime_warning"));
                let thinnest = drive.min(coast);
                assert!(thinnest > 0.0 && thinnest.is_finite());
                assert_eq!(
                    flag,
                    thinnest < 1e-6,
                    "A = {amplitude}, t = {t}: mesh[{i}] min film {thinnest:e} m, flag {flag}"
                );
                let on_line = events
                    .iter()
                    .find(|m| m.contains(&format!("regime_warning on for mesh[{i}] (")));
                if flag && !flag_was[i - 1] {
                    let line = on_line.unwrap_or_else(|| {
                        panic!("no logEvents line for mesh[{i}] turning on: {events:?}")
                    });
                    let film = format!("minimum film {:.4} um", thinnest * 1e6);
                    assert!(line.contains(&film), "`{film}` not in: {line}");
                    assert!(line.contains("1 um"), "{line}");
                } else {
                    assert!(on_line.is_none(), "flag did not turn on, yet: {on_line:?}");
                }
                flag_was[i - 1] = flag;
                any |= flag;
            }
        }
        if round == 0 {
            assert!(
                !any,
                "at 100 rad/s² no film should fall below 1 um (else scaling proves nothing)"
            );
        }
        if any {
            fired_at = Some(amplitude);
            break;
        }
        amplitude *= 2.0;
    }
    let fired_at = fired_at.expect("no film fell below 1 um up to 6400 rad/s²");
    eprintln!("rig case: films below 1 um from an amplitude of {fired_at} rad/s²");
}

// ---------------------------------------------------------------------------------------
// Numerical dead ends
// ---------------------------------------------------------------------------------------

/// A driveline shock far beyond anything at idle: a deceleration pulse of 1e6 rad/s² for 1 ms
/// from t = 10 ms (the input shaft from 85 rad/s to −915 rad/s in a millisecond), with
/// consistent inputs and 0.1 ms steps. The wheels cannot follow through their films: one
/// crashes through its coast film within the pulse's first step (the library: the 4th pair
/// at 10.075 ms; at 1 ms steps the 6th at 10.071 ms). Until session 33 an excitation whose
/// speed merely reversed (the 2nd order at 60 000 rad/s²) was enough, because reversed
/// entrainment carried no film (README departure 10); the model now rides through 300 000
/// rad/s² of it. fmi2Discard
/// with the time of the last good substep in fmi2LastSuccessfulTime (in [t, t + h): the
/// start of the step when its first substep already fails), Terminated true,
/// a logStatusDiscard line naming the mesh and the cause; no further doStep; a saved state
/// restores the instance (the outputs are those of the saved point again).
#[test]
fn discard_inside_a_step_names_mesh_and_cause() {
    let inputs = |t: f64| pulse_inputs(t, 0.010, 1e-3, -1e6);
    let f = Fmu::new("dead-end", false);
    assert_eq!(f.init(0.0, &inputs(0.0)), OK);
    let h = 1e-4;
    let mut failed = None;
    let mut saved: fmi2FMUstate = std::ptr::null_mut();
    let mut saved_outputs = Vec::new();
    for k in 0..1000 {
        let t = k as f64 * h;
        if !saved.is_null() {
            f.free_state(saved);
        }
        saved = f.get_state();
        saved_outputs = f.outputs();
        match f.step(t, h, &inputs(t)) {
            OK | WARNING => {}
            DISCARD => {
                failed = Some(t);
                break;
            }
            other => panic!("status {other} at t = {t}: {:?}", f.messages()),
        }
    }
    let t = failed.expect("no Discard within 0.1 s of a 1e6 rad/s² deceleration pulse");
    assert!(
        (0.010..0.011).contains(&t),
        "Discard at {t} s, not within the pulse"
    );
    let last = f.last_successful_time();
    assert!(
        t <= last && last < t + h,
        "last successful {last} not in [{t}, {})",
        t + h
    );
    assert!(terminated(&f));
    assert_eq!(do_step_status(&f), DISCARD);
    let discards = f.messages_with(DISCARD, "logStatusDiscard");
    assert_eq!(discards.len(), 1, "{:?}", f.messages());
    let line = &discards[0];
    let names_mesh = (1..=7).any(|i| {
        let name = ["1st", "2nd", "3rd", "4th", "5th", "6th", "reverse"][i - 1];
        line.contains(&format!("mesh[{i}] ({name})"))
    });
    assert!(names_mesh, "no mesh named in: {line}");
    assert!(
        line.contains("film closed to zero")
            || line.contains("film shut or thinned")
            || line.contains("thinnest film"),
        "no cause in: {line}"
    );
    assert!(line.contains("fmi2LastSuccessfulTime"), "{line}");
    // No further step; outputs can still be read; the saved state restores the instance.
    assert_eq!(unsafe { fmi2DoStep(f.c, last, h, fmi2False) }, ERROR);
    f.set_state(saved);
    assert_eq!(f.outputs(), saved_outputs);
    assert!(!terminated(&f));
    assert!((f.last_successful_time() - t).abs() < 1e-15);
    f.free_state(saved);
}

/// Input shaft at idle speed with a rectangular acceleration pulse of A = 30 000 rad/s²
/// lasting τ = 0.2 ms from t₀ = 10 ms (a driveline shock: +6 rad/s in 0.2 ms). Angle, speed
/// and acceleration are the exact integrals, as a master would send them:
/// before t₀: φ = Ω t, ω = Ω; in the pulse (s = t − t₀): φ = Ω t + ½ A s², ω = Ω + A s;
/// after it (s = t − t₀ − τ): φ = Ω t + ½ A τ² + A τ s, ω = Ω + A τ.
fn shock_inputs(t: f64) -> Inputs {
    pulse_inputs(t, 0.010, 2e-4, 30_000.0)
}

/// [`shock_inputs`] for a rectangular acceleration pulse of `a` [rad/s²] lasting `tau` [s]
/// from `t0` [s].
fn pulse_inputs(t: f64, t0: f64, tau: f64, a: f64) -> Inputs {
    // The master's grid points are origin + n·h and land on t₀ and t₀ + τ only to
    // round-off: a margin of 1e-12 s assigns them to the interval that starts there.
    let margin = 1e-12;
    let (angle, speed, acceleration) = if t < t0 - margin {
        (IDLE_SPEED * t, IDLE_SPEED, 0.0)
    } else if t < t0 + tau - margin {
        let s = t - t0;
        (IDLE_SPEED * t + 0.5 * a * s * s, IDLE_SPEED + a * s, a)
    } else {
        let s = t - t0 - tau;
        (
            IDLE_SPEED * t + 0.5 * a * tau * tau + a * tau * s,
            IDLE_SPEED + a * tau,
            0.0,
        )
    };
    Inputs {
        angle,
        speed,
        acceleration,
        ..Inputs::default()
    }
}

/// Roll-back-and-continue. A master stepping 1 ms samples the 0.2 ms shock at t = 10 ms and
/// the FMU extrapolates its acceleration over the whole millisecond: the pinions run 5 times
/// too far. At 11 ms the master's (true) angle contradicts that motion by ½ A (h − τ)² =
/// 9.6 mrad, which would drive the wheels through their coast films: fmi2Discard at the start
/// of that step, with the jump and the advice in the Discard line. The master rolls back to
/// the state it saved at 10 ms, repeats [10, 12] ms at 0.1 ms (which resolves the pulse
/// exactly) and finishes at 1 ms to 30 ms. The run completes with finite outputs, positive
/// films, no warning, exact time, and bit for bit the outputs of a fresh instance that took
/// the same successful steps without the detour (so the roll-back restored everything).
#[test]
fn roll_back_and_continue_with_a_smaller_step() {
    let coarse = 1e-3;
    let fine = 1e-4;
    let f = Fmu::new("rollback", false);
    assert_eq!(f.init(0.0, &shock_inputs(0.0)), OK);
    let mut states: Vec<(f64, fmi2FMUstate)> = Vec::new();
    let mut t_fail = None;
    for k in 0..30 {
        let t = k as f64 * coarse;
        states.push((t, f.get_state()));
        let s = f.step(t, coarse, &shock_inputs(t));
        if s == DISCARD {
            t_fail = Some(t);
            break;
        }
        assert_eq!(s, OK, "t = {t}: {:?}", f.messages());
    }
    let t_fail = t_fail.expect("the 1 ms master should run into a Discard after the shock");
    assert!((t_fail - 0.011).abs() < 1e-12, "Discard at {t_fail}");
    let line = f.messages_with(DISCARD, "logStatusDiscard").join("\n");
    for needle in [
        "film closed to zero",
        "input angle jumped",
        "smaller communication step",
    ] {
        assert!(line.contains(needle), "`{needle}` not in: {line}");
    }
    // 9.6 mrad by hand: ½ · 30 000 · (1e-3 − 2e-4)² = 9.6e-3 rad (the FMU extrapolated
    // ½ A h² but the truth is ½ A τ² + A τ (h − τ); the difference is ½ A (h − τ)²).
    assert!(line.contains("jumped by -9.600e-3 rad"), "{line}");

    // Roll back to 10 ms (the state before the step whose inputs were contradicted).
    let (t_back, state) = states[states.len() - 2];
    assert!((t_back - 0.010).abs() < 1e-12);
    f.set_state(state);
    for (_, s) in states.drain(..) {
        f.free_state(s);
    }
    f.clear();
    // (step size, number of steps): [0, 10] ms at 1 ms, [10, 12] ms at 0.1 ms, then 1 ms.
    let plan = [(coarse, 10), (fine, 20), (coarse, 18)];
    let run = |fmu: &Fmu, from_step: usize| -> f64 {
        // Walk the plan, stepping only from `from_step` on (the earlier ones were done).
        let mut origin = 0.0;
        let mut index = 0;
        let mut now = 0.0;
        for &(h, n) in &plan {
            for i in 0..n {
                now = origin + i as f64 * h;
                if index >= from_step {
                    let s = fmu.step(now, h, &shock_inputs(now));
                    assert_eq!(s, OK, "t = {now}, h = {h}: {:?}", fmu.messages());
                    let outputs = fmu.outputs();
                    assert!(outputs.iter().all(|(_, v)| v.is_finite()));
                    for i in 1..=7 {
                        assert!(fmu.get_real(&format!("mesh[{i}].min_film_thickness")) > 0.0);
                    }
                }
                index += 1;
            }
            origin += n as f64 * h;
            now = origin;
        }
        now
    };
    let end = run(&f, 10);
    assert!((end - 0.030).abs() < 1e-12);
    assert!((f.last_successful_time() - end).abs() <= 1e-15);
    assert!(f.messages_with(WARNING, "logStatusWarning").is_empty());

    let fresh = Fmu::new("rollback-reference", false);
    assert_eq!(fresh.init(0.0, &shock_inputs(0.0)), OK);
    run(&fresh, 0);
    assert_eq!(fresh.last_successful_time(), f.last_successful_time());
    let (a, b) = (f.outputs(), fresh.outputs());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert_eq!(
            x.to_bits(),
            y.to_bits(),
            "`{name}`: {x} after roll-back, {y} fresh"
        );
    }
}

// ---------------------------------------------------------------------------------------
// Malformed transmission files
// ---------------------------------------------------------------------------------------

const REFERENCE_TOML: &str = include_str!("../resources/reference-transaxle.toml");

/// A scratch directory for this test process.
fn scratch_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!(
        "idle-rattle-robustness-{}-{name} dir",
        std::process::id()
    ));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The reference file with the first `old` line replaced by `new` (`None`: removed);
/// returns the text and the 1-based line of the change.
fn edit_reference(old: &str, new: Option<&str>) -> (String, usize) {
    let mut lines: Vec<&str> = REFERENCE_TOML.lines().collect();
    let index = lines
        .iter()
        .position(|l| l.trim() == old)
        .unwrap_or_else(|| panic!("`{old}` not in the reference file"));
    match new {
        Some(n) => lines[index] = n,
        None => {
            lines.remove(index);
        }
    }
    (lines.join("\n") + "\n", index + 1)
}

/// The line of the `[[pairs]]` header of the first pair (where a field missing from it is
/// reported).
fn first_pair_header_line() -> usize {
    REFERENCE_TOML
        .lines()
        .position(|l| l.trim() == "[[pairs]]")
        .unwrap()
        + 1
}

/// Syntax error, unknown key, missing field, impossible geometry: fmi2Error at
/// fmi2ExitInitializationMode with the file, the line and the rule in the logStatusError
/// line; the instance then resets and initialises with a good file.
#[test]
fn malformed_transmission_files_fail_initialisation_with_file_line_and_rule() {
    let dir = scratch_dir("bad-files");
    let header = first_pair_header_line();
    let (syntax, syntax_line) = edit_reference("pinion_teeth = 13", Some("pinion_teeth == 13"));
    let (unknown, unknown_line) = edit_reference("wheel_teeth = 48", Some("wheel_tooth = 48"));
    let (missing, _) = edit_reference("backlash_um = 150.0", None);
    // 60.1 mm is less than the 1st pair's base radii r_bp + r_bw = 16.0984 + 59.4402 mm.
    let (geometry, geometry_line) = edit_reference(
        "centre_distance_mm = 80.1",
        Some("centre_distance_mm = 60.1"),
    );
    let cases: [(&str, String, usize, &[&str]); 4] = [
        ("syntax.toml", syntax, syntax_line, &["TOML"]),
        (
            "unknown key.toml",
            unknown,
            unknown_line,
            &["unknown field `wheel_tooth`"],
        ),
        (
            "missing.toml",
            missing,
            header,
            &["missing field `backlash_um`"],
        ),
        (
            "geometry.toml",
            geometry,
            geometry_line,
            &["centre_distance_mm", "60.1", "sum of the base radii"],
        ),
    ];
    for (name, text, line, rules) in cases {
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        let f = Fmu::new(name, false);
        assert_eq!(
            f.set_string("transmission_file", path.to_str().unwrap()),
            OK
        );
        let s = f.init(0.0, &steady(0.0));
        assert_eq!(s, ERROR, "{name}: {:?}", f.messages());
        let errors = f.messages_with(ERROR, "logStatusError").join("\n");
        let path_text = path.display().to_string();
        let line_text = format!("line {line}");
        for needle in [path_text.as_str(), line_text.as_str()]
            .into_iter()
            .chain(rules.iter().copied())
        {
            assert!(
                errors.contains(needle),
                "{name}: `{needle}` not in: {errors}"
            );
        }
        // Usable again after fmi2Reset with a good file.
        assert_eq!(unsafe { fmi2Reset(f.c) }, OK);
        let good = dir.join("good.toml");
        std::fs::write(&good, REFERENCE_TOML).unwrap();
        assert_eq!(
            f.set_string("transmission_file", good.to_str().unwrap()),
            OK
        );
        assert_eq!(f.init(0.0, &steady(0.0)), OK, "{:?}", f.messages());
    }
    let _ = std::fs::remove_dir_all(&dir);
}

// ---------------------------------------------------------------------------------------
// Absurd times
// ---------------------------------------------------------------------------------------

/// A finite but absurd time (start at 1e300 s, a step of 1e300 s) is an error naming the
/// limit (1e6 s) at once, not an integrator that runs forever.
#[test]
fn absurd_times_are_errors_not_hangs() {
    let f = Fmu::new("absurd-start", false);
    let s = unsafe { fmi2SetupExperiment(f.c, fmi2False, 0.0, 1e300, fmi2False, 0.0) };
    assert_eq!(s, ERROR);
    let e = f.messages_with(ERROR, "logStatusError").join("\n");
    assert!(e.contains("startTime = 1e300") && e.contains("1e6"), "{e}");

    let g = Fmu::new("absurd-step", false);
    assert_eq!(g.init(0.0, &steady(0.0)), OK);
    let started = std::time::Instant::now();
    assert_eq!(unsafe { fmi2DoStep(g.c, 0.0, 1e300, fmi2False) }, ERROR);
    // A hang, not a timing: the refusal is immediate, but the host is shared.
    let waited = started.elapsed().as_secs_f64();
    assert!(waited < 30.0, "the refusal took {waited:.1} s");
    let e = g.messages_with(ERROR, "logStatusError").join("\n");
    assert!(
        e.contains("communicationStepSize = 1e300") && e.contains("1e6"),
        "{e}"
    );
    // fmi2Error: only reset, free or reads now; after reset the instance works.
    assert_eq!(unsafe { fmi2DoStep(g.c, 0.0, 1e-4, fmi2False) }, ERROR);
    assert_eq!(unsafe { fmi2Reset(g.c) }, OK);
    assert_eq!(g.init(0.0, &steady(0.0)), OK);
    assert_eq!(g.step(0.0, 1e-4, &steady(0.0)), OK);
}

/// A shock into a film already thinner than a micrometre: at 850 rpm a raised-cosine
/// acceleration pulse of 1e5 rad/s² peak lasting 1 ms from 50 ms (angle, speed, acceleration
/// and jerk its exact integrals and derivative), at 0.1 ms steps. The FMU's cubic
/// extrapolation misses the pulse's angle by 6e-6 rad (0.25 µm at the 6th pinion's pitch
/// line), below the 1 µm warning threshold, but the 4th pair's film is about 0.16 µm then and
/// shuts: fmi2Discard in the pulse. The Discard line still names the jump (it is more than a
/// tenth of the thinnest film the step began with), where it once said nothing of it, and no
/// jump warning came before it.
#[test]
fn a_shock_into_a_thin_film_names_the_jump_in_the_discard() {
    let w = 850.0 * std::f64::consts::PI / 30.0;
    let (peak, t0, duration) = (1e5, 0.05, 1e-3);
    let k = 2.0 * std::f64::consts::PI / duration;
    let inputs = |t: f64| {
        let tau = (t - t0).clamp(0.0, duration);
        let inside = (t0..=t0 + duration).contains(&t);
        let after = (t - t0 - duration).max(0.0);
        let half = peak / 2.0;
        Inputs {
            angle: w * t
                + half * (tau * tau / 2.0 + ((k * tau).cos() - 1.0) / (k * k))
                + peak * duration / 2.0 * after,
            speed: w + half * (tau - (k * tau).sin() / k),
            acceleration: if inside {
                half * (1.0 - (k * tau).cos())
            } else {
                0.0
            },
            jerk: if inside {
                half * k * (k * tau).sin()
            } else {
                0.0
            },
            oil_temperature: 39.4,
        }
    };
    let f = Fmu::new("thin-shock", false);
    assert_eq!(f.init(0.0, &inputs(0.0)), OK);
    let h = 1e-4;
    let mut discarded = None;
    for n in 0..600 {
        let t = n as f64 * h;
        match f.step(t, h, &inputs(t)) {
            OK => {}
            DISCARD => {
                discarded = Some(t);
                break;
            }
            other => panic!("status {other} at t = {t}: {:?}", f.messages()),
        }
    }
    let t = discarded.expect("no Discard: the pulse no longer shuts the film");
    assert!((t0..t0 + duration).contains(&t), "Discard at {t} s");
    let discards = f.messages_with(DISCARD, "logStatusDiscard");
    assert_eq!(discards.len(), 1, "{:?}", f.messages());
    assert!(
        discards[0].contains("at the start of this step the input angle jumped by")
            && discards[0].contains("um at the pitch line of"),
        "{}",
        discards[0]
    );
    assert!(f.messages_with(WARNING, "logStatusWarning").is_empty());
}
