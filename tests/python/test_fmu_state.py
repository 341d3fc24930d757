"""FMU state and reset through fmpy's FMU2Slave: roll-back in one process, a serialised state
restored in a fresh process, rejection of damaged states, and fmi2Reset."""

import json

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import (
    FMI2_ERROR,
    INPUT_NAMES,
    Slave,
    communication_times,
    full_run,
    idle_inputs,
    physics_check,
    run_python,
)

STOP_TIME = 0.01
INTERVAL = 1e-4
SNAPSHOT_STEP = 50  # the state is taken at t = 5 ms
SOLVER_TOLERANCE = "solver.tolerance"


@pytest.fixture(scope="module")
def signal():
    return idle_inputs(communication_times(STOP_TIME, INTERVAL))


@pytest.fixture(scope="module")
def default_run(model_description, unzipdir, signal):
    return full_run(model_description, unzipdir, signal, instance_name="default-run")


def test_rollback_get_step_set_step_is_identical(model_description, unzipdir, signal, default_run):
    last = len(signal) - 1
    slave = Slave(model_description, unzipdir, "rollback")
    try:
        slave.initialize(signal)
        slave.run(signal, 0, SNAPSHOT_STEP)
        state = slave.fmu.getFMUstate()
        at_snapshot = slave.outputs()
        first = slave.run(signal, SNAPSHOT_STEP, last)
        for attempt in (1, 2):  # a state can be restored more than once
            slave.fmu.setFMUstate(state)
            np.testing.assert_array_equal(
                slave.outputs(), at_snapshot, err_msg=f"outputs after set #{attempt}"
            )
            again = slave.run(signal, SNAPSHOT_STEP, last)
            np.testing.assert_array_equal(again, first, err_msg=f"steps after set #{attempt}")
        slave.fmu.freeFMUstate(state)
    finally:
        slave.free()
    np.testing.assert_array_equal(first, default_run[SNAPSHOT_STEP + 1 :])


RESTORE_SCRIPT = r"""
import json, sys
import numpy as np
import fmpy
import conftest as h

cfg = json.load(open(sys.argv[1]))
md = fmpy.read_model_description(cfg["unzipdir"])
table = np.load(cfg["signal"])
signal = np.zeros(len(table), dtype=[("time", "f8")] + [(n, "f8") for n in cfg["inputs"]])
for c, name in enumerate(["time"] + cfg["inputs"]):
    signal[name] = table[:, c]
with open(cfg["state"], "rb") as f:
    blob = f.read()
slave = h.Slave(md, cfg["unzipdir"], "restored")
slave.initialize(signal)
state = slave.fmu.deSerializeFMUstate(blob)
slave.fmu.setFMUstate(state)
slave.fmu.freeFMUstate(state)
rows = [slave.outputs()] + list(slave.run(signal, cfg["first"], len(signal) - 1))
slave.free()
np.save(cfg["result"], np.array(rows))
"""


def test_serialized_state_restored_in_fresh_process(model_description, unzipdir, signal, tmp_path):
    last = len(signal) - 1
    slave = Slave(model_description, unzipdir, "serialize")
    try:
        slave.initialize(signal)
        slave.run(signal, 0, SNAPSHOT_STEP)
        state = slave.fmu.getFMUstate()
        blob = slave.fmu.serializeFMUstate(state)
        slave.fmu.freeFMUstate(state)
        at_snapshot = slave.outputs()
        uninterrupted = slave.run(signal, SNAPSHOT_STEP, last)
    finally:
        slave.free()
    assert len(blob) > 0

    (tmp_path / "state.bin").write_bytes(blob)
    np.save(tmp_path / "signal.npy", np.column_stack([signal[n] for n in ("time",) + INPUT_NAMES]))
    config = {
        "unzipdir": str(unzipdir),
        "signal": str(tmp_path / "signal.npy"),
        "inputs": list(INPUT_NAMES),
        "state": str(tmp_path / "state.bin"),
        "first": SNAPSHOT_STEP,
        "result": str(tmp_path / "restored.npy"),
    }
    (tmp_path / "config.json").write_text(json.dumps(config))
    child = run_python(RESTORE_SCRIPT, str(tmp_path / "config.json"))
    assert child.returncode == 0, (
        f"restore process failed ({child.returncode}):\n{child.stdout}\n{child.stderr}"
    )
    restored = np.load(tmp_path / "restored.npy")
    np.testing.assert_array_equal(
        restored[0], at_snapshot, err_msg="outputs right after the restore"
    )
    np.testing.assert_array_equal(
        restored[1:], uninterrupted, err_msg="continuation after the restore"
    )


@pytest.mark.parametrize(
    "damage",
    ["truncated", "extended", "first byte flipped", "empty"],
)
def test_damaged_serialized_state_is_rejected(model_description, unzipdir, signal, damage):
    slave = Slave(model_description, unzipdir, f"damaged-{damage}")
    try:
        slave.initialize(signal)
        slave.run(signal, 0, 5)
        state = slave.fmu.getFMUstate()
        blob = slave.fmu.serializeFMUstate(state)
        slave.fmu.freeFMUstate(state)
        if damage == "truncated":
            bad = blob[:-1]
        elif damage == "extended":
            bad = blob + b"\0"
        elif damage == "first byte flipped":
            bad = bytes([blob[0] ^ 0xFF]) + blob[1:]
        else:
            bad = b""
        with pytest.raises(FMICallException) as info:
            slave.fmu.deSerializeFMUstate(bad)
        assert info.value.status == FMI2_ERROR, (
            f"expected fmi2Error, got status {info.value.status}"
        )
    finally:
        slave.free()


def test_reset_then_rerun_is_identical_to_first_and_fresh_run(
    model_description, unzipdir, signal, default_run
):
    slave = Slave(model_description, unzipdir, "reset")
    try:
        slave.initialize(signal)
        first = np.vstack([slave.outputs(), slave.run(signal, 0, len(signal) - 1)])
        slave.fmu.reset()
        slave.initialize(signal)
        second = np.vstack([slave.outputs(), slave.run(signal, 0, len(signal) - 1)])
    finally:
        slave.free()
    np.testing.assert_array_equal(second, first, err_msg="run after fmi2Reset")
    np.testing.assert_array_equal(first, default_run, err_msg="vs fresh instance")


def test_reset_restores_start_values(model_description, unzipdir, signal, default_run):
    """A parameter changed before the reset must be back at its start value after it."""
    by_name = {v.name: v for v in model_description.modelVariables}
    assert SOLVER_TOLERANCE in by_name, f"the FMU has no `{SOLVER_TOLERANCE}`"
    changed = float(by_name[SOLVER_TOLERANCE].start) * 100.0
    slave = Slave(model_description, unzipdir, "reset-start-values")
    try:
        slave.initialize(signal, {SOLVER_TOLERANCE: changed})
        slave.run(signal, 0, len(signal) - 1)
        slave.fmu.reset()
        slave.initialize(signal)
        after_reset = np.vstack([slave.outputs(), slave.run(signal, 0, len(signal) - 1)])
    finally:
        slave.free()
    np.testing.assert_array_equal(
        after_reset, default_run, err_msg="after reset: start values not restored"
    )


@pytest.mark.physics
def test_runs_compared_above_are_not_trivial(model_description, unzipdir, signal, default_run):
    """The identity tests of this module prove something only when the outputs move, and the
    start-value test only when the tolerance changes the run."""
    physics_check(
        bool((np.ptp(default_run, axis=0) > 0).any()),
        "the outputs never change over the run, so 'identical' above proves nothing yet",
    )
    by_name = {v.name: v for v in model_description.modelVariables}
    changed = float(by_name[SOLVER_TOLERANCE].start) * 100.0
    with_changed = full_run(model_description, unzipdir, signal, {SOLVER_TOLERANCE: changed})
    physics_check(
        not np.array_equal(with_changed, default_run),
        f"{SOLVER_TOLERANCE} × 100 does not change the run, so a reset that kept it would go unseen",
    )
