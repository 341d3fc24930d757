"""Several instances of the FMU in one process (same shared library) are independent: stepped
interleaved, or in two threads, at different oil temperatures, each matches its own run."""

import threading

import numpy as np
import pytest

from conftest import (
    INPUT_TEMPERATURE,
    THESIS_VISCOSITY,
    Slave,
    communication_times,
    full_run,
    idle_inputs,
    output_names,
    physics_check,
)

STOP_TIME = 0.01
INTERVAL = 1e-4
COLD, HOT = 20.0, 80.0


@pytest.fixture(scope="module")
def signals():
    times = communication_times(STOP_TIME, INTERVAL)
    return {COLD: idle_inputs(times, temperature=COLD), HOT: idle_inputs(times, temperature=HOT)}


@pytest.fixture(scope="module")
def separate_runs(model_description, unzipdir, signals):
    return {
        t: full_run(model_description, unzipdir, s, instance_name=f"alone-{t:g}")
        for t, s in signals.items()
    }


def test_two_instances_stepped_interleaved(model_description, unzipdir, signals, separate_runs):
    slaves = {t: Slave(model_description, unzipdir, f"interleaved-{t:g}") for t in signals}
    try:
        for t, slave in slaves.items():
            slave.initialize(signals[t])
        rows = {t: [slave.outputs()] for t, slave in slaves.items()}
        for k in range(len(signals[COLD]) - 1):
            for t, slave in slaves.items():
                slave.step(signals[t], k)
                rows[t].append(slave.outputs())
    finally:
        for slave in slaves.values():
            slave.free()
    for t in signals:
        np.testing.assert_array_equal(
            np.array(rows[t]), separate_runs[t], err_msg=f"instance at {t} °C"
        )


@pytest.mark.physics
def test_temperature_reaches_the_physics(model_description, separate_runs):
    """The interleaving test proves independence only when the two temperatures give
    different runs; the viscosities are the thesis's (sections 3.8, 6.3)."""
    eta = output_names(model_description).index("oil_viscosity")
    for t, rows in separate_runs.items():
        physics_check(
            bool(np.allclose(rows[:, eta], THESIS_VISCOSITY[t], rtol=0.01)),
            f"oil_viscosity at {t} °C should be {THESIS_VISCOSITY[t]} Pa·s ±1 %, got {rows[-1, eta]}",
        )
    physics_check(
        not np.array_equal(separate_runs[COLD], separate_runs[HOT]),
        f"runs at {COLD} and {HOT} °C (`{INPUT_TEMPERATURE}`) do not differ",
    )


def test_two_instances_in_two_threads(model_description, unzipdir, signals, separate_runs):
    # Loaded and instantiated here: fmpy's loader changes the working directory for a moment,
    # which is process-wide. The threads then only initialise and step (ctypes releases the
    # GIL during each FMI call, so the two instances really run concurrently).
    slaves = {t: Slave(model_description, unzipdir, f"thread-{t:g}") for t in signals}
    results, errors = {}, []

    def work(t):
        try:
            slave, signal = slaves[t], signals[t]
            slave.initialize(signal)
            results[t] = np.vstack([slave.outputs(), slave.run(signal, 0, len(signal) - 1)])
        except Exception as exc:  # reported below
            errors.append(f"{t} °C: {exc!r}")

    threads = [threading.Thread(target=work, args=(t,)) for t in signals]
    try:
        for thread in threads:
            thread.start()
        for thread in threads:
            thread.join(timeout=60)
        assert not any(thread.is_alive() for thread in threads), "a thread did not finish in 60 s"
    finally:
        if not any(thread.is_alive() for thread in threads):
            for slave in slaves.values():
                slave.free()
    assert not errors, errors
    for t in signals:
        np.testing.assert_array_equal(results[t], separate_runs[t], err_msg=f"thread at {t} °C")
