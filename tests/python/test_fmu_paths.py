"""The FMU extracted into directories whose paths need percent-encoding in the resource URI
(spaces, '%', braces, '#', non-ASCII) loads its resources and simulates like the plain one."""

import fmpy
import numpy as np
import pytest

from conftest import (
    TRANSMISSION_FILE,
    communication_times,
    fmu_resource_files,
    full_run,
    idle_inputs,
    output_names,
)

STOP_TIME = 0.002
INTERVAL = 1e-4
AWKWARD_DIRS = ["dir with space %20 %", "braces {x} #hash ü"]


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


@pytest.mark.parametrize("dir_name", AWKWARD_DIRS)
def test_resources_found_through_awkward_uri(
    fmu_path, model_description, unzipdir, signal, shipped_transmissions, tmp_path, dir_name
):
    """Naming a shipped file explicitly forces the FMU to resolve its resource location (the
    default might be compiled in)."""
    awkward = tmp_path / dir_name / "IdleRattle"
    fmpy.extract(str(fmu_path), str(awkward))
    for file_name in shipped_transmissions:
        start = {TRANSMISSION_FILE: file_name}
        from_awkward = full_run(model_description, awkward, signal, start, instance_name="awkward")
        from_plain = full_run(model_description, unzipdir, signal, start, instance_name="plain")
        np.testing.assert_array_equal(from_awkward, from_plain, err_msg=file_name)
