//! The FMU's built-in idle excitation (`excitation.enabled`): the input shaft follows the
//! library's [`IdleExcitation`] with the parameters' mean speed and engine orders, exactly as
//! if a master set that excitation's angle, speed, acceleration and jerk as inputs at every
//! communication point; the input-shaft inputs are then ignored, the oil temperature stays an
//! input, and the parameters travel with a serialised FMU state.
//!
//! Run: `cargo test --release --test excitation`.

mod robustness_support;

use idle_rattle::excitation::{EngineOrder, IdleExcitation, DEFAULT_ORDERS};
use idle_rattle::fmi2::ffi::*;
use idle_rattle::fmi2::types::*;
use idle_rattle::simulation::Inputs;
use robustness_support::*;

const H: f64 = 1e-4;
const STEPS: usize = 300;

fn set_boolean(f: &Fmu, name: &str, value: bool) -> fmi2Status {
    let v = fmi2Boolean::from(value);
    unsafe { fmi2SetBoolean(f.c, &vr(name), 1, &v) }
}

/// Outputs as bit patterns, for exact comparison (NaN included).
fn bits(f: &Fmu) -> Vec<(String, u64)> {
    f.outputs()
        .into_iter()
        .map(|(n, x)| (n, x.to_bits()))
        .collect()
}

/// An excitation away from the defaults: 900 rpm, the 2nd order at 300 rad/s² with a phase,
/// the 4th order switched off.
fn custom() -> IdleExcitation {
    let mut orders: Vec<EngineOrder> = DEFAULT_ORDERS
        .iter()
        .map(|&(order, amplitude)| EngineOrder {
            order,
            amplitude,
            phase: 0.0,
        })
        .collect();
    orders[1].amplitude = 300.0;
    orders[1].phase = 0.4;
    orders[2].amplitude = 0.0;
    IdleExcitation {
        mean_speed: 900.0 * std::f64::consts::PI / 30.0,
        orders,
        oil_temperature: 45.0,
    }
}

/// Sets `x` as the FMU's built-in excitation (in initialization mode's predecessor state).
fn set_excitation(f: &Fmu, x: &IdleExcitation) {
    assert_eq!(set_boolean(f, "excitation.enabled", true), OK);
    assert_eq!(f.set_real("excitation.mean_speed", x.mean_speed), OK);
    for (k, o) in x.orders.iter().enumerate() {
        let k = k + 1;
        assert_eq!(
            f.set_real(&format!("excitation.order[{k}].number"), o.order),
            OK
        );
        assert_eq!(
            f.set_real(&format!("excitation.order[{k}].amplitude"), o.amplitude),
            OK
        );
        assert_eq!(
            f.set_real(&format!("excitation.order[{k}].phase"), o.phase),
            OK
        );
    }
}

/// Inputs a master would set with the excitation's own oil temperature.
fn oil_only(x: &IdleExcitation) -> Inputs {
    Inputs {
        angle: 0.0,
        speed: 0.0,
        acceleration: 0.0,
        jerk: 0.0,
        oil_temperature: x.oil_temperature,
    }
}

#[test]
fn the_builtin_excitation_is_the_same_kinematics_given_as_inputs() {
    for x in [IdleExcitation::thesis_case_1(), custom()] {
        // Driven from outside: the excitation's kinematics at every communication point.
        let driven = Fmu::new("driven", false);
        assert_eq!(driven.init(0.0, &x.at(0.0)), OK);
        // Built in: only the oil temperature is set; the input-shaft inputs hold values that
        // would be nonsense as kinematics (a standing shaft), and are ignored.
        let builtin = Fmu::new("builtin", false);
        set_excitation(&builtin, &x);
        assert_eq!(builtin.init(0.0, &oil_only(&x)), OK);
        assert_eq!(bits(&builtin), bits(&driven), "after initialisation");
        for k in 0..STEPS {
            let t = k as f64 * H;
            assert_eq!(driven.step(t, H, &x.at(t)), OK, "{:?}", driven.messages());
            assert_eq!(
                builtin.step(t, H, &oil_only(&x)),
                OK,
                "{:?}",
                builtin.messages()
            );
            assert_eq!(bits(&builtin), bits(&driven), "after step {k}");
        }
        // Not trivially equal: the wheels move.
        assert!(driven.get_real("wheel[2].speed").abs() > 1.0);
    }
}

#[test]
fn the_oil_temperature_stays_an_input() {
    let x = IdleExcitation::thesis_case_1();
    let run = |oil_after: f64| {
        let f = Fmu::new("oil", false);
        set_excitation(&f, &x);
        assert_eq!(f.init(0.0, &oil_only(&x)), OK);
        let mut inputs = oil_only(&x);
        for k in 0..100 {
            if k == 50 {
                inputs.oil_temperature = oil_after;
            }
            assert_eq!(f.step(k as f64 * H, H, &inputs), OK);
        }
        (
            f.get_real("oil_viscosity"),
            f.get_real("mesh[1].film_thickness"),
        )
    };
    let (same, warmer) = (run(39.4), run(60.0));
    assert!(
        warmer.0 < 0.6 * same.0,
        "viscosity {} at 60 °C against {} at 39.4 °C",
        warmer.0,
        same.0
    );
    assert_ne!(warmer.1.to_bits(), same.1.to_bits());
}

#[test]
fn excitation_parameters_read_back_and_are_checked() {
    let f = Fmu::new("params", false);
    unsafe {
        assert_eq!(fmi2SetupExperiment(f.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(f.c), OK);
    }
    // Start values (read in initialization mode): off, 810 rpm, the library's default orders.
    assert_eq!(
        f.get_real("excitation.mean_speed"),
        810.0 * std::f64::consts::PI / 30.0
    );
    for (k, (order, amplitude)) in DEFAULT_ORDERS.iter().enumerate() {
        let k = k + 1;
        assert_eq!(f.get_real(&format!("excitation.order[{k}].number")), *order);
        assert_eq!(
            f.get_real(&format!("excitation.order[{k}].amplitude")),
            *amplitude
        );
        assert_eq!(f.get_real(&format!("excitation.order[{k}].phase")), 0.0);
    }
    assert!(!f.get_boolean("excitation.enabled"));
    // Out of range: the error names the variable, the value and the range.
    f.clear();
    assert_eq!(f.set_real("excitation.order[2].amplitude", -5.0), ERROR);
    let log = f.messages_with(ERROR, "logStatusError").join("\n");
    assert!(
        log.contains("`excitation.order[2].amplitude` = -5") && log.contains("[0, 1e6]"),
        "{log}"
    );
}

/// Each parameter within its range, together beyond the input speeds the model accepts: at
/// 1990 rad/s the default orders swing the shaft to 1990 + Σ A_k / (n_k Ω) = 1990.127 rad/s,
/// still inside ±2000; with the 2nd order at 40 000 rad/s², 2000.072: refused at
/// initialisation, naming the excitation's parameters (not the ignored input speed).
#[test]
fn an_excitation_beyond_the_input_speed_limit_is_refused_at_initialisation() {
    let x = IdleExcitation::thesis_case_1();
    let peak = |amplitude2: f64| {
        let omega = 1990.0;
        omega
            + DEFAULT_ORDERS
                .iter()
                .enumerate()
                .map(|(k, &(n, a))| if k == 1 { amplitude2 } else { a } / (n * omega))
                .sum::<f64>()
    };
    assert!(peak(420.0) < 2000.0 && peak(40_000.0) > 2000.0);
    for (amplitude2, expected) in [(420.0, OK), (40_000.0, ERROR)] {
        let f = Fmu::new("fast", false);
        assert_eq!(set_boolean(&f, "excitation.enabled", true), OK);
        assert_eq!(f.set_real("excitation.mean_speed", 1990.0), OK);
        assert_eq!(f.set_real("excitation.order[2].amplitude", amplitude2), OK);
        assert_eq!(f.init(0.0, &oil_only(&x)), expected, "{:?}", f.messages());
        if expected == ERROR {
            let log = f.messages_with(ERROR, "logStatusError").join("\n");
            assert!(
                log.contains("`excitation.mean_speed` = 1990 rad/s")
                    && log.contains("2000.072")
                    && log.contains("beyond the 2000 rad/s"),
                "{log}"
            );
        } else {
            for k in 0..50 {
                assert_eq!(
                    f.step(k as f64 * H, H, &oil_only(&x)),
                    OK,
                    "{:?}",
                    f.messages()
                );
            }
        }
    }
}

#[test]
fn the_excitation_travels_with_a_serialised_state() {
    let x = custom();
    let f = Fmu::new("saved", false);
    set_excitation(&f, &x);
    assert_eq!(f.init(0.0, &oil_only(&x)), OK);
    for k in 0..100 {
        assert_eq!(f.step(k as f64 * H, H, &oil_only(&x)), OK);
    }
    let state = f.get_state();
    let mut size = 0usize;
    unsafe { assert_eq!(fmi2SerializedFMUstateSize(f.c, state, &mut size), OK) };
    let mut bytes = vec![0 as fmi2Byte; size];
    unsafe {
        assert_eq!(
            fmi2SerializeFMUstate(f.c, state, bytes.as_mut_ptr(), size),
            OK
        )
    };
    f.free_state(state);
    // A fresh instance with the default parameters (excitation off) takes everything from the
    // state, the excitation included.
    let g = Fmu::new("restored", false);
    let mut restored: fmi2FMUstate = std::ptr::null_mut();
    unsafe {
        assert_eq!(
            fmi2DeSerializeFMUstate(g.c, bytes.as_ptr(), size, &mut restored),
            OK,
            "{:?}",
            g.messages()
        );
    }
    g.set_state(restored);
    g.free_state(restored);
    assert!(g.get_boolean("excitation.enabled"));
    for k in 100..200 {
        let t = k as f64 * H;
        assert_eq!(f.step(t, H, &oil_only(&x)), OK);
        assert_eq!(g.step(t, H, &oil_only(&x)), OK, "{:?}", g.messages());
        assert_eq!(bits(&g), bits(&f), "after step {k}");
    }
}

/// With the built-in excitation the master sets no input, so an input-angle jump (the
/// excitation's angle at a step's start against the motion extrapolated over a step too long
/// for its orders: 5 ms against the 2nd order's 37 ms period at 810 rpm) is advice about the
/// step, not about inputs: the warning says the excitation drives the shaft and asks for a
/// shorter step, not for "mutually consistent" inputs. At 1 ms the same run gives no warning.
#[test]
fn a_jump_under_the_builtin_excitation_asks_for_a_shorter_step() {
    let x = IdleExcitation::new(810.0, 39.4);
    for (h, warned) in [(5e-3, true), (1e-3, false)] {
        let f = Fmu::new("long-steps", false);
        set_excitation(&f, &x);
        assert_eq!(f.init(0.0, &oil_only(&x)), OK);
        let mut jump_lines = Vec::new();
        for k in 0..20 {
            let s = f.step(k as f64 * h, h, &oil_only(&x));
            if s != OK {
                assert!(warned, "status {s} at {h} s steps: {:?}", f.messages());
                jump_lines = f.messages_with(WARNING, "logStatusWarning");
                break;
            }
        }
        if warned {
            let line = jump_lines
                .first()
                .unwrap_or_else(|| panic!("no warning at {h} s"));
            assert!(
                line.contains("jumps by")
                    && line.contains("The built-in excitation drives the shaft")
                    && !line.contains("mutually consistent"),
                "{line}"
            );
        } else {
            assert!(jump_lines.is_empty(), "{jump_lines:?}");
        }
    }
}
