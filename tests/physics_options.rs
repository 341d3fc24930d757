//! The thesis-faithful options are enum parameters of one code path; each test here shows
//! what one of them changes (thesis errata 1–3, 5).

use idle_rattle::eigen::analyse;
use idle_rattle::excitation::IdleExcitation;
use idle_rattle::physics::drag::petrov_coefficient;
use idle_rattle::physics::dynamics::Dynamics;
use idle_rattle::simulation::*;
use idle_rattle::solver::{Evaluation, Vector};
use idle_rattle::transmission::PetrovForm;

fn sim_with(film: FilmOptions, variant: Variant) -> Simulation {
    let mut cfg = Config::reference().unwrap();
    cfg.film = film;
    cfg.variant = variant;
    Simulation::new(cfg).unwrap()
}

/// Evaluate the generalized force on wheel `i` with the wheel displaced by `s` [m] of pitch-
/// circle displacement from its initial position (pinion at rest in angle, both turning at the
/// kinematic speed).
fn wheel_force(sim: &Simulation, i: usize, s: f64) -> f64 {
    let mut d: Dynamics = sim.dynamics().clone();
    let st = sim.state();
    let mut q: Vector = st.q;
    let v: Vector = st.v;
    q[i] += s / d.pairs[i].geometry.wheel_pitch_radius;
    let mut out = Evaluation::default();
    d.evaluate(st.t, &q, &v, false, &mut out).unwrap();
    // Film part only: remove drag and friction.
    out.force[i] - d.diagnostics.mesh[i].drag_torque - d.diagnostics.mesh[i].friction_torque
}

/// Errata 3: with one film (eq. 3.23) a wheel that overtakes its pinion is still pushed
/// forward; with two flank films the coast film pushes it back.
#[test]
fn single_film_pushes_an_overtaking_wheel_forward_two_flanks_catch_it() {
    let ins = Inputs::default();
    let mut two = sim_with(FilmOptions::default(), Variant::SinglePair(4));
    two.initialize(0.0, &ins).unwrap();
    let b = two.dynamics().pairs[4].backlash;
    let c = two.dynamics().pairs[4].gap_map;
    // Wheel ahead so far that the coast film is 1 µm (drive film ~ b − 1 µm).
    let h_drive0 = two.outputs().drive_film[4];
    let s_ahead = (b - 1e-6 - h_drive0) / c;
    let film_torque_two = wheel_force(&two, 4, s_ahead);
    assert!(
        film_torque_two < 0.0,
        "two-flank film torque on an overtaking wheel: {film_torque_two}"
    );

    let mut one = sim_with(FilmOptions::thesis(), Variant::SinglePair(4));
    one.initialize(0.0, &ins).unwrap();
    // Single film: its thickness b − c_map |s| falls with |s| whichever way the wheel moves, so
    // a wheel ahead (here by half the backlash at this model's own gap mapping, the printed
    // one of errata 1, so not the two-flank case's displacement) is pushed forward.
    let c1 = one.dynamics().pairs[4].gap_map;
    let film_torque_one = wheel_force(&one, 4, 0.5 * b / c1);
    assert!(
        film_torque_one > 0.0,
        "single-film torque: {film_torque_one}"
    );
    let film_torque_one_behind = wheel_force(&one, 4, -0.5 * b / c1);
    assert!(film_torque_one_behind > 0.0);
    // |s| symmetric: same magnitude ahead and behind (rolling term only, mesh unchanged).
    // (up to the 1e-12 rad initial offset of section 3.7)
    assert!(
        (film_torque_one / film_torque_one_behind - 1.0).abs() < 1e-6,
        "{film_torque_one} vs {film_torque_one_behind}"
    );
}

/// Errata 1: the printed gap mapping (divide by c_p = cos α_n cos β) instead of multiply (by
/// c = cos α_wt cos β_b, the same number at the standard centre distance) changes the film
/// stiffness seen by the wheel from c² k to (c / c_p) k (the force is always mapped by c), at
/// the same steady film. Shown on the equations of motion themselves: the film's generalized
/// torque on each wheel, differenced over a small turn of the wheel at the initial state with
/// the teeth held (central differences, δh = 1e-3 h), stiffens by 1 / (c c_p) under the printed
/// mapping (1.34–1.45); the
/// eigen-analysis's single-wheel frequencies follow the same ratio squared (so eq. 4.22's
/// linearisation is that of the integrated model), and the steady film is the same.
#[test]
fn printed_gap_mapping_scales_film_stiffness() {
    let ins = Inputs::default();
    let mut normal = sim_with(FilmOptions::default(), Variant::Full);
    let mut printed = sim_with(
        FilmOptions {
            gap_mapping: GapMapping::PrintedDivide,
            ..FilmOptions::default()
        },
        Variant::Full,
    );
    normal.initialize(0.0, &ins).unwrap();
    printed.initialize(0.0, &ins).unwrap();
    let a = analyse(&normal, &ins).unwrap();
    let b = analyse(&printed, &ins).unwrap();
    for i in 0..PAIRS {
        let geometry = &normal.dynamics().pairs[i].geometry;
        let (c, c_p) = (geometry.gap_factor, geometry.printed_gap_factor);
        let h0 = normal.outputs().drive_film[i];
        assert!((printed.outputs().drive_film[i] / h0 - 1.0).abs() < 1e-9);
        let ds = 1e-3 * h0 / c;
        let stiffness = |sim: &Simulation| {
            let film_torque = |s: f64| {
                // The teeth held where they are (no film-rate term from the mesh's motion).
                let mut d: Dynamics = sim.dynamics().clone();
                let st = sim.state();
                d.film.frozen_mesh_angle = Some(d.pinion.at(st.t).0);
                let mut q: Vector = st.q;
                q[i] += s / d.pairs[i].geometry.wheel_pitch_radius;
                let mut out = Evaluation::default();
                d.evaluate(st.t, &q, &st.v, false, &mut out).unwrap();
                d.diagnostics.mesh[i].film_torque
            };
            (film_torque(-ds) - film_torque(ds)) / (2.0 * ds)
        };
        let (k_normal, k_printed) = (stiffness(&normal), stiffness(&printed));
        assert!(k_normal > 0.0, "pair {i}: {k_normal}");
        let ratio = k_printed / k_normal;
        assert!(
            (ratio * c * c_p - 1.0).abs() < 1e-4,
            "pair {i}: stiffness ratio {ratio}, 1/(c c_p) = {}",
            1.0 / (c * c_p)
        );
        let hz = b.pairs[i].single_wheel_hz / a.pairs[i].single_wheel_hz;
        assert!(
            (hz * hz / ratio - 1.0).abs() < 1e-4,
            "pair {i}: frequency ratio² {} vs stiffness ratio {ratio}",
            hz * hz
        );
        assert!((b.pairs[i].mean_drive_film / a.pairs[i].mean_drive_film - 1.0).abs() < 1e-9);
        assert!(c > 0.75 && c < 0.9);
    }
}

/// Errata 2: the printed squeeze velocity −|ṡ| makes every motion a closing one, so the squeeze
/// term never switches off; with the true derivative it is zero whenever the film opens.
#[test]
fn printed_squeeze_sign_never_switches_off() {
    let x = IdleExcitation::thesis_case_1();
    let mut zero_fraction = Vec::new();
    for squeeze in [SqueezeForm::Derivative, SqueezeForm::PrintedNegativeAbs] {
        let mut sim = sim_with(
            FilmOptions {
                squeeze,
                ..FilmOptions::default()
            },
            Variant::SinglePair(4),
        );
        sim.initialize(0.0, &x.at(0.0)).unwrap();
        let (mut zeros, mut n) = (0, 0);
        for k in 0..2000 {
            sim.advance((k + 1) as f64 * 1e-4, &x.at(k as f64 * 1e-4))
                .unwrap();
            if k > 500 {
                let m = &sim.dynamics().diagnostics.mesh[4];
                n += 1;
                if m.drive.squeeze == 0.0 {
                    zeros += 1;
                }
            }
        }
        zero_fraction.push(zeros as f64 / n as f64);
    }
    assert!(
        zero_fraction[0] > 0.2,
        "true derivative: opening phases have no squeeze term: {zero_fraction:?}"
    );
    assert!(
        zero_fraction[1] < 0.01,
        "printed −|ṡ|: squeeze always on: {zero_fraction:?}"
    );
}

/// Errata 5: textbook Petrov drag is (R + C)/(4R)⁻¹ ≈ 4× the printed form; the reference data
/// declare the textbook form.
#[test]
fn petrov_forms_and_reference_choice() {
    let p = petrov_coefficient(PetrovForm::Printed, 0.05, 0.024, 0.02, 10e-6);
    let t = petrov_coefficient(PetrovForm::Textbook, 0.05, 0.024, 0.02, 10e-6);
    assert!((p / t - (0.024 + 10e-6) / (4.0 * 0.024)).abs() < 1e-12);
    let def = idle_rattle::transmission::TransmissionDef::reference().unwrap();
    assert_eq!(def.drag.petrov, PetrovForm::Textbook);
    // The code default when the file says nothing is the printed form.
    assert_eq!(PetrovForm::default(), PetrovForm::Printed);
}

/// What the three printed forms do together (`FilmOptions::thesis()`, the FMU's
/// `model.flank_model = 2`) on the README's idle case: the printed squeeze −|ṡ| (errata 2)
/// is never positive, so the squeeze term also acts while a film opens and pushes a
/// rebounding wheel on in the direction it moves; with one film (errata 3) the wheel then
/// crosses its backlash and the film, pushing it forward again, shuts. The run stops within
/// 20 ms (measured: the reverse pair at 10.5 ms at a constant 810 rpm). The single film with
/// the true squeeze derivative (the printed gap mapping or not) runs the same 0.3 s, and so
/// do the defaults: the printed squeeze is what fails, which is why the README says the
/// printed forms cannot reproduce the thesis's figures.
#[test]
fn the_printed_squeeze_shuts_the_single_film_at_idle() {
    let x = IdleExcitation::new(810.0, 39.4);
    let steady = |t: f64| Inputs {
        angle: x.mean_speed * t,
        speed: x.mean_speed,
        ..x.at(0.0)
    };
    let run = |film: FilmOptions, until: f64| -> Result<(), (f64, String)> {
        let mut sim = sim_with(film, Variant::Full);
        sim.initialize(0.0, &steady(0.0)).unwrap();
        let h = 1e-4;
        for k in 0..(until / h).round() as usize {
            let t = k as f64 * h;
            sim.advance(t + h, &steady(t))
                .map_err(|e| (t, e.to_string()))?;
        }
        Ok(())
    };
    let Err((t, cause)) = run(FilmOptions::thesis(), 0.3) else {
        panic!("the three printed forms ran the idle case for 0.3 s");
    };
    assert!(t < 0.02, "stopped only at {t} s: {cause}");
    assert!(cause.contains("film"), "{cause}");
    for (name, film) in [
        (
            "single film, true squeeze",
            FilmOptions {
                flank: FlankModel::SingleFilm,
                ..FilmOptions::default()
            },
        ),
        (
            "single film, printed gap mapping, true squeeze",
            FilmOptions {
                squeeze: SqueezeForm::Derivative,
                ..FilmOptions::thesis()
            },
        ),
        ("defaults", FilmOptions::default()),
    ] {
        run(film, 0.3).unwrap_or_else(|(t, e)| panic!("{name}: stopped at {t} s: {e}"));
    }
}
