"""Shared fixtures and helpers for the fmpy-driven tests of target/fmu/IdleRattle.fmu.

The FMU is built by `bash scripts/setup.sh` (which runs `cargo run --release -p fmu-build`);
the fixtures fail, never skip, when it is missing.

Markers (registered in pytest.ini):
- `physics`: the test checks physical content (films positive, viscosity of the thesis, ...):
  it fails while the physics core is a stub that returns zeros. Every such assertion also
  carries the prefix "[needs physics]" in its message.
- `cli`: the test needs the `idle-rattle run` subcommand of the command-line tool.

This module is also imported by the small scripts the tests run in fresh processes
(`import conftest`), so it keeps no state but the log sink below.
"""

from __future__ import annotations

import csv
import ctypes
import math
import os
import subprocess
import sys
import threading
import tomllib
import zipfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest

import fmpy
from fmpy import calloc, free
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

ROOT = Path(__file__).resolve().parents[2]
TESTS_DIR = Path(__file__).resolve().parent


def _target_dir() -> Path:
    target = Path(os.environ.get("CARGO_TARGET_DIR", "target"))
    return target if target.is_absolute() else ROOT / target


TARGET_DIR = _target_dir()
FMU_PATH = Path(os.environ.get("IDLE_RATTLE_FMU", TARGET_DIR / "fmu" / "IdleRattle.fmu"))
CLI_PATH = TARGET_DIR / "release" / "idle-rattle"
# IDLE_RATTLE_CLI: use this executable as `idle-rattle` instead of building target/release's.
CLI_OVERRIDE = os.environ.get("IDLE_RATTLE_CLI")

# --- the variables the tests drive (issue 3; src/fmi2/variables.rs is the source of truth)
INPUT_ANGLE = "input_shaft.angle"
INPUT_SPEED = "input_shaft.speed"
INPUT_ACCELERATION = "input_shaft.acceleration"
INPUT_TEMPERATURE = "oil_temperature"
INPUT_NAMES = (INPUT_ANGLE, INPUT_SPEED, INPUT_ACCELERATION, INPUT_TEMPERATURE)
TRANSMISSION_FILE = "transmission_file"
PAIRS = 7
PAIR_NAMES = ("1st", "2nd", "3rd", "4th", "5th", "6th", "reverse")
REVERSE = 6


def expected_output_names() -> list[str]:
    """The outputs issue 3 asks for (the FMU may have more)."""
    names = []
    for i in range(1, PAIRS + 1):
        names += [f"wheel[{i}].{q}" for q in ("acceleration", "speed", "angle")]
        names += [
            f"mesh[{i}].{q}"
            for q in (
                "film_thickness",
                "coast_film_thickness",
                "force",
                "rattle_ratio",
                "squeeze_to_roll",
                "impacts",
            )
        ]
    for j in (1, 2):
        names += [f"shaft[{j}].x", f"shaft[{j}].y"]
    for k in range(1, 5):
        names += [f"bearing[{k}].force_x", f"bearing[{k}].force_y"]
    names += ["input_shaft.reaction_torque", "oil_viscosity"]
    return names


# --- the idle case of the thesis (section 6.3: 810 rpm, 39.4 °C), with simple amplitudes
IDLE_SPEED_RPM = 810.0
IDLE_TEMPERATURE = 39.4
# (engine order n, input-shaft acceleration amplitude [rad/s²]), phases 0.
IDLE_ORDERS = ((2, 300.0), (4, 80.0), (6, 30.0))
# Thesis sections 3.8 / 6.3 (also shared/reference-transmission.md): dynamic viscosity [Pa·s].
THESIS_VISCOSITY = {20.0: 0.1154, 24.2: 0.09512, 39.4: 0.05122, 80.0: 0.0152}


def communication_times(stop_time: float, interval: float, start_time: float = 0.0) -> np.ndarray:
    """The communication points exactly as fmpy.simulate_fmu computes them
    (start + k·interval, not an accumulated sum), so inputs sampled here are applied
    without interpolation error."""
    n = int(round((stop_time - start_time) / interval))
    return np.array([start_time + k * interval for k in range(n + 1)])


def idle_kinematics(times: np.ndarray, rpm: float = IDLE_SPEED_RPM, orders=IDLE_ORDERS):
    """Input-shaft angle, speed and acceleration, mutually consistent by analytic integration:

        α(t) = Σ A_n cos(n Ω t)
        ω(t) = Ω + Σ A_n / (n Ω) · sin(n Ω t)
        φ(t) = Ω t + Σ A_n / (n Ω)² · (1 − cos(n Ω t))

    with Ω the mean speed [rad/s] and n the engine order (the input shaft turns with the
    crankshaft at idle, so order n has the angular frequency n Ω). φ(0) = 0, ω(0) = Ω.
    """
    t = np.asarray(times, dtype=float)
    omega = rpm * math.pi / 30.0
    angle = omega * t
    speed = np.full_like(t, omega)
    acceleration = np.zeros_like(t)
    for order, amplitude in orders:
        w = order * omega
        acceleration += amplitude * np.cos(w * t)
        speed += amplitude / w * np.sin(w * t)
        angle += amplitude / w**2 * (1.0 - np.cos(w * t))
    return angle, speed, acceleration


def idle_inputs(
    times: np.ndarray, temperature: float = IDLE_TEMPERATURE, rpm: float = IDLE_SPEED_RPM
) -> np.ndarray:
    """The fmpy input signal (structured array: time + the four inputs)."""
    angle, speed, acceleration = idle_kinematics(times, rpm)
    signal = np.zeros(len(times), dtype=[("time", "f8")] + [(n, "f8") for n in INPUT_NAMES])
    signal["time"] = times
    signal[INPUT_ANGLE] = angle
    signal[INPUT_SPEED] = speed
    signal[INPUT_ACCELERATION] = acceleration
    signal[INPUT_TEMPERATURE] = temperature
    return signal


def write_input_csv(path: Path, signal: np.ndarray) -> None:
    """IN.csv of `idle-rattle run`: header time + the four inputs, one row per communication
    point, floats in shortest round-trip form (repr) so nothing is lost."""
    columns = ("time",) + INPUT_NAMES
    with open(path, "w", newline="") as f:
        f.write(",".join(columns) + "\n")
        for row in signal:
            f.write(",".join(repr(float(row[c])) for c in columns) + "\n")


def _parse_cell(text: str) -> float:
    lowered = text.strip().lower()
    if lowered == "true":
        return 1.0
    if lowered == "false":
        return 0.0
    return float(text)


def read_output_csv(path: Path) -> tuple[list[str], np.ndarray]:
    """OUT.csv of `idle-rattle run`: header then one row per communication point."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    assert rows, f"{path} is empty"
    header = [h.strip() for h in rows[0]]
    data = np.array([[_parse_cell(c) for c in r] for r in rows[1:] if r], dtype=float)
    return header, data.reshape(-1, len(header))


# --- logging: ONE logger for the whole process -------------------------------------------
# fmpy's native proxy (addLoggerProxy) formats the FMU's variadic message and forwards it to
# a single process-wide Python function (the last one registered), so every instance, also
# those that fmpy.simulate_fmu creates with its default callbacks, reports here; messages are
# told apart by instance name.


@dataclass(frozen=True)
class LogMessage:
    instance: str
    status: int
    category: str
    message: str


class LogSink:
    def __init__(self):
        self._lock = threading.Lock()
        self._messages: list[LogMessage] = []

    def add(self, message: LogMessage) -> None:
        with self._lock:
            self._messages.append(message)

    def messages(self, instance: str | None = None) -> list[LogMessage]:
        with self._lock:
            return [m for m in self._messages if instance is None or m.instance == instance]

    def clear(self, instance: str | None = None) -> None:
        with self._lock:
            self._messages = [
                m for m in self._messages if instance is not None and m.instance != instance
            ]


LOG = LogSink()


def _decode(raw) -> str:
    return raw.decode("utf-8", errors="replace") if raw is not None else ""


# Instances created by `Slave` are only collected; messages of any other instance (e.g. those
# of fmpy.simulate_fmu) are also printed the way fmpy's default logger prints them.
_COLLECT_ONLY: set[str] = set()
_STATUS_LABELS = ("OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING")


def _log_callback(_environment, instance_name, status, category, message):
    # Never raise into the FMU.
    try:
        entry = LogMessage(_decode(instance_name), int(status), _decode(category), _decode(message))
        LOG.add(entry)
        if entry.instance not in _COLLECT_ONLY:
            label = (
                _STATUS_LABELS[entry.status]
                if 0 <= entry.status < len(_STATUS_LABELS)
                else entry.status
            )
            print(f"[{label}] {entry.message}")
    except Exception as exc:  # pragma: no cover - diagnostic only
        print(f"log callback failed: {exc!r}", file=sys.stderr)


_LOGGER = fmi2CallbackLoggerTYPE(_log_callback)
CALLBACKS = fmi2CallbackFunctions()
CALLBACKS.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
CALLBACKS.freeMemory = fmi2CallbackFreeMemoryTYPE(free)


def claim_logger() -> None:
    """Make `_log_callback` the target of fmpy's process-wide logger proxy again (other code,
    e.g. examples/idlerattle, registers its own). addLoggerProxy only re-targets when the
    struct still holds the Python function, hence the reset first."""
    CALLBACKS.logger = _LOGGER
    addLoggerProxy(ctypes.byref(CALLBACKS))


claim_logger()

FMI2_OK, FMI2_WARNING, FMI2_DISCARD, FMI2_ERROR, FMI2_FATAL = range(5)


# --- a thin driver around fmpy's FMU2Slave -------------------------------------------------
class Slave:
    """One FMU instance, driven step by step with the idle inputs.

    `outputs()` returns every output variable (model-description order, as float64), so two
    runs compare with `np.testing.assert_array_equal`.
    """

    def __init__(self, model_description, unzipdir, instance_name="IdleRattle", logging_on=False):
        self.md = model_description
        self.variables = {v.name: v for v in model_description.modelVariables}
        self.instance_name = instance_name
        LOG.clear(instance_name)  # messages() then holds this instance's messages only
        _COLLECT_ONLY.add(instance_name)
        claim_logger()
        self.fmu = FMU2Slave(
            guid=model_description.guid,
            unzipDirectory=str(unzipdir),
            modelIdentifier=model_description.coSimulation.modelIdentifier,
            instanceName=instance_name,
        )
        self.fmu.instantiate(callbacks=CALLBACKS, loggingOn=logging_on)
        self.output_names = output_names(model_description)
        self._real_out = self._refs(self.output_names, ("Real",))
        self._int_out = self._refs(self.output_names, ("Integer", "Enumeration"))
        self._bool_out = self._refs(self.output_names, ("Boolean",))
        self._input_refs = [self.vr(n) for n in INPUT_NAMES]
        self.freed = False

    def _refs(self, names, types):
        picked = [
            (i, self.variables[n].valueReference)
            for i, n in enumerate(names)
            if self.variables[n].type in types
        ]
        return [i for i, _ in picked], [vr for _, vr in picked]

    def vr(self, name: str) -> int:
        assert name in self.variables, f"the FMU has no variable `{name}`"
        return self.variables[name].valueReference

    def set_values(self, values: dict) -> None:
        """Set parameters / inputs by name, dispatching on the declared type."""
        for name, value in values.items():
            var = self.variables.get(name)
            assert var is not None, f"the FMU has no variable `{name}`"
            vr = [var.valueReference]
            if var.type == "Real":
                self.fmu.setReal(vr, [float(value)])
            elif var.type in ("Integer", "Enumeration"):
                self.fmu.setInteger(vr, [int(value)])
            elif var.type == "Boolean":
                self.fmu.setBoolean(vr, [bool(value)])
            elif var.type == "String":
                self.fmu.setString(vr, [str(value)])
            else:  # pragma: no cover
                raise AssertionError(f"`{name}` has unsupported type {var.type}")

    def set_inputs(self, row) -> None:
        self.fmu.setReal(self._input_refs, [float(row[n]) for n in INPUT_NAMES])

    def initialize(self, signal: np.ndarray, start_values: dict | None = None) -> None:
        """setupExperiment at signal's first time, parameters, initialisation with row 0."""
        start = float(signal["time"][0])
        self.fmu.setupExperiment(startTime=start)
        self.set_values(start_values or {})
        self.fmu.enterInitializationMode()
        self.set_inputs(signal[0])
        self.fmu.exitInitializationMode()

    def outputs(self) -> np.ndarray:
        values = np.empty(len(self.output_names))
        for (indices, refs), getter in (
            (self._real_out, self.fmu.getReal),
            (self._int_out, self.fmu.getInteger),
            (self._bool_out, self.fmu.getBoolean),
        ):
            if refs:
                values[indices] = np.asarray(getter(refs), dtype=float)
        return values

    def step(self, signal: np.ndarray, k: int) -> None:
        """Apply row k's inputs and step from t_k to t_{k+1}."""
        t0 = float(signal["time"][k])
        t1 = float(signal["time"][k + 1])
        self.set_inputs(signal[k])
        self.fmu.doStep(currentCommunicationPoint=t0, communicationStepSize=t1 - t0)

    def run(self, signal: np.ndarray, first: int, last: int) -> np.ndarray:
        """Steps first→first+1, ..., last-1→last; returns the outputs after each (rows)."""
        rows = []
        for k in range(first, last):
            self.step(signal, k)
            rows.append(self.outputs())
        return np.array(rows).reshape(-1, len(self.output_names))

    def free(self) -> None:
        if not self.freed:
            self.freed = True
            self.fmu.freeInstance()

    def messages(self) -> list[LogMessage]:
        return LOG.messages(self.instance_name)


def output_names(model_description) -> list[str]:
    return [v.name for v in model_description.modelVariables if v.causality == "output"]


def full_run(model_description, unzipdir, signal, start_values=None, instance_name="IdleRattle"):
    """Fresh instance, initialise, step through the whole signal, free. Rows include t0."""
    slave = Slave(model_description, unzipdir, instance_name)
    try:
        slave.initialize(signal, start_values)
        first = slave.outputs()
        rest = slave.run(signal, 0, len(signal) - 1)
        return np.vstack([first, rest])
    finally:
        slave.free()


def assert_close(actual, expected, names, rtol=1e-9, what=""):
    """Element-wise |a − e| ≤ rtol·max(|a|, |e|) + floor, where the absolute floor is
    1e-12 × the column's largest magnitude (only for values near 0 in a column that is not)."""
    actual = np.asarray(actual, dtype=float)
    expected = np.asarray(expected, dtype=float)
    assert actual.shape == expected.shape, f"{what}: shapes {actual.shape} != {expected.shape}"
    scale = np.maximum(
        np.nanmax(np.abs(actual), axis=0, initial=0.0),
        np.nanmax(np.abs(expected), axis=0, initial=0.0),
    )
    floor = 1e-12 * scale
    diff = np.abs(actual - expected)
    bound = rtol * np.maximum(np.abs(actual), np.abs(expected)) + floor
    same_nan = np.isnan(actual) & np.isnan(expected)
    bad = ~((diff <= bound) | same_nan | (actual == expected))
    if bad.any():
        rows, cols = np.nonzero(bad)
        lines = [
            f"  row {r} `{names[c]}`: {actual[r, c]!r} vs {expected[r, c]!r}"
            for r, c in list(zip(rows, cols, strict=True))[:12]
        ]
        raise AssertionError(
            f"{what}: {bad.sum()} values differ beyond rtol={rtol} "
            f"(columns: {sorted({names[c] for c in cols})[:10]}):\n" + "\n".join(lines)
        )


def physics_check(condition: bool, message: str) -> None:
    """An assertion that holds only once the physics core exists (the stub returns zeros)."""
    assert condition, f"[needs physics] {message}"


def run_python(script: str, *args: str, timeout: float = 120.0) -> subprocess.CompletedProcess:
    """Run a Python snippet in a fresh interpreter (same venv) that can `import conftest`."""
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        [str(TESTS_DIR)] + [p for p in [env.get("PYTHONPATH")] if p]
    )
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        cwd=str(ROOT),
    )


def fmu_resource_files(fmu_path: Path, suffix: str = ".toml") -> list[str]:
    """Names of the files shipped in the FMU's resources/ (top level) with the suffix."""
    with zipfile.ZipFile(fmu_path) as zf:
        return sorted(
            n[len("resources/") :]
            for n in zf.namelist()
            if n.startswith("resources/")
            and n.endswith(suffix)
            and "/" not in n[len("resources/") :]
        )


def read_resource_toml(unzipdir: Path, name: str) -> dict:
    with open(Path(unzipdir) / "resources" / name, "rb") as f:
        return tomllib.load(f)


# --- fixtures ------------------------------------------------------------------------------
@pytest.fixture(scope="session")
def fmu_path() -> Path:
    if not FMU_PATH.is_file():
        pytest.fail(
            f"{FMU_PATH} does not exist: build it with `bash scripts/setup.sh` "
            "(or `cargo run --release -p fmu-build`)"
        )
    return FMU_PATH


@pytest.fixture(scope="session")
def model_description(fmu_path):
    return fmpy.read_model_description(str(fmu_path))


@pytest.fixture(scope="session")
def unzipdir(fmu_path, tmp_path_factory) -> Path:
    """The FMU extracted once for the session (plain path)."""
    return Path(fmpy.extract(str(fmu_path), str(tmp_path_factory.mktemp("fmu") / "IdleRattle")))


@pytest.fixture(scope="session")
def cli_path() -> Path:
    """target/release/idle-rattle, (re)built so that it matches the library in the tree (a
    stale binary would compare an old library with the new FMU); a no-op when up to date."""
    if CLI_OVERRIDE:
        # scripts/test.sh points this at the CLI its cargo test built; a missing one would
        # quietly drop the checks that use it (scipy_peer's geometry cross-check).
        override = Path(CLI_OVERRIDE)
        if not (override.is_file() and os.access(override, os.X_OK)):
            pytest.fail(f"IDLE_RATTLE_CLI={CLI_OVERRIDE}: not an executable file")
        return override
    build = subprocess.run(
        ["cargo", "build", "--release", "--bin", "idle-rattle"],
        cwd=str(ROOT),
        capture_output=True,
        text=True,
        timeout=1800,
    )
    if build.returncode != 0:
        pytest.fail(f"cargo build --release --bin idle-rattle failed:\n{build.stderr[-4000:]}")
    if not CLI_PATH.is_file():
        pytest.fail(f"{CLI_PATH} missing after cargo build")
    return CLI_PATH
