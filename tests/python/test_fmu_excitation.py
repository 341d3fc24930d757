"""The FMU's built-in idle excitation (`excitation.enabled`) against the same excitation written
here, independently, as inputs.

With `excitation.enabled = true` the FMU drives its input shaft itself: mean speed Ω plus engine
orders, α(t) = Σ A_k cos(n_k Ω t + θ_k), with speed, angle and jerk integrated analytically
(angle 0 at t = 0). The same formula evaluated here in NumPy and given to the FMU as its inputs
(angle, speed, acceleration and jerk at every communication point) must give the same run: to
1e-8 of each output's range (the two evaluate sin and cos in different libraries, so the last
bits could differ; measured here: 0, bit for bit). Control: the 2nd order's amplitude 0.1 % larger moves the outputs by far more.
The bit-for-bit comparison with the library's own excitation is tests/excitation.rs's.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import conftest as c

STEP = 1e-4
DURATION = 0.05
TOLERANCE = 1e-8
# The defaults the README's *Calibration* documents: (order, amplitude [rad/s²]), phases 0.
DEFAULT_ORDERS = ((1.0, 25.0), (2.0, 420.0), (4.0, 60.0), (6.0, 20.0))
JERK = "input_shaft.jerk"


def kinematics(t: np.ndarray, rpm: float, orders) -> dict[str, np.ndarray]:
    omega = rpm * math.pi / 30.0
    angle, speed = omega * t, np.full_like(t, omega)
    acceleration, jerk = np.zeros_like(t), np.zeros_like(t)
    for n, amplitude, phase in orders:
        w = n * omega
        arg = w * t + phase
        acceleration += amplitude * np.cos(arg)
        speed += amplitude / w * np.sin(arg)
        angle += amplitude / w**2 * (math.cos(phase) - np.cos(arg))
        jerk -= amplitude * w * np.sin(arg)
    return {c.INPUT_ANGLE: angle, c.INPUT_SPEED: speed, c.INPUT_ACCELERATION: acceleration,
            JERK: jerk}


def run(model_description, unzipdir, times, inputs: dict[str, np.ndarray], oil: float,
        start_values: dict | None = None) -> np.ndarray:
    """Every Real output after each step; inputs (names → arrays over `times`) set before each
    step, as conftest.Slave does, the jerk included."""
    slave = c.Slave(model_description, unzipdir, "excitation")
    real = [v for v in model_description.modelVariables
            if v.causality == "output" and v.type == "Real"]
    refs = [v.valueReference for v in real]
    names = list(inputs) + [c.INPUT_TEMPERATURE]
    input_refs = [slave.vr(n) for n in names]
    try:
        slave.fmu.setupExperiment(startTime=0.0)
        slave.set_values(start_values or {})
        slave.fmu.enterInitializationMode()
        slave.fmu.setReal(input_refs, [float(inputs[n][0]) for n in inputs] + [oil])
        slave.fmu.exitInitializationMode()
        rows = []
        for k in range(len(times) - 1):
            slave.fmu.setReal(input_refs, [float(inputs[n][k]) for n in inputs] + [oil])
            slave.fmu.doStep(currentCommunicationPoint=float(times[k]),
                             communicationStepSize=float(times[k + 1] - times[k]))
            rows.append(slave.fmu.getReal(refs))
        return np.array(rows)
    finally:
        slave.free()


def relative_difference(actual: np.ndarray, expected: np.ndarray) -> float:
    scale = np.abs(expected).max(axis=0)
    scale[scale == 0.0] = 1.0
    return float((np.abs(actual - expected) / scale).max())


@pytest.fixture(scope="module")
def times() -> np.ndarray:
    return c.communication_times(DURATION, STEP)


CASES = {
    "defaults, 810 rpm, 39.4 °C": (810.0, 39.4, [(n, a, 0.0) for n, a in DEFAULT_ORDERS], {}),
    "900 rpm, 2nd order 300 rad/s² at 0.4 rad, 4th off, 45 °C": (
        900.0, 45.0,
        [(1.0, 25.0, 0.0), (2.0, 300.0, 0.4), (4.0, 0.0, 0.0), (6.0, 20.0, 0.0)],
        {"excitation.mean_speed": 900.0 * math.pi / 30.0,
         "excitation.order[2].amplitude": 300.0, "excitation.order[2].phase": 0.4,
         "excitation.order[3].amplitude": 0.0},
    ),
}


@pytest.mark.parametrize("case", list(CASES))
def test_the_builtin_excitation_is_the_formula_given_as_inputs(model_description, unzipdir,
                                                               times, case):
    rpm, oil, orders, parameters = CASES[case]
    idle = {n: np.zeros_like(times) for n in (c.INPUT_ANGLE, c.INPUT_SPEED,
                                              c.INPUT_ACCELERATION, JERK)}
    builtin = run(model_description, unzipdir, times, idle, oil,
                  {"excitation.enabled": True, **parameters})
    given = run(model_description, unzipdir, times, kinematics(times, rpm, orders), oil)
    films = [i for i, v in enumerate(v for v in model_description.modelVariables
                                     if v.causality == "output" and v.type == "Real")
             if v.name.endswith("film_thickness")]
    c.physics_check(given[:, films].min() > 0.0, "films positive")
    difference = relative_difference(builtin, given)
    print(f"{case}: built-in against given inputs: {difference:.3g} of an output's range")
    assert difference <= TOLERANCE, difference
    # Control: a 0.1 % larger 2nd order is far outside the tolerance.
    louder = [(n, a * (1.001 if n == 2.0 else 1.0), p) for n, a, p in orders]
    moved = relative_difference(
        run(model_description, unzipdir, times, kinematics(times, rpm, louder), oil), given)
    print(f"{case}: 2nd order 0.1 % louder: {moved:.3g}")
    assert moved > 1000 * TOLERANCE, moved
