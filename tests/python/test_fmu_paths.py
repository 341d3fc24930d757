"""The FMU extracted into directories whose paths need percent-encoding in the resource URI
(spaces, '%', braces, '#', non-ASCII) loads its resources and simulates like the plain one."""

import re
import tomllib
from pathlib import Path

import fmpy
import numpy as np
import pytest

from conftest import (
    TRANSMISSION_FILE,
    Slave,
    communication_times,
    fmu_resource_files,
    full_run,
    idle_inputs,
    output_names,
)

STOP_TIME = 0.002
INTERVAL = 1e-4
AWKWARD_DIRS = ["dir with space %20 %", "braces {x} #hash ü"]
REFERENCE = "reference-transaxle.toml"
# A transmission file the FMU can only find in its resources/ (no compiled-in fallback).
MODIFIED_FILE = "gear box%.toml"
BACKLASH_FACTOR = 1.2


@pytest.fixture(scope="module")
def signal():
    return idle_inputs(communication_times(STOP_TIME, INTERVAL))


@pytest.fixture(scope="module")
def shipped_transmissions(fmu_path):
    files = fmu_resource_files(fmu_path, ".toml")
    assert files, "the FMU ships no transmission definition (*.toml) in resources/"
    return files


@pytest.mark.parametrize("dir_name", AWKWARD_DIRS)
def test_simulate_from_awkward_directory(
    fmu_path, model_description, unzipdir, signal, tmp_path, dir_name
):
    awkward = tmp_path / dir_name / "IdleRattle"
    fmpy.extract(str(fmu_path), str(awkward))
    names = output_names(model_description)
    # fmpy.simulate_fmu on the extracted directory (it passes the resources as a file:// URI).
    result = fmpy.simulate_fmu(
        str(awkward), stop_time=STOP_TIME, output_interval=INTERVAL, input=signal, output=names
    )
    awkward_rows = np.column_stack([np.asarray(result[n], dtype=float) for n in names])
    np.testing.assert_array_equal(awkward_rows, full_run(model_description, unzipdir, signal))


def modified_reference_text(reference_text: str) -> str:
    """The shipped reference TOML with the 3rd pair's `backlash_um` × BACKLASH_FACTOR, the
    rest of the text untouched (checked by parsing both)."""
    blocks = reference_text.split("[[pairs]]")
    assert len(blocks) == 8, "expected 7 [[pairs]] tables in the reference TOML"
    third, count = re.subn(
        r"^backlash_um = ([0-9.eE+-]+)$",
        lambda m: f"backlash_um = {float(m.group(1)) * BACKLASH_FACTOR!r}",
        blocks[3],
        flags=re.M,
    )
    assert count == 1, "the 3rd [[pairs]] table has no single `backlash_um = ...` line"
    blocks[3] = third
    text = "[[pairs]]".join(blocks)
    original, modified = tomllib.loads(reference_text), tomllib.loads(text)
    assert modified["pairs"][2]["name"] == "3rd"
    assert modified["pairs"][2]["backlash_um"] == pytest.approx(
        original["pairs"][2]["backlash_um"] * BACKLASH_FACTOR, rel=1e-12
    )
    modified["pairs"][2]["backlash_um"] = original["pairs"][2]["backlash_um"]
    assert modified == original, "only the 3rd pair's backlash may change"
    return text


@pytest.mark.parametrize("dir_name", AWKWARD_DIRS)
def test_resources_found_through_awkward_uri(
    fmu_path, model_description, unzipdir, signal, shipped_transmissions, tmp_path, dir_name
):
    """A file that exists only in the extracted resources/ (not compiled into the library)
    must be found through the percent-encoded resource URI of an awkward directory.

    The shipped reference-transaxle.toml cannot show this: when that name is not found under
    resources/, the FMU falls back to the copy compiled in, so a wrongly decoded URI would
    give identical results. A modified copy (3rd pair's backlash × 1.2) under an awkward name
    has no fallback: a wrong decoding makes initialisation fail (an exception here, so the
    test fails). It must (a) change the run against the default (reference) one and (b)
    equal the same file loaded from a plain extraction directory."""
    assert REFERENCE in shipped_transmissions, f"{REFERENCE} not in {shipped_transmissions}"
    awkward = tmp_path / dir_name / "IdleRattle"
    fmpy.extract(str(fmu_path), str(awkward))
    plain = Path(fmpy.extract(str(fmu_path), str(tmp_path / "plain" / "IdleRattle")))
    text = modified_reference_text(
        (awkward / "resources" / REFERENCE).read_text(encoding="utf-8")
    )
    for directory in (awkward, plain):
        (directory / "resources" / MODIFIED_FILE).write_text(text, encoding="utf-8")
    start = {TRANSMISSION_FILE: MODIFIED_FILE}
    from_awkward = full_run(model_description, awkward, signal, start, instance_name="awkward")
    from_plain = full_run(model_description, plain, signal, start, instance_name="plain")
    default = full_run(model_description, unzipdir, signal, instance_name="default")
    names = output_names(model_description)
    # (a) the modified file was really used: the 3rd pair's mesh responds to its backlash
    changed = {names[c] for c in np.nonzero(np.any(from_awkward != default, axis=0))[0]}
    assert "mesh[3].film_thickness" in changed, (
        f"{MODIFIED_FILE} (3rd backlash × {BACKLASH_FACTOR}) from {awkward} gave the default "
        f"run's 3rd-pair film: was the file read? changed columns: {sorted(changed)[:10]}"
    )
    # (b) and it is the same file as from the plain directory
    np.testing.assert_array_equal(from_awkward, from_plain, err_msg=MODIFIED_FILE)


def declared_start(variable):
    """A variable's start value from the model description, as the Python type to set."""
    text = variable.start
    if variable.type == "Real":
        return float(text)
    if variable.type in ("Integer", "Enumeration"):
        return int(text)
    if variable.type == "Boolean":
        assert text in ("true", "false", "1", "0"), f"{variable.name}: start {text!r}"
        return text in ("true", "1")
    return text


def test_writing_every_declared_start_value_changes_nothing(
    fmu_path, model_description, signal, tmp_path
):
    """A master that writes every parameter's declared start value (read from the shipped
    modelDescription.xml) before initialisation, as many masters do, gets exactly the run of
    one that writes none, with a transmission file other than the reference (the 3rd pair's
    backlash × BACKLASH_FACTOR): an initial="exact" start value is the value the model has.
    While the clearance overrides declared the reference transaxle's values as their start,
    writing them replaced the file's."""
    unzipdir = Path(fmpy.extract(str(fmu_path), str(tmp_path / "IdleRattle")))
    text = modified_reference_text((unzipdir / "resources" / REFERENCE).read_text(encoding="utf-8"))
    (unzipdir / "resources" / MODIFIED_FILE).write_text(text, encoding="utf-8")
    parameters = [v for v in model_description.modelVariables if v.causality == "parameter"]
    assert len(parameters) == 1 + 2 * 7 + 11 + 2 + 3 * 4  # ... the built-in excitation
    starts = {v.name: declared_start(v) for v in parameters}
    starts[TRANSMISSION_FILE] = MODIFIED_FILE  # the one value this master's user chose
    only_file = full_run(
        model_description, unzipdir, signal, {TRANSMISSION_FILE: MODIFIED_FILE}, "file only"
    )
    slave = Slave(model_description, unzipdir, "every start value")
    try:
        slave.initialize(signal, starts)
        every = np.vstack([slave.outputs(), slave.run(signal, 0, len(signal) - 1)])
        np.testing.assert_array_equal(
            every, only_file, err_msg="writing the declared start values changed the run"
        )
        # The file's 3rd-pair backlash is the one used, the override reads back its start, 0.
        backlash_um = tomllib.loads(text)["pairs"][2]["backlash_um"]
        effective, override = slave.fmu.getReal(
            [slave.vr("mesh[3].effective_backlash"), slave.vr("mesh[3].backlash")]
        )
        assert effective == pytest.approx(backlash_um * 1e-6, rel=1e-12)
        assert override == 0.0
    finally:
        slave.free()
