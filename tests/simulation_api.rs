//! The plain Rust API: errors as values naming the variable, value and rule; the state is
//! untouched by a refused call; input consistency; solver failure reporting; state round trip.

use idle_rattle::excitation::IdleExcitation;
use idle_rattle::simulation::*;
use idle_rattle::Error;

fn started() -> (Simulation, IdleExcitation) {
    let x = IdleExcitation::thesis_case_1();
    let mut sim = Simulation::new(Config::reference().unwrap()).unwrap();
    sim.initialize(0.0, &x.at(0.0)).unwrap();
    for k in 0..10 {
        sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
            .unwrap();
    }
    (sim, x)
}

#[test]
fn non_finite_inputs_are_refused_and_the_state_is_untouched() {
    let (mut sim, x) = started();
    let before = sim.serialize_state();
    for (name, bad) in [
        (
            "input_shaft.angle",
            Inputs {
                angle: f64::NAN,
                ..x.at(1e-3)
            },
        ),
        (
            "input_shaft.speed",
            Inputs {
                speed: f64::INFINITY,
                ..x.at(1e-3)
            },
        ),
        (
            "input_shaft.acceleration",
            Inputs {
                acceleration: f64::NAN,
                ..x.at(1e-3)
            },
        ),
        (
            "oil_temperature",
            Inputs {
                oil_temperature: f64::NAN,
                ..x.at(1e-3)
            },
        ),
        (
            "oil_temperature",
            Inputs {
                oil_temperature: 400.0,
                ..x.at(1e-3)
            },
        ),
        (
            "input_shaft.speed",
            Inputs {
                speed: 1e5,
                ..x.at(1e-3)
            },
        ),
    ] {
        let e = sim.advance(1.1e-3, &bad).unwrap_err();
        assert!(matches!(e, Error::Value { .. }), "{e}");
        assert!(e.to_string().contains(name), "{e}");
        assert_eq!(
            sim.serialize_state(),
            before,
            "state changed by a refused call ({name})"
        );
    }
    // A later valid value works.
    sim.advance(1.1e-3, &x.at(1e-3)).unwrap();
    assert!(sim.time() == 1.1e-3);
}

#[test]
fn bad_overrides_name_the_variable_and_range() {
    for (i, b) in [(0usize, 0.0), (3, -1e-6), (6, f64::NAN)] {
        let mut cfg = Config::reference().unwrap();
        cfg.backlash[i] = Some(b);
        let e = Simulation::new(cfg).unwrap_err().to_string();
        assert!(
            e.contains(&format!("mesh[{}].backlash", i + 1))
                && e.contains("must be within [1, 1000] µm"),
            "{e}"
        );
    }
    let mut cfg = Config::reference().unwrap();
    cfg.bore_clearance[2] = Some(0.0);
    let e = Simulation::new(cfg).unwrap_err().to_string();
    assert!(e.contains("mesh[3].bore_clearance"), "{e}");
    let mut cfg = Config::reference().unwrap();
    cfg.solver.fixed_step = 0.0;
    assert!(Simulation::new(cfg)
        .unwrap_err()
        .to_string()
        .contains("solver.fixed_step"));
}

/// The library refuses what the FMU's model description declares out of range, at the same
/// bounds (before session 35 it took a tolerance up to 1e-5 m, a fixed step up to 1e-3 s and
/// an initial film fraction in (0, 1), which the FMU and `idle-rattle --set` refuse).
#[test]
fn the_library_takes_the_ranges_the_fmu_declares() {
    use idle_rattle::fmi2::variables::by_name;
    type Setter = fn(&mut Config, f64);
    let cases: [(&str, Setter, f64); 4] = [
        ("solver.tolerance", |c, v| c.solver.tolerance = v, 1e-9),
        ("solver.fixed_step", |c, v| c.solver.fixed_step = v, 1e-6),
        ("solver.max_step", |c, v| c.solver.max_step = v, 5e-5),
        (
            "initial.drive_film_fraction",
            |c, v| c.initial.drive_film_fraction = Some(v),
            0.5,
        ),
    ];
    for (name, set, _) in cases {
        let var = by_name(name).unwrap();
        let (lo, hi) = (var.min.unwrap(), var.max.unwrap());
        for (value, accepted) in [
            (lo, true),
            (hi, true),
            (hi * 1.01, false),
            (lo * 0.99, false),
        ] {
            let mut cfg = Config::reference().unwrap();
            set(&mut cfg, value);
            match Simulation::new(cfg) {
                Ok(_) => assert!(
                    accepted,
                    "{name} = {value:e} accepted, above {hi:e} or below {lo:e}"
                ),
                Err(e) => {
                    let e = e.to_string();
                    assert!(
                        !accepted,
                        "{name} = {value:e} refused inside [{lo:e}, {hi:e}]: {e}"
                    );
                    assert!(e.contains(name) && e.contains("must be in ["), "{e}");
                }
            }
        }
    }
    // The bounds themselves, from the and the thesis's numbers rather than the table:
    // thesis mode's 1 µs step and production's 1e-9 m tolerance are well inside.
    assert!(by_name("solver.fixed_step").unwrap().max.unwrap() >= 1e-6);
    assert!(by_name("solver.tolerance").unwrap().max.unwrap() >= 1e-9);
}

#[test]
fn angle_jumps_against_the_speed_integral_are_flagged() {
    let (mut sim, x) = started();
    let t = sim.time();
    sim.advance(t + 1e-4, &x.at(t)).unwrap();
    assert!(!sim.input_check().warn, "{:?}", sim.input_check());
    let t = sim.time();
    // Backwards by 0.2 mrad: the drive films open, the (wide) coast films close by a few µm.
    let jumped = Inputs {
        angle: x.at(t).angle - 2e-4,
        ..x.at(t)
    };
    sim.advance(t + 1e-4, &jumped).unwrap();
    let c = *sim.input_check();
    assert!(c.warn && (c.angle_jump + 2e-4).abs() < 1e-9, "{c:?}");
    // The largest operating pitch radius of an input pinion, by hand: r_p = c z_p / (z_p + z_w)
    // (operating pitch radii share the centre distance in the ratio of the teeth). Of the
    // reference file's input pairs, the 6th: 74.6 mm · 38 / 67 = 42.310 mm (the 4th, with the
    // same 38-tooth gear on shaft 1's 80.1 mm, is 41.696 mm); 0.2 mrad there is 8.462 µm.
    let r_6th = 74.6e-3 * 38.0 / 67.0;
    assert_eq!(c.worst_pair, 5, "{c:?}");
    assert!(
        // 1e-5: the angle jump itself is 2e-4 rad to within 1e-9 rad (asserted above); the
        // 4th pinion would be 1.5 % off.
        (c.pitch_line_jump / (r_6th * 2e-4) - 1.0).abs() < 1e-5,
        "{c:?}: expected {:.6e} m",
        r_6th * 2e-4
    );
}

/// A film that would collapse is a value: the solver error names the mesh and the time, and
/// the simulation stays at the last successful substep, from which it can go on.
#[test]
fn collapsing_film_is_reported_with_mesh_and_time() {
    let mut cfg = Config::reference().unwrap();
    cfg.variant = Variant::SinglePair(4);
    cfg.solver.min_step = 1e-9;
    let mut sim = Simulation::new(cfg).unwrap();
    let ins = Inputs::default();
    sim.initialize(0.0, &ins).unwrap();
    // An input angle jump of 2 mrad drives the 5th pinion (r ≈ 37.9 mm) 76 µm into its wheel:
    // through the whole drive film.
    let bad = Inputs { angle: 2e-3, ..ins };
    let e = sim.advance(1e-4, &bad).unwrap_err();
    let Error::Solver(se) = &e else { panic!("{e}") };
    assert_eq!(se.mesh, Some(4), "{e}");
    assert!(se.time >= 0.0 && se.time < 1e-4);
    assert!(e.to_string().contains("5th"), "{e}");
    assert_eq!(sim.time(), se.time);
    assert!(sim.input_check().warn);
    // Going on with consistent inputs works.
    let t = sim.time();
    sim.advance(
        t + 1e-4,
        &Inputs {
            angle: ins.speed * t,
            ..ins
        },
    )
    .unwrap();
}

#[test]
fn state_round_trip_and_rejection() {
    let (mut sim, x) = started();
    let saved = sim.serialize_state();
    let (saved_time, saved_state, saved_outputs) = (sim.time(), *sim.state(), *sim.outputs());
    // The copy runs on past the save point (so that restoring has something to undo)...
    let mut copy = sim.clone();
    for k in 10..30 {
        copy.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
            .unwrap();
    }
    assert!(copy.time() > saved_time && copy.state() != &saved_state);
    // ... and is put back: time, state and outputs are those saved,
    copy.deserialize_state(&saved).unwrap();
    assert_eq!(copy.time(), saved_time);
    assert_eq!(copy.state(), &saved_state);
    assert_eq!(copy.outputs(), &saved_outputs);
    assert_eq!(copy.serialize_state(), saved);
    // and it continues as the original does from the save point.
    for k in 10..20 {
        sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
            .unwrap();
        copy.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
            .unwrap();
    }
    assert_eq!(sim.outputs(), copy.outputs());
    assert_eq!(sim.state(), copy.state());
    // A truncated snapshot is rejected and changes nothing.
    let before = copy.serialize_state();
    assert!(copy.deserialize_state(&saved[..saved.len() - 8]).is_err());
    assert_eq!(copy.serialize_state(), before);
}

/// A state buffer of the right length whose values no run could reach (a forged or
/// hand-edited FMU state: the FMU's checksum cannot tell) is refused, naming the value, and
/// changes nothing; before session 35 NaN and inf were taken and reached the outputs.
#[test]
fn a_state_no_run_can_reach_is_refused() {
    let (mut sim, _) = started();
    let saved = sim.serialize_state();
    let word = |k: usize| k * 8..(k + 1) * 8;
    // The layout: t, q[11], v[11], a[11], h_next, ... (each an f64).
    for (k, value, expected) in [
        (0, f64::NAN, "time = NaN: must be finite"),
        (
            1 + 3,
            f64::INFINITY,
            "displacement[3] = inf: must be finite",
        ),
        (12, f64::NAN, "velocity[0] = NaN"),
        (23 + 10, f64::NEG_INFINITY, "acceleration[10] = -inf"),
        (34, -1.0, "next substep = -1e0: must be finite and >= 0"),
    ] {
        let mut forged = saved.clone();
        forged[word(k)].copy_from_slice(&value.to_le_bytes());
        let e = sim.deserialize_state(&forged).unwrap_err().to_string();
        assert!(e.contains(expected), "{e}");
        assert_eq!(
            sim.serialize_state(),
            saved,
            "a refused state changed the simulation"
        );
    }
    // The control: the saved words themselves at those places are what the layout says.
    assert_eq!(
        f64::from_le_bytes(saved[word(0)].try_into().unwrap()),
        sim.time()
    );
    assert_eq!(
        f64::from_le_bytes(saved[word(12)].try_into().unwrap()),
        sim.state().v[0]
    );
    sim.deserialize_state(&saved).unwrap();
}

/// An input angle nobody drives (held at its start value while the speed turns the shaft, as
/// a master holds an unconnected input) is integrated from the given kinematics instead of
/// being followed: the run equals, to rounding, one whose angle is driven consistently
/// (φ = ω t at constant speed), and the check says so. Followed, the held angle would pull
/// the pinion back by ω h at every step (the films close within a few steps).
#[test]
fn an_angle_nobody_drives_is_integrated_from_the_speed() {
    let speed = 810.0 * std::f64::consts::PI / 30.0;
    let steady = Inputs {
        angle: 0.0,
        speed,
        acceleration: 0.0,
        jerk: 0.0,
        oil_temperature: 39.4,
    };
    let run = |driven: bool| {
        let mut sim = Simulation::new(Config::reference().unwrap()).unwrap();
        sim.initialize(0.0, &steady).unwrap();
        let mut held = Vec::new();
        for k in 0..300 {
            let t = k as f64 * 1e-4;
            let angle = if driven { speed * t } else { 0.0 };
            sim.advance(t + 1e-4, &Inputs { angle, ..steady }).unwrap();
            held.push(sim.input_check().angle_held);
            assert!(!sim.input_check().warn, "step {k}: {:?}", sim.input_check());
        }
        (*sim.outputs(), held)
    };
    let (driven, driven_held) = run(true);
    let (held, held_flags) = run(false);
    assert!(
        driven_held.iter().all(|&h| !h),
        "a driven angle is never taken as held"
    );
    // The first step starts where the angle was given (nothing to integrate yet); every
    // later one integrates.
    assert!(!held_flags[0] && held_flags[1..].iter().all(|&h| h));
    for i in 0..7 {
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-6 * b.abs().max(1e-12);
        assert!(
            close(held.wheel_speed[i], driven.wheel_speed[i])
                && close(held.drive_film[i], driven.drive_film[i])
                && close(held.coast_film[i], driven.coast_film[i]),
            "pair {i}: held {:?} against driven {:?}",
            (held.wheel_speed[i], held.drive_film[i], held.coast_film[i]),
            (
                driven.wheel_speed[i],
                driven.drive_film[i],
                driven.coast_film[i]
            )
        );
    }
}

/// `initialize` starts afresh: a simulation that has run (and so keeps production mode's
/// iteration matrix from its last step) and is initialised again gives the bits of a new one.
#[test]
fn initialize_again_gives_the_bits_of_a_new_simulation() {
    let x = IdleExcitation::thesis_case_1();
    let run = |sim: &mut Simulation| -> Vec<u8> {
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        for k in 0..40 {
            sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
                .unwrap();
        }
        sim.serialize_state()
    };
    let mut fresh = Simulation::new(Config::reference().unwrap()).unwrap();
    let expected = run(&mut fresh);
    let (mut used, _) = started();
    for k in 10..300 {
        used.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
            .unwrap();
    }
    assert!(run(&mut used) == expected, "re-initialised state differs");
}
