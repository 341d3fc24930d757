"""Logging through the master's logger callback: debug logging on and off, category filtering
with fmi2SetDebugLogging, messages containing '%', and the error for an unknown transmission
file (which must name the file)."""

import json
import os
from pathlib import Path

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from conftest import (
    FMI2_ERROR,
    FMI2_OK,
    LOG,
    TRANSMISSION_FILE,
    Slave,
    communication_times,
    idle_inputs,
    run_python,
)

INTERVAL = 1e-4
STATUS_CATEGORIES = (
    "logStatusWarning",
    "logStatusDiscard",
    "logStatusError",
    "logStatusFatal",
    "logStatusPending",
)


@pytest.fixture(scope="module")
def signal():
    return idle_inputs(communication_times(0.01, INTERVAL))


def debug_messages(messages):
    """Messages with status OK: debug output (warnings and errors are not debug output)."""
    return [m for m in messages if m.status == FMI2_OK]


def test_no_debug_messages_when_logging_is_off(model_description, unzipdir, signal):
    slave = Slave(model_description, unzipdir, "log-off", logging_on=False)
    try:
        slave.initialize(signal)
        slave.run(signal, 0, 20)
        chatter = debug_messages(slave.messages())
        assert chatter == [], f"logging off, yet {len(chatter)} debug messages, first: {chatter[0]}"
    finally:
        slave.free()


def test_debug_logging_on_off_and_category_filter(model_description, unzipdir, signal):
    declared = {c.name for c in model_description.logCategories}
    name = "log-filter"
    slave = Slave(model_description, unzipdir, name, logging_on=False)
    try:
        slave.fmu.setDebugLogging(True, [])  # loggingOn with no category: every category
        slave.initialize(signal)
        LOG.clear(name)
        slave.run(signal, 0, 10)
        every = slave.messages()
        assert every, (
            "with every category on, stepping logged nothing (expected e.g. solver statistics)"
        )
        undeclared = {m.category for m in every} - declared
        assert not undeclared, (
            f"messages in undeclared categories {undeclared} (declared {sorted(declared)})"
        )

        # FMI 2.0 (fmi2SetDebugLogging): with categories given, "only debug messages according
        # to the categories argument shall be output". logAll means every message, so the
        # filter is tried with a specific category: one seen above if there is one.
        seen = {m.category for m in every}
        specific = sorted(c for c in declared if c not in STATUS_CATEGORIES and c != "logAll")
        assert specific, f"no category besides logAll and the status ones: {sorted(declared)}"
        seen_specific = [c for c in specific if c in seen]
        # Without one the filter below would be checked on silence, which proves nothing.
        assert seen_specific, (
            f"stepping with every category on logged only in {sorted(seen)}, none of {specific}"
        )
        chosen = seen_specific[0]
        LOG.clear(name)
        slave.fmu.setDebugLogging(True, [chosen])
        slave.run(signal, 10, 20)
        filtered = slave.messages()
        others = sorted({m.category for m in filtered} - {chosen})
        assert not others, f"filtered to `{chosen}`, yet got messages in {others}"
        assert filtered, (
            f"`{chosen}` alone produced nothing, although it did with every category on"
        )

        LOG.clear(name)
        slave.fmu.setDebugLogging(False, [])
        slave.run(signal, 20, 30)
        chatter = debug_messages(slave.messages())
        assert chatter == [], (
            f"logging switched off, yet {len(chatter)} debug messages, first: {chatter[0]}"
        )
    finally:
        slave.free()


PERCENT_SCRIPT = r"""
import json, sys
import fmpy
from fmpy.fmi1 import FMICallException
import conftest as h

unzipdir, file_name = sys.argv[1], sys.argv[2]
md = fmpy.read_model_description(unzipdir)
signal = h.idle_inputs(h.communication_times(0.001, 1e-4))
slave = h.Slave(md, unzipdir, "percent", logging_on=True)
status = None
try:
    slave.initialize(signal, {h.TRANSMISSION_FILE: file_name})
except FMICallException as exc:
    status = exc.status
messages = [m.__dict__ for m in slave.messages()]
slave.free()
print(json.dumps({"status": status, "messages": messages}))
"""


def test_message_with_percent_signs_reaches_the_logger_intact(unzipdir, tmp_path):
    """A file name full of printf directives ends up in an error message. Passed to the
    variadic logger as a format (instead of "%s", text) it would print garbage or crash: so it
    runs in a fresh process, and the message must contain the name verbatim."""
    file_name = str(tmp_path / "gearbox 100% %s %d %n %% %x %.toml")
    child = run_python(PERCENT_SCRIPT, str(unzipdir), file_name, timeout=60)
    assert child.returncode == 0, (
        f"process died ({child.returncode}):\n{child.stdout[-2000:]}\n{child.stderr[-4000:]}"
    )
    report = json.loads(child.stdout.strip().splitlines()[-1])
    assert report["status"] == FMI2_ERROR, (
        f"expected fmi2Error for a missing file, got {report['status']}"
    )
    errors = [m["message"] for m in report["messages"] if m["status"] >= FMI2_ERROR]
    assert any(file_name in m for m in errors), (
        f"no error message contains {file_name!r} verbatim: {errors}"
    )


@pytest.mark.parametrize(
    "file_name", ["no_such_gearbox.toml", "/nonexistent/dir/no_such_gearbox.toml"]
)
def test_unknown_transmission_file_is_an_error_naming_the_file(
    model_description, unzipdir, signal, file_name
):
    """Relative names are looked up in the FMU's resources, absolute ones as given. Errors are
    logged even with debug logging off, in category logStatusError; afterwards the instance
    can be reset and run with the default transmission."""
    slave = Slave(model_description, unzipdir, "unknown-file", logging_on=False)
    try:
        with pytest.raises(FMICallException) as info:
            slave.initialize(signal, {TRANSMISSION_FILE: file_name})
        assert info.value.status == FMI2_ERROR, (
            f"expected fmi2Error, got status {info.value.status}"
        )
        errors = [m for m in slave.messages() if m.status >= FMI2_ERROR]
        naming = [m for m in errors if file_name in m.message]
        assert naming, f"no error message names {file_name!r}: {[m.message for m in errors]}"
        assert all(m.category == "logStatusError" for m in naming), [m.category for m in naming]
        if not os.path.isabs(file_name):
            # Looked up in the resources directory, which the message names.
            resources = str(Path(unzipdir) / "resources")
            assert any("resources directory" in m.message and resources in m.message
                       for m in naming), [m.message for m in naming]

        slave.fmu.reset()
        slave.initialize(signal)
        rows = slave.run(signal, 0, 5)
        assert np.isfinite(rows).all()
    finally:
        slave.free()
