"""Robustness of the packaged FMU driven from fmpy (issue 6): malformed transmission files
fail initialisation with the file, the line and the rule in the log; an input angle that
jumps against the integral of the speed makes fmi2DoStep return fmi2Warning with the jump
and the pair in the log; a numerical dead end is fmi2Discard and the saved FMU state rolls
back to a usable instance; the rig case of the thesis (section 6.4) at a large amplitude
flags the lubrication regime.

Run as a script, this file is also the fmpy half of the two-importer comparison of
tests/robustness_importers.rs (the Rust `fmi` crate drives the same FMU on the same inputs
and compares every output bit for bit):

    python tests/python/test_robustness.py --drive FMU IN.csv OUT.csv
"""

from __future__ import annotations

import argparse
import csv
import math
import sys
import tempfile
from pathlib import Path

import numpy as np

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

sys.path.insert(0, str(Path(__file__).resolve().parent))

from conftest import (  # noqa: E402  (the path above makes conftest importable as a script)
    FMI2_DISCARD,
    FMI2_ERROR,
    FMI2_OK,
    FMI2_WARNING,
    INPUT_ANGLE,
    INPUT_SPEED,
    LOG,
    ROOT,
    TRANSMISSION_FILE,
    Slave,
    communication_times,
    idle_inputs,
    output_names,
)

REFERENCE_TOML = (ROOT / "resources" / "reference-transaxle.toml").read_text()
IDLE_SPEED = 810.0 * math.pi / 30.0


def edited_reference(old: str, new: str | None) -> tuple[str, int]:
    """The reference file with the first line equal to `old` replaced by `new` (None:
    removed), and the 1-based number of that line."""
    lines = REFERENCE_TOML.splitlines()
    index = next(i for i, line in enumerate(lines) if line.strip() == old)
    if new is None:
        del lines[index]
    else:
        lines[index] = new
    return "\n".join(lines) + "\n", index + 1


def first_pair_header_line() -> int:
    return next(i for i, line in enumerate(REFERENCE_TOML.splitlines()) if line.strip() == "[[pairs]]") + 1


MALFORMED = {
    # name: (old line, new line or None, the rule's words in the log, line of the report)
    "syntax": ("pinion_teeth = 13", "pinion_teeth == 13", ["TOML"], None),
    "unknown key": ("wheel_teeth = 48", "wheel_tooth = 48", ["unknown field `wheel_tooth`"], None),
    "missing field": ("backlash_um = 150.0", None, ["missing field `backlash_um`"], "header"),
    # 60.1 mm < the 1st pair's base radii r_bp + r_bw = 16.0984 + 59.4402 mm: impossible.
    "impossible geometry": (
        "centre_distance_mm = 80.1",
        "centre_distance_mm = 60.1",
        ["centre_distance_mm", "60.1", "sum of the base radii"],
        None,
    ),
}


def test_malformed_transmission_files_fail_with_file_line_and_rule(model_description, unzipdir, tmp_path):
    signal = idle_inputs(communication_times(0.001, 1e-4))
    for case, (old, new, rule_words, where) in MALFORMED.items():
        text, line = edited_reference(old, new)
        if where == "header":
            line = first_pair_header_line()
        path = tmp_path / f"{case}.toml"
        path.write_text(text)
        slave = Slave(model_description, unzipdir, f"malformed-{case}")
        try:
            try:
                slave.initialize(signal, {TRANSMISSION_FILE: str(path)})
                raise AssertionError(f"{case}: initialisation succeeded with a malformed file")
            except FMICallException as exc:
                assert exc.status == FMI2_ERROR, f"{case}: status {exc.status}"
            errors = [m.message for m in slave.messages() if m.status == FMI2_ERROR and m.category == "logStatusError"]
            text = "\n".join(errors)
            for needle in [str(path), f"line {line}", *rule_words]:
                assert needle in text, f"{case}: {needle!r} not in the error log:\n{text}"
            # Reset and a good file: usable again.
            slave.fmu.reset()
            slave.initialize(signal)
            assert np.isfinite(slave.run(signal, 0, 3)).all()
        finally:
            slave.free()


def test_input_angle_jump_returns_warning_naming_jump_and_pair(model_description, unzipdir):
    """0.2 mrad behind the speed's integral: fmi2Warning, and the log gives the jump in rad
    and in µm at the pitch line of the largest input pinion, the 6th's (operating pitch
    radius 74.6 mm · 38/67 = 42.3104 mm → 8.462 µm)."""
    slave = Slave(model_description, unzipdir, "jump")
    try:
        h = 1e-4
        angle, speed = slave.vr(INPUT_ANGLE), slave.vr(INPUT_SPEED)
        slave.fmu.setupExperiment(startTime=0.0)
        slave.fmu.enterInitializationMode()
        slave.fmu.setReal([angle, speed], [0.0, IDLE_SPEED])
        slave.fmu.exitInitializationMode()
        slave.fmu.setReal([angle], [0.0])
        assert slave.fmu.fmi2DoStep(slave.fmu.component, 0.0, h, 1) == FMI2_OK
        slave.fmu.setReal([angle], [IDLE_SPEED * h - 2e-4])
        status = slave.fmu.fmi2DoStep(slave.fmu.component, h, h, 1)
        assert status == FMI2_WARNING, f"status {status}: {slave.messages()}"
        warnings = [m.message for m in slave.messages() if m.status == FMI2_WARNING and m.category == "logStatusWarning"]
        assert len(warnings) == 1, warnings
        for needle in ("input_shaft.angle", "-2.000e-4 rad", "8.462 um", "mesh[6] (6th)"):
            assert needle in warnings[0], f"{needle!r} not in {warnings[0]}"
    finally:
        slave.free()


def test_discard_then_roll_back_and_go_on(model_description, unzipdir):
    """A 50 mrad jump of the input angle (about 2 mm at the pitch circles) closes the films:
    fmi2Discard with the mesh and the cause in the log; setting the state saved before the
    step and going on with consistent inputs works, and gives what an undisturbed run gives."""
    slave = Slave(model_description, unzipdir, "rollback")
    reference = Slave(model_description, unzipdir, "rollback-reference")
    try:
        h = 1e-4
        for s in (slave, reference):
            s.fmu.setupExperiment(startTime=0.0)
            s.fmu.enterInitializationMode()
            s.fmu.setReal([s.vr(INPUT_ANGLE), s.vr(INPUT_SPEED)], [0.0, IDLE_SPEED])
            s.fmu.exitInitializationMode()
        angle = slave.vr(INPUT_ANGLE)
        saved = None
        for k in range(6):
            t = k * h
            if k == 3:
                saved = slave.fmu.getFMUstate()
                slave.fmu.setReal([angle], [IDLE_SPEED * t + 0.05])
                try:
                    slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
                    raise AssertionError("the 50 mrad jump was not discarded")
                except FMICallException as exc:
                    assert exc.status == FMI2_DISCARD, f"status {exc.status}"
                discards = [m.message for m in slave.messages() if m.status == FMI2_DISCARD]
                assert discards and "film closed to zero" in discards[0] and "mesh[" in discards[0], discards
                assert slave.fmu.getBooleanStatus(3), "fmi2Terminated after the Discard"
                slave.fmu.setFMUstate(saved)
            for s in (slave, reference):
                s.fmu.setReal([s.vr(INPUT_ANGLE)], [IDLE_SPEED * t])
                s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        np.testing.assert_array_equal(slave.outputs(), reference.outputs())
        slave.fmu.freeFMUstate(saved)
    finally:
        slave.free()
        reference.free()


def test_rig_case_flags_the_regime_below_1um(fmu_path, model_description):
    """Thesis section 6.4: 616.4 rpm mean speed, 10 Hz sinusoid, 28.51 °C. At an acceleration
    amplitude of 2000 rad/s² films fall below 1 µm: `mesh[i].regime_warning` must be true
    exactly where the minimum film of the interval is below 1 µm, and true somewhere."""
    stop, dt = 0.3, 1e-3
    times = communication_times(stop, dt)
    mean = 616.4 * math.pi / 30.0
    w = 2.0 * math.pi * 10.0
    amplitude = 2000.0
    signal = np.zeros(len(times), dtype=[("time", "f8"), (INPUT_ANGLE, "f8"), (INPUT_SPEED, "f8"),
                                         ("input_shaft.acceleration", "f8"), ("input_shaft.jerk", "f8"),
                                         ("oil_temperature", "f8")])
    signal["time"] = times
    signal[INPUT_ANGLE] = mean * times + amplitude / w**2 * (1.0 - np.cos(w * times))
    signal[INPUT_SPEED] = mean + amplitude / w * np.sin(w * times)
    signal["input_shaft.acceleration"] = amplitude * np.cos(w * times)
    signal["input_shaft.jerk"] = -amplitude * w * np.sin(w * times)
    signal["oil_temperature"] = 28.51
    names = []
    for i in range(1, 8):
        names += [f"mesh[{i}].min_film_thickness", f"mesh[{i}].min_coast_film_thickness", f"mesh[{i}].regime_warning"]
    result = fmpy.simulate_fmu(str(fmu_path), stop_time=stop, output_interval=dt, input=signal, output=names)
    flagged = 0
    for i in range(1, 8):
        thinnest = np.minimum(result[f"mesh[{i}].min_film_thickness"], result[f"mesh[{i}].min_coast_film_thickness"])
        flag = np.asarray(result[f"mesh[{i}].regime_warning"], dtype=bool)
        # Row 0 is the initial state; rows 1.. are the intervals.
        np.testing.assert_array_equal(flag[1:], thinnest[1:] < 1e-6, err_msg=f"mesh[{i}]")
        flagged += int(flag[1:].any() and (thinnest[1:] < 1e-6).any())
    assert flagged > 0, "no film fell below 1 um in the rig case at 2000 rad/s²"


# --- the fmpy half of tests/robustness_importers.rs ----------------------------------------
def drive(fmu: Path, in_csv: Path, out_csv: Path) -> None:
    """Drive the FMU with fmpy's FMU2Slave: setupExperiment at the first time, inputs of row 0,
    initialise; then for each row k: its inputs, doStep(t_k, t_{k+1} − t_k), every output.
    Values are written with repr (shortest round trip), so nothing is lost."""
    with open(in_csv, newline="") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], [[float(x) for x in r] for r in rows[1:] if r]
    md = fmpy.read_model_description(str(fmu))
    with tempfile.TemporaryDirectory(prefix="idlerattle-drive-") as unzipdir:
        _drive_extracted(md, fmpy.extract(str(fmu), unzipdir), data, header, out_csv)


def _drive_extracted(md, unzipdir: str, data: list, header: list, out_csv: Path) -> None:
    """`drive` on the FMU extracted into `unzipdir` (which `drive` removes afterwards)."""
    variables = {v.name: v for v in md.modelVariables}
    inputs = [variables[n].valueReference for n in header[1:]]
    outputs = output_names(md)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipdir,
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate()
    slave.setupExperiment(startTime=data[0][0])
    slave.enterInitializationMode()
    slave.setReal(inputs, data[0][1:])
    slave.exitInitializationMode()

    def read() -> list[float]:
        values = []
        for name in outputs:
            v = variables[name]
            if v.type == "Real":
                values.append(slave.getReal([v.valueReference])[0])
            elif v.type == "Integer":
                values.append(float(slave.getInteger([v.valueReference])[0]))
            else:
                values.append(float(slave.getBoolean([v.valueReference])[0]))
        return values

    with open(out_csv, "w", newline="") as f:
        f.write(",".join(["time", *outputs]) + "\n")
        f.write(",".join(repr(x) for x in [data[0][0], *read()]) + "\n")
        for k in range(len(data) - 1):
            t0, t1 = data[k][0], data[k + 1][0]
            slave.setReal(inputs, data[k][1:])
            slave.doStep(currentCommunicationPoint=t0, communicationStepSize=t1 - t0)
            f.write(",".join(repr(x) for x in [t1, *read()]) + "\n")
    slave.terminate()
    slave.freeInstance()


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--drive", nargs=3, metavar=("FMU", "IN_CSV", "OUT_CSV"), required=True)
    args = parser.parse_args()
    drive(*(Path(p) for p in args.drive))
    LOG.clear()
