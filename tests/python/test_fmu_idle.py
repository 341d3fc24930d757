"""The idle case (thesis section 6.3: 810 rpm with 2nd, 4th and 6th engine orders, 39.4 °C)
through fmpy.simulate_fmu with a structured input array, compared with the library driven
directly by `idle-rattle run`, plus what the physics must show in that run."""

import json
import subprocess

import fmpy
import numpy as np
import pytest

from conftest import (
    IDLE_TEMPERATURE,
    PAIRS,
    REVERSE,
    THESIS_VISCOSITY,
    TRANSMISSION_FILE,
    assert_close,
    communication_times,
    idle_inputs,
    idle_kinematics,
    output_names,
    physics_check,
    read_output_csv,
    read_resource_toml,
    write_input_csv,
)

STOP_TIME = 0.05
OUTPUT_INTERVAL = 1e-4


@pytest.fixture(scope="module")
def idle_signal():
    return idle_inputs(communication_times(STOP_TIME, OUTPUT_INTERVAL))


@pytest.fixture(scope="module")
def idle_result(fmu_path, model_description, idle_signal):
    """fmpy.simulate_fmu on the packaged FMU: structured array, time + every output."""
    return fmpy.simulate_fmu(
        str(fmu_path),
        start_time=0.0,
        stop_time=STOP_TIME,
        output_interval=OUTPUT_INTERVAL,
        input=idle_signal,
        output=output_names(model_description),
    )


def columns(result, names):
    return np.column_stack([np.asarray(result[n], dtype=float) for n in names])


def test_simulate_fmu_samples_every_communication_point(
    idle_result, idle_signal, model_description
):
    names = output_names(model_description)
    assert len(idle_result) == len(idle_signal), "one row per communication point, t0 included"
    np.testing.assert_allclose(idle_result["time"], idle_signal["time"], rtol=0, atol=1e-12)
    values = columns(idle_result, names)
    bad = sorted({names[c] for c in np.nonzero(~np.isfinite(values))[1]})
    assert not bad, f"non-finite outputs: {bad}"
    for i in range(1, PAIRS + 1):
        impacts = np.asarray(idle_result[f"mesh[{i}].impacts"], dtype=float)
        assert (impacts >= 0).all() and (np.diff(impacts) >= 0).all(), (
            f"mesh[{i}].impacts must be a running count (non-negative, non-decreasing)"
        )


@pytest.mark.cli
def test_fmu_matches_library_run_through_cli(
    idle_result, idle_signal, model_description, cli_path, tmp_path
):
    """Same inputs (row k applies from t_k to t_{k+1}) → same outputs to 1e-9 relative."""
    in_csv = tmp_path / "IN.csv"
    out_csv = tmp_path / "OUT.csv"
    write_input_csv(in_csv, idle_signal)
    run = subprocess.run(
        [str(cli_path), "run", "--input", str(in_csv), "--output", str(out_csv)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert run.returncode == 0, f"idle-rattle run failed ({run.returncode}):\n{run.stderr[-4000:]}"
    header, data = read_output_csv(out_csv)
    names = output_names(model_description)
    assert header[0] == "time", f"OUT.csv must start with `time`, has {header[:3]}"
    assert sorted(header[1:]) == sorted(names), (
        f"OUT.csv columns differ from the FMU outputs: only CLI {sorted(set(header[1:]) - set(names))}, "
        f"only FMU {sorted(set(names) - set(header[1:]))}"
    )
    assert data.shape[0] == len(idle_signal), (
        f"OUT.csv has {data.shape[0]} rows, expected {len(idle_signal)}"
    )
    index = {h: c for c, h in enumerate(header)}
    cli_values = data[:, [index[n] for n in names]]
    assert_close(data[:, 0:1], idle_signal["time"].reshape(-1, 1), ["time"], what="time column")
    assert_close(columns(idle_result, names), cli_values, names, rtol=1e-9, what="FMU vs CLI")


@pytest.mark.physics
def test_films_positive_and_finite(idle_result):
    for i in range(1, PAIRS + 1):
        for name in (f"mesh[{i}].film_thickness", f"mesh[{i}].coast_film_thickness"):
            film = np.asarray(idle_result[name])
            physics_check(
                bool(np.isfinite(film).all() and (film > 0).all() and (film < 1e-3).all()),
                f"`{name}` must stay in (0, 1 mm); range [{film.min():.3e}, {film.max():.3e}] m",
            )


@pytest.mark.physics
def test_viscosity_matches_thesis_at_idle_temperature(idle_result):
    # Thesis 3.8 / 6.3: 0.05122 Pa·s at 39.4 °C (the Vogel fit of the reference data is within 0.03 %).
    expected = THESIS_VISCOSITY[IDLE_TEMPERATURE]
    eta = np.asarray(idle_result["oil_viscosity"])
    physics_check(
        bool(np.allclose(eta, expected, rtol=0.01)),
        f"oil_viscosity at {IDLE_TEMPERATURE} °C should be {expected} Pa·s ±1 %, got {eta.min()}..{eta.max()}",
    )


@pytest.mark.physics
def test_wheels_follow_their_pinions_on_average(idle_result, model_description, unzipdir):
    """Over the run each loose wheel turns by the pinion's angle × z_p / z_w (the backlash
    bounds the lag to ~2 mrad, against ~1 rad turned), reverse through the 1st wheel's
    reverse pinion; tooth numbers from the shipped default transmission file."""
    default_file = {v.name: v for v in model_description.modelVariables}[TRANSMISSION_FILE].start
    pairs = read_resource_toml(unzipdir, default_file)["pairs"]
    ratios = [p["pinion_teeth"] / p["wheel_teeth"] for p in pairs]
    ratios[REVERSE] = ratios[0] * ratios[REVERSE]
    angle, _, _ = idle_kinematics(np.asarray(idle_result["time"]))
    input_turn = angle[-1] - angle[0]
    for i in range(PAIRS):
        wheel = np.asarray(idle_result[f"wheel[{i + 1}].angle"])
        turned = abs(wheel[-1] - wheel[0])
        expected = ratios[i] * abs(input_turn)
        physics_check(
            abs(turned - expected) <= 0.01 * expected,
            f"wheel[{i + 1}] turned {turned:.6f} rad, expected {expected:.6f} rad (ratio {ratios[i]:.4f})",
        )


def test_jump_correction_switch(fmu_path, model_description, idle_signal, idle_result):
    """`solver.jump_correction` (default true) reaches the solver: switched off, the plain
    trapezoidal rule takes more substeps for the same case, and both runs agree on the RMS
    wheel accelerations and minimum films of the second half to within 1 %."""
    names = [f"wheel[{i}].acceleration" for i in range(1, PAIRS + 1)]
    films = [f"mesh[{i}].min_film_thickness" for i in range(1, PAIRS + 1)]
    plain = idle_run_with(fmu_path, idle_signal, {"solver.jump_correction": False},
                          names + films + ["solver.substeps"])
    half = len(plain) // 2
    corrected_steps = np.asarray(idle_result["solver.substeps"], dtype=float)[half:].sum()
    plain_steps = np.asarray(plain["solver.substeps"], dtype=float)[half:].sum()
    assert corrected_steps < 0.9 * plain_steps, (corrected_steps, plain_steps)
    assert_second_halves_agree(idle_result, plain, names, films)


def idle_run_with(fmu_path, idle_signal, start_values, output):
    """The idle case of `idle_result` through fmpy with other start values."""
    return fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=STOP_TIME,
                             output_interval=OUTPUT_INTERVAL, input=idle_signal,
                             start_values=start_values, output=output)


def assert_second_halves_agree(a, b, accelerations, films, tolerance=0.01):
    """RMS of each acceleration and minimum of each film over the second half of two results
    within `tolerance` (relative)."""
    half = len(a) // 2
    for n in accelerations:
        rms = [np.sqrt(np.mean(np.asarray(r[n], dtype=float)[half:] ** 2)) for r in (a, b)]
        assert abs(rms[0] / rms[1] - 1) < tolerance, (n, rms)
    for n in films:
        low = [np.asarray(r[n], dtype=float)[half:].min() for r in (a, b)]
        assert abs(low[0] / low[1] - 1) < tolerance, (n, low)


def test_max_step_parameter_reaches_the_solver(fmu_path, model_description, idle_signal, idle_result):
    """`solver.max_step` (default 5e-5 s, the library's default) caps the substeps: at 1e-5 s
    every 1e-4 s interval takes at least 10 substeps (the default run: about 2), and the
    statistics of the second half stay within 1 % of the default run's (the idle case is
    within 0.6 % of a converged run at the default cap)."""
    md_start = {v.name: v.start for v in model_description.modelVariables}
    assert float(md_start["solver.max_step"]) == 5e-5
    names = [f"wheel[{i}].acceleration" for i in range(1, PAIRS + 1)]
    films = [f"mesh[{i}].min_film_thickness" for i in range(1, PAIRS + 1)]
    capped = idle_run_with(fmu_path, idle_signal, {"solver.max_step": 1e-5},
                           names + films + ["solver.substeps"])
    substeps = np.asarray(capped["solver.substeps"], dtype=float)[1:]
    per_interval = round(OUTPUT_INTERVAL / 1e-5)
    assert substeps.min() >= per_interval, (substeps.min(), per_interval)
    default_steps = np.asarray(idle_result["solver.substeps"], dtype=float)[1:]
    assert default_steps.mean() < 0.5 * substeps.mean(), (default_steps.mean(), substeps.mean())
    assert_second_halves_agree(idle_result, capped, names, films)


def test_speed_scaled_max_step_parameter_reaches_the_solver(fmu_path, model_description):
    """`solver.speed_scaled_max_step` (default true) lowers the cap above idle: at 1500 rpm
    every 1e-4 s interval after the first takes at least six substeps (the cap 1.91e-5 s of
    0.175 rad / (2π · 3 f_roll of the 6th pair), shortened to 1e-4 s / 6), and with the switch off fewer than four on
    average (the fixed 5e-5 s: two, more where a rejected trial shortens one)."""
    md_start = {v.name: v.start for v in model_description.modelVariables}
    assert md_start["solver.speed_scaled_max_step"] in ("true", True)
    times = np.arange(0.0, 0.02 + OUTPUT_INTERVAL / 2, OUTPUT_INTERVAL)
    signal = idle_inputs(times, rpm=1500.0)
    steps = {}
    for scaled in (True, False):
        result = fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=0.02,
                                   output_interval=OUTPUT_INTERVAL, input=signal,
                                   start_values={"solver.speed_scaled_max_step": scaled},
                                   output=["solver.substeps"])
        steps[scaled] = np.asarray(result["solver.substeps"], dtype=float)[2:]
    assert steps[True].min() >= 6, steps[True]
    assert steps[False].mean() < 4, steps[False]


def test_shaft_velocities_and_accelerations_are_the_integrators(fmu_path):
    """`shaft[j].velocity_*` and `.acceleration_*` (the bearings' accelerations, what an
    accelerometer on a housing sees) are the integrator's v and a: in thesis mode with the
    communication step equal to its 1 µs step, consecutive outputs obey the linear
    acceleration method's relations (thesis section 3.7, β = 1/6, γ = 1/2) exactly,
    v₁ = v₀ + h (a₀ + a₁) / 2 and x₁ = x₀ + h v₀ + h² (a₀ / 3 + a₁ / 6), in x and y of both
    shafts, and the shafts move. (Sampled coarser, the accelerations are not the difference
    quotients of the velocities: at 1 µs sampling 17 % of the power of `shaft[2].acceleration_y`
    lies at 3–10 kHz and 5 % above 10 kHz, the mesh's force jumps; README "What the outputs
    mean".)"""
    step, stop = 1e-6, 0.004
    times = np.arange(0.0, stop + step / 2, step)
    names = [f"shaft[{j}].{kind}{axis}" for j in (1, 2) for axis in ("x", "y")
             for kind in ("", "velocity_", "acceleration_")]
    result = fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=stop,
                               output_interval=step, input=idle_inputs(times),
                               start_values={"solver.method": 2, "solver.fixed_step": step},
                               output=names)
    t = np.asarray(result["time"], dtype=float)
    h = np.diff(t)
    assert np.allclose(h, step, rtol=1e-6), "one 1 µs step per communication step"
    for j in (1, 2):
        for axis in ("x", "y"):
            x = np.asarray(result[f"shaft[{j}].{axis}"], dtype=float)
            v = np.asarray(result[f"shaft[{j}].velocity_{axis}"], dtype=float)
            a = np.asarray(result[f"shaft[{j}].acceleration_{axis}"], dtype=float)
            assert np.std(a[1000:]) > 0.0 and np.std(v[1000:]) > 0.0, f"shaft[{j}].{axis}"
            dv = v[1:] - v[:-1] - h * (a[:-1] + a[1:]) / 2
            dx = x[1:] - x[:-1] - h * v[:-1] - h * h * (a[:-1] / 3 + a[1:] / 6)
            assert np.max(np.abs(dv)) <= 1e-9 * np.max(np.abs(v)), f"shaft[{j}] v_{axis}"
            assert np.max(np.abs(dx)) <= 1e-9 * np.max(np.abs(x)), f"shaft[{j}] {axis}"


def test_default_experiment_runs_without_an_input_signal(fmu_path, model_description):
    """`fmpy.simulate_fmu(fmu)` with nothing but the FMU: the master holds every input at its
    start value (angle 0 rad while the speed is 810 rpm), so the FMU integrates the angle and
    says so once; the DefaultExperiment (0 … 1 s) reaches its stop time with every pair's drive
    and coast films positive. Followed as given, the held angle closed a film on the second step."""
    experiment = model_description.defaultExperiment
    messages = []

    def logger(_component, _instance, status, _category, message):
        messages.append((status, message.decode("utf-8", "replace")))

    films = [f"mesh[{i}].{kind}" for i in range(1, 8)
             for kind in ("film_thickness", "coast_film_thickness")]
    result = fmpy.simulate_fmu(str(fmu_path), output=films, logger=logger)
    assert result["time"][-1] == pytest.approx(float(experiment.stopTime), abs=1e-9)
    assert len(result) > 100  # fmpy's own output interval (stop time / 500 here, rounded)
    for name in films:
        film = np.asarray(result[name], dtype=float)
        assert np.all(np.isfinite(film)) and film.min() > 0.0, name
    held = [m for _, m in messages if "taken as not connected" in m]
    assert len(held) == 1, messages[:5]


@pytest.mark.cli
@pytest.mark.physics
def test_films_ripple_at_harmonics_of_the_rolling_frequency(fmu_path, cli_path):
    """The film of each of the 4th, 5th and 6th pairs ripples at a harmonic of that pair's
    rolling frequency f_roll = f_mesh / ε_α (thesis section 6.2), not of its mesh frequency:
    eq. 3.6 restarts the contact pattern every pinion mesh angle φ_mp = ε_α · 2π / z_p, not
    every base pitch (`PairGeometry::contacts`). This ripple (3 f_roll ≈ 733, 779 and 789 Hz
    at 810 rpm) is what the substep cap has to resolve (README, *Solver*, "Above idle"), and
    for these pairs of the reference transaxle the harmonic is the one at which the pair's
    mesh forcing is strongest (not so on every gearbox: README "Which harmonic, and why").

    f_roll comes from the geometry alone (`idle-rattle inspect --json`: z_p, ε_α); the peak
    from the simulated film (0.3 s after 0.2 s, 2e-5 s samples, `solver.max_step` 1e-5 s so
    that the trapezoidal period error, (ωh)²/12 ≈ 0.02 %, stays far below a frequency bin)."""
    rpm = 810.0
    inspect = subprocess.run(
        [str(cli_path), "inspect", "reference", "--speed-rpm", str(rpm), "--json"],
        capture_output=True, text=True, timeout=120,
    )
    assert inspect.returncode == 0, inspect.stderr[-4000:]
    pairs = json.loads(inspect.stdout)["pairs"]
    interval, settle, window = 2e-5, 0.2, 0.3
    times = communication_times(settle + window, interval)
    films = {i: f"mesh[{i}].film_thickness" for i in (4, 5, 6)}
    result = fmpy.simulate_fmu(str(fmu_path), start_time=0.0, stop_time=settle + window,
                               output_interval=interval, input=idle_inputs(times, rpm=rpm),
                               start_values={"solver.max_step": 1e-5},
                               output=list(films.values()))
    t = np.asarray(result["time"], dtype=float)
    keep = t >= settle - 1e-12
    for i, name in films.items():
        geometry = pairs[i - 1]
        f_mesh = geometry["pinion_teeth"] * rpm / 60.0
        f_roll = f_mesh / geometry["transverse_contact_ratio"]
        assert abs(f_roll / geometry["rolling_frequency_hz"] - 1) < 1e-9, (i, f_roll)
        film = np.asarray(result[name], dtype=float)[keep]
        spectrum = np.abs(np.fft.rfft((film - film.mean()) * np.hanning(len(film))))
        frequency = np.fft.rfftfreq(len(film), interval)
        above = frequency > 100.0
        peak = frequency[above][np.argmax(spectrum[above])]
        bin_width = frequency[1]
        k_roll = max(1, round(peak / f_roll))
        k_mesh = max(1, round(peak / f_mesh))
        assert abs(peak - k_roll * f_roll) <= 1.5 * bin_width, (
            f"pair {i}: film peak {peak:.1f} Hz is not a harmonic of f_roll = {f_roll:.2f} Hz "
            f"(nearest {k_roll} f_roll = {k_roll * f_roll:.1f} Hz; bin {bin_width:.2f} Hz)"
        )
        assert abs(peak - k_mesh * f_mesh) > 5 * bin_width, (
            f"pair {i}: film peak {peak:.1f} Hz is also near {k_mesh} f_mesh = {k_mesh * f_mesh:.1f} Hz"
        )
        # Here the harmonic is the one at which the mesh forcing Σ r_eq u is strongest, computed from
        # the geometry alone (`forcing_harmonics` of inspect; README "Which harmonic, and why").
        strongest = 1 + int(np.argmax(geometry["forcing_harmonics"]))
        assert k_roll == strongest, (
            f"pair {i}: film peak at {k_roll} f_roll, forcing strongest at {strongest} f_roll "
            f"({geometry['forcing_harmonics']})"
        )
