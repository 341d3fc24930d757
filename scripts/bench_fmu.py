#!/usr/bin/env python3
"""Benchmark of the packaged FMU through fmpy (issue 5).

Drives ``target/fmu/IdleRattle.fmu`` with ``fmpy.fmi2.FMU2Slave`` the way a co-simulation
master does — per communication step: ``setReal`` (input-shaft angle, speed, acceleration,
jerk, oil temperature), ``doStep``, ``getReal`` (the 7 wheel accelerations and the 7 minimum
drive films) — on the 11-DOF idle case (reference transaxle, 810 rpm with the default engine
orders, 39.4 °C; the excitation of ``src/excitation.rs``), at communication steps of 1e-4 s
and 1e-3 s, in four loops: fmpy's ``FMU2Slave`` methods, the same three FMI calls through
ctypes on arrays allocated once (a master written for speed), ``fmpy.simulate_fmu`` with
the inputs as its input table and the 14 outputs recorded (what most fmpy users call), and
fmpy's methods with the FMU's built-in excitation (``excitation.enabled``: the same input-shaft
motion computed inside the FMU, so per step only ``doStep`` and ``getReal``; the lightest loop
an fmpy user can write for this case).
Reports, as medians of ``--repeats`` runs:

- wall time per simulated second of the whole loop;
- the share of it spent outside ``fmi2DoStep`` (every call of the C function is timed with
  ``time.perf_counter``, in the fmpy loops through :class:`TimedCFunction` in place of the
  ctypes function fmpy calls; the rest is fmpy's Python wrappers, its ctypes marshalling of
  setReal/getReal, the Python loop and the timer itself; before session 35 the fmpy loops
  counted fmpy's own ``doStep`` wrapper as inside, about 0.5 µs a step, 5 points of the
  share);
- the accuracy: RMS wheel accelerations (sampled at the communication points of the window)
  and minimum drive films (over the window) against a converged reference computed in the
  same run — production mode at a tolerance 100× tighter (1e-11 m) and a 2e-6 s step cap,
  1e-4 s steps.

Use:  .venv/bin/python scripts/bench_fmu.py [--fmu PATH] [--settle 0.2] [--window 0.5]
      [--repeats 5] [--json OUT.json]
The other scripts import :func:`run_fmu` and :func:`accuracy` from here.
"""

from __future__ import annotations

import argparse
import atexit
import json
import math
import os
import platform
import shutil
import statistics
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
DEFAULT_FMU = Path(os.environ.get("IDLE_RATTLE_FMU", ROOT / "target" / "fmu" / "IdleRattle.fmu"))

#: Idle excitation of src/excitation.rs (DEFAULT_ORDERS): (order, acceleration amplitude
#: [rad/s²]), phases 0, mean speed 810 rpm.
ORDERS = ((1.0, 25.0), (2.0, 420.0), (4.0, 60.0), (6.0, 20.0))
MEAN_SPEED = 810.0 * math.pi / 30.0
OIL_TEMPERATURE = 39.4
PAIRS = 7
#: The default production tolerance [m] and the reference's, 100× tighter.
DEFAULT_TOLERANCE = 1e-9
REFERENCE_TOLERANCE = DEFAULT_TOLERANCE / 100.0
#: The reference's step cap `solver.max_step` [s], 25× below the default 5e-5 s: at the default
#: cap most substeps sit at the cap, which then sets the accuracy whatever the tolerance.
REFERENCE_MAX_STEP = 2e-6


#: How the loops are named in the tables (the JSON keeps the short `loop` keys).
LOOP_NAMES = {"fmpy_builtin": "fmpy loop with the built-in excitation"}


def loop_name(loop: str) -> str:
    """The name of `loop` in the tables (also scripts/bench_table.py's)."""
    return LOOP_NAMES.get(loop, loop + " loop")


def excitation(t):
    """Angle, speed, acceleration, jerk of the input shaft at time(s) t (as src/excitation.rs)."""
    t = np.asarray(t, dtype=float)
    angle = MEAN_SPEED * t
    speed = np.full_like(t, MEAN_SPEED)
    acceleration = np.zeros_like(t)
    jerk = np.zeros_like(t)
    for order, amplitude in ORDERS:
        w = order * MEAN_SPEED
        arg = w * t
        acceleration = acceleration + amplitude * np.cos(arg)
        speed = speed + amplitude / w * np.sin(arg)
        angle = angle + amplitude / (w * w) * (1.0 - np.cos(arg))
        jerk = jerk - amplitude * w * np.sin(arg)
    return angle, speed, acceleration, jerk


class TimedCFunction:
    """Stands in for one of the ctypes functions fmpy calls (``FMU2Slave._functions``, which
    fmpy 0.3's ``_call`` looks up at every call) and adds up the time spent inside the C call
    itself, so that "inside fmi2DoStep" is the FMU's own call in every loop, as in the raw
    ctypes loop, and fmpy's Python wrapper around it (``doStep`` → ``_call``: the argument
    conversion, the status check) counts as outside, where it is spent."""

    def __init__(self, slave, name: str):
        self.slave, self.name = slave, name
        self.function = slave._functions[name]
        self.argnames = getattr(self.function, "argnames", None)
        self.argtypes = self.function.argtypes
        self.restype = self.function.restype
        self.seconds = 0.0

    @classmethod
    def install(cls, slave, name: str) -> "TimedCFunction":
        timed = cls(slave, name)
        slave._functions[name] = timed
        return timed

    def uninstall(self) -> None:
        self.slave._functions[self.name] = self.function

    def __call__(self, *args):
        clock = time.perf_counter
        t0 = clock()
        try:
            return self.function(*args)
        finally:
            self.seconds += clock() - t0


@dataclass
class Run:
    """One FMU run: timing, and the outputs at every communication point."""

    label: str
    step: float
    wall: float  # s, whole master loop
    in_do_step: float  # s, sum over the fmi2DoStep calls
    simulated: float  # s
    settle: float  # s
    acceleration: np.ndarray = field(repr=False)  # (steps, 7) at the end of each step
    min_film: np.ndarray = field(repr=False)  # (steps, 7) minimum drive film of each step

    @property
    def ms_per_simulated_second(self) -> float:
        return self.wall / self.simulated * 1e3

    @property
    def outside_share(self) -> float:
        return 1.0 - self.in_do_step / self.wall

    def window(self, step: float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """RMS wheel acceleration over the window, sampled every `step` (default: this run's
        communication step; must be a multiple of it), and the minimum drive film."""
        stride = 1 if step is None else int(round(step / self.step))
        first = int(round(self.settle / self.step))
        # Row k is the state at (k + 1) * self.step: rows first + stride - 1, ... are the
        # communication points of the coarser grid inside the window.
        acc = self.acceleration[first + stride - 1::stride]
        rms = np.sqrt(np.mean(acc ** 2, axis=0))
        return rms, self.min_film[first:].min(axis=0)


class Fmu:
    """The FMU unzipped once; :meth:`run` instantiates a fresh slave per run."""

    def __init__(self, path: Path = DEFAULT_FMU):
        from fmpy import extract, read_model_description

        if not Path(path).is_file():
            raise SystemExit(f"{path}: no FMU (build it: cargo run --release -p fmu-build)")
        self.path = Path(path)
        self.md = read_model_description(str(path))
        # Extracted into a directory of our own, removed when the process ends (fmpy's
        # extract(path) alone leaves one 4 MB directory in the temporary directory per run).
        self.unzipdir = extract(str(path), tempfile.mkdtemp(prefix="idlerattle-bench-"))
        atexit.register(shutil.rmtree, self.unzipdir, True)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        #: Value references of the inputs a master sets and the outputs it reads per step.
        self.inputs = [self.vr[n] for n in ("input_shaft.angle", "input_shaft.speed",
                                            "input_shaft.acceleration", "input_shaft.jerk",
                                            "oil_temperature")]
        self.outputs = ([self.vr[f"wheel[{i}].acceleration"] for i in range(1, PAIRS + 1)]
                        + [self.vr[f"mesh[{i}].min_film_thickness"]
                           for i in range(1, PAIRS + 1)])

    def slave(self, name: str):
        """A fresh FMU2Slave, instantiated, set up at t = 0 and in initialisation mode."""
        from fmpy.fmi2 import FMU2Slave

        slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                          modelIdentifier=self.md.coSimulation.modelIdentifier,
                          instanceName=name)
        slave.instantiate(loggingOn=False)
        try:
            slave.setupExperiment(startTime=0.0)
            slave.enterInitializationMode()
        except BaseException:
            slave.freeInstance()
            raise
        return slave

    def run(self, step: float, settle: float, window: float, tolerance: float | None = None,
            label: str = "", loop: str = "fmpy", jump_correction: bool | None = None,
            max_step: float | None = None, oil_temperature: float = OIL_TEMPERATURE,
            builtin_excitation: bool | None = None) -> Run:
        """One run. `loop` = "fmpy": FMU2Slave.setReal / doStep / getReal (fmpy builds the
        ctypes arrays at every call, and checks every status in Python); "raw": the same
        three FMI calls through the ctypes functions fmpy loaded, on arrays allocated once
        (what a master written for speed does); "fmpy_builtin": FMU2Slave.doStep / getReal
        with `excitation.enabled` set, the oil temperature set once and no setReal per step
        (the built-in excitation is the one `excitation` computes: the same run bit for bit,
        tests/python/test_fmu_excitation.py). `jump_correction`: set
        `solver.jump_correction` (None: the FMU's default, on); `max_step`: set
        `solver.max_step` (None: the FMU's default); `oil_temperature` [°C]: the input held
        over the run (default the benchmark case's 39.4 °C); `builtin_excitation`: set
        `excitation.enabled` (None: on for "fmpy_builtin" and left at the FMU's default, off,
        for the others; off with "fmpy_builtin" is the control of a test: the inputs of
        t = 0 held, from which the FMU integrates the angle)."""
        if loop == "simulate_fmu":
            return self._run_simulate_fmu(step, settle, window, tolerance, label,
                                          jump_correction, max_step, oil_temperature)
        slave = self.slave("bench")
        try:
            if tolerance is not None:
                slave.setReal([self.vr["solver.tolerance"]], [tolerance])
            if jump_correction is not None:
                slave.setBoolean([self.vr["solver.jump_correction"]], [jump_correction])
            if max_step is not None:
                slave.setReal([self.vr["solver.max_step"]], [max_step])
            if builtin_excitation is None and loop == "fmpy_builtin":
                builtin_excitation = True
            if builtin_excitation is not None:
                slave.setBoolean([self.vr["excitation.enabled"]], [builtin_excitation])
            inputs, outputs = self.inputs, self.outputs
            n = int(round((settle + window) / step))
            times = np.arange(n + 1) * step
            a, w, al, j = excitation(times)
            rows = [[float(a[k]), float(w[k]), float(al[k]), float(j[k]), oil_temperature]
                    for k in range(n + 1)]
            slave.setReal(inputs, rows[0])
            slave.exitInitializationMode()
            values = np.empty((n, 2 * PAIRS))
            if loop == "fmpy":
                wall, in_do_step = self._loop_fmpy(slave, inputs, outputs, rows, times, step,
                                                   values)
            elif loop == "raw":
                wall, in_do_step = self._loop_raw(slave, inputs, outputs, rows, times, step,
                                                  values)
            elif loop == "fmpy_builtin":
                wall, in_do_step = self._loop_fmpy_builtin(slave, outputs, times, step, values)
            else:
                raise ValueError(f"loop = {loop!r}: must be 'fmpy', 'raw', 'simulate_fmu' or "
                                 "'fmpy_builtin'")
        finally:
            try:
                slave.terminate()
            finally:
                slave.freeInstance()
        return Run(label=label, step=step, wall=wall, in_do_step=in_do_step,
                   simulated=settle + window, settle=settle,
                   acceleration=values[:, :PAIRS], min_film=values[:, PAIRS:])

    def _run_simulate_fmu(self, step, settle, window, tolerance, label, jump_correction,
                          max_step, oil_temperature) -> Run:
        """The run of :meth:`run` through ``fmpy.simulate_fmu`` (what most fmpy users call):
        the inputs as fmpy's input table on the communication grid (fmpy interpolates it at
        the start of each step, which at the grid's own times gives the table's values, the
        same inputs as the other loops), the 14 outputs recorded at every step, parameters as
        its `start_values`. The doStep calls are timed by a subclass of fmpy's FMU2Slave
        passed as `fmu_instance` (the timer and the subclass's call count as outside doStep)."""
        from fmpy import simulate_fmu
        from fmpy.fmi2 import FMU2Slave


        start_values = {}
        if tolerance is not None:
            start_values["solver.tolerance"] = tolerance
        if jump_correction is not None:
            start_values["solver.jump_correction"] = jump_correction
        if max_step is not None:
            start_values["solver.max_step"] = max_step
        n = int(round((settle + window) / step))
        times = np.arange(n + 1) * step
        a, w, al, j = excitation(times)
        names = ("input_shaft.angle", "input_shaft.speed", "input_shaft.acceleration",
                 "input_shaft.jerk", "oil_temperature")
        signals = np.zeros(n + 1, dtype=[("time", np.float64)]
                           + [(name, np.float64) for name in names])
        signals["time"] = times
        for name, column in zip(names, (a, w, al, j, np.full(n + 1, oil_temperature))):
            signals[name] = column
        by_vr = {v.valueReference: v.name for v in self.md.modelVariables}
        output_names = [by_vr[vr] for vr in self.outputs]
        slave = FMU2Slave(guid=self.md.guid, unzipDirectory=self.unzipdir,
                          modelIdentifier=self.md.coSimulation.modelIdentifier,
                          instanceName="bench")
        slave.instantiate(loggingOn=False)
        timed = TimedCFunction.install(slave, "fmi2DoStep")
        try:
            start = time.perf_counter()
            result = simulate_fmu(str(self.path), model_description=self.md,
                                  fmu_instance=slave, fmi_type="CoSimulation",
                                  start_time=0.0, stop_time=float(times[-1]),
                                  output_interval=step, input=signals, output=output_names,
                                  start_values=start_values, terminate=True)
            wall = time.perf_counter() - start
        finally:
            slave.freeInstance()
        # Row 0 is the initial state; row k the state at k * step, as in the other loops.
        if len(result) != n + 1 or not np.allclose(result["time"][1:], times[1:],
                                                   rtol=0.0, atol=1e-9 * step):
            raise RuntimeError(f"simulate_fmu recorded {len(result)} rows, expected {n + 1} "
                               f"at every {step:g} s")
        values = np.column_stack([result[name][1:] for name in output_names])
        return Run(label=label, step=step, wall=wall, in_do_step=timed.seconds,
                   simulated=settle + window, settle=settle,
                   acceleration=values[:, :PAIRS], min_film=values[:, PAIRS:])

    @staticmethod
    def _loop_fmpy(slave, inputs, outputs, rows, times, step, values):
        set_real, do_step, get_real = slave.setReal, slave.doStep, slave.getReal
        timed = TimedCFunction.install(slave, "fmi2DoStep")
        clock = time.perf_counter
        try:
            start = clock()
            for k in range(len(values)):
                set_real(inputs, rows[k])
                do_step(currentCommunicationPoint=times[k], communicationStepSize=step)
                values[k] = get_real(outputs)
            return clock() - start, timed.seconds
        finally:
            timed.uninstall()

    @staticmethod
    def _loop_fmpy_builtin(slave, outputs, times, step, values):
        do_step, get_real = slave.doStep, slave.getReal
        timed = TimedCFunction.install(slave, "fmi2DoStep")
        clock = time.perf_counter
        try:
            start = clock()
            for k in range(len(values)):
                do_step(currentCommunicationPoint=times[k], communicationStepSize=step)
                values[k] = get_real(outputs)
            return clock() - start, timed.seconds
        finally:
            timed.uninstall()

    @staticmethod
    def _loop_raw(slave, inputs, outputs, rows, times, step, values):
        import ctypes

        functions = slave._functions  # the ctypes functions fmpy loaded (fmpy 0.3)
        set_real = functions["fmi2SetReal"]
        do_step = functions["fmi2DoStep"]
        get_real = functions["fmi2GetReal"]
        c = slave.component
        in_vr = (ctypes.c_uint * len(inputs))(*inputs)
        out_vr = (ctypes.c_uint * len(outputs))(*outputs)
        n_in, n_out = len(inputs), len(outputs)
        in_rows = [(ctypes.c_double * n_in)(*row) for row in rows]
        out = (ctypes.c_double * n_out)()
        out_view = np.frombuffer(out, dtype=np.float64)
        step_c = ctypes.c_double(step)
        t_c = [ctypes.c_double(float(t)) for t in times]
        clock = time.perf_counter
        in_do_step = 0.0
        start = clock()
        for k in range(len(values)):
            if set_real(c, in_vr, n_in, in_rows[k]) != 0:
                raise RuntimeError(f"fmi2SetReal failed at step {k}")
            t0 = clock()
            status = do_step(c, t_c[k], step_c, 1)
            in_do_step += clock() - t0
            if status != 0:
                raise RuntimeError(f"fmi2DoStep returned {status} at step {k}")
            if get_real(c, out_vr, n_out, out) != 0:
                raise RuntimeError(f"fmi2GetReal failed at step {k}")
            values[k] = out_view
        return clock() - start, in_do_step


def python_side_costs(fmu: Fmu, calls: int = 200_000) -> dict:
    """What one communication step costs the Python master besides fmi2DoStep, call by call
    [µs per call, median of 5 batches of `calls`]: the raw loop's ctypes ``fmi2SetReal`` (5
    inputs) and ``fmi2GetReal`` (14 outputs), its timer pair around doStep, its copy of the
    outputs into the result array; and fmpy's own ``setReal``/``getReal``. Measured on an
    initialised slave between steps (the FMU's own share of a set + get is what the compiled
    master measures: ~0.2 µs per step)."""
    import ctypes

    slave = fmu.slave("bench-calls")
    try:
        inputs, outputs = fmu.inputs, fmu.outputs
        a, w, al, j = excitation(np.zeros(1))
        row = [float(a[0]), float(w[0]), float(al[0]), float(j[0]), OIL_TEMPERATURE]
        slave.setReal(inputs, row)
        slave.exitInitializationMode()
        functions = slave._functions  # the ctypes functions fmpy loaded (fmpy 0.3)
        set_real, get_real = functions["fmi2SetReal"], functions["fmi2GetReal"]
        c = slave.component
        in_vr = (ctypes.c_uint * len(inputs))(*inputs)
        out_vr = (ctypes.c_uint * len(outputs))(*outputs)
        n_in, n_out = len(inputs), len(outputs)
        in_row = (ctypes.c_double * n_in)(*row)
        out = (ctypes.c_double * n_out)()
        out_view = np.frombuffer(out, dtype=np.float64)
        values = np.empty((calls, n_out))
        clock = time.perf_counter

        def raw_set():
            for _ in range(calls):
                set_real(c, in_vr, n_in, in_row)

        def raw_get():
            for _ in range(calls):
                get_real(c, out_vr, n_out, out)

        def timer_pair():
            for _ in range(calls):
                t0 = clock()
                _ = clock() - t0

        def copy_row():
            for k in range(calls):
                values[k] = out_view

        def empty_loop():
            for _ in range(calls):
                pass

        def fmpy_set():
            for _ in range(calls // 10):
                slave.setReal(inputs, row)

        def fmpy_get():
            for _ in range(calls // 10):
                slave.getReal(outputs)

        def per_call(f, n=calls):
            batches = []
            for _ in range(5):
                start = clock()
                f()
                batches.append((clock() - start) / n * 1e6)
            return statistics.median(batches)

        loop = per_call(empty_loop)
        costs = {
            "empty_loop_iteration_us": loop,
            "raw_set_real_us": per_call(raw_set) - loop,
            "raw_get_real_us": per_call(raw_get) - loop,
            "timer_pair_us": per_call(timer_pair) - loop,
            "copy_outputs_us": per_call(copy_row) - loop,
            "fmpy_set_real_us": per_call(fmpy_set, calls // 10) - loop,
            "fmpy_get_real_us": per_call(fmpy_get, calls // 10) - loop,
        }
        costs["raw_step_overhead_us"] = (costs["raw_set_real_us"] + costs["raw_get_real_us"]
                                         + costs["timer_pair_us"] + costs["copy_outputs_us"]
                                         + loop)
        return costs
    finally:
        try:
            slave.terminate()
        finally:
            slave.freeInstance()


def reference_run(fmu: "Fmu", settle: float, window: float,
                  oil_temperature: float = OIL_TEMPERATURE) -> Run:
    """The converged reference: production mode at REFERENCE_TOLERANCE and REFERENCE_MAX_STEP,
    1e-4 s steps, with the plain trapezoidal rule (no jump correction), so that the default,
    which uses the correction, is checked against a run that does not."""
    return fmu.run(1e-4, settle, window, REFERENCE_TOLERANCE, "reference", "raw",
                   jump_correction=False, max_step=REFERENCE_MAX_STEP,
                   oil_temperature=oil_temperature)


def accuracy(rms, min_film, reference: Run, step: float | None = None) -> tuple[float, float]:
    """Largest relative deviation over the pairs of (RMS acceleration, minimum film) from the
    reference, whose RMS is sampled at the same communication points (every `step`)."""
    ref_rms, ref_min = reference.window(step)
    d_rms = float(np.max(np.abs(np.asarray(rms) / ref_rms - 1.0)))
    d_min = float(np.max(np.abs(np.asarray(min_film) / ref_min - 1.0)))
    return d_rms, d_min


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} CPUs, Python {platform.python_version()}"


def median_run(fmu: Fmu, step: float, settle: float, window: float, repeats: int,
               tolerance: float | None = None, label: str = "",
               loop: str = "fmpy") -> tuple[Run, list[Run]]:
    """`repeats` runs; returns the run with the median wall time and all runs."""
    runs = [fmu.run(step, settle, window, tolerance, label, loop) for _ in range(repeats)]
    ordered = sorted(runs, key=lambda r: r.wall)
    return ordered[len(ordered) // 2], runs


def benchmark(fmu: Fmu, settle: float, window: float, repeats: int,
              steps=(1e-4, 1e-3),
              loops=("fmpy", "raw", "simulate_fmu", "fmpy_builtin")) -> tuple[Run, list[dict]]:
    """The reference and every (step, loop) case; a list of result rows."""
    reference = reference_run(fmu, settle, window)
    results = []
    for step in steps:
        for loop in loops:
            label = f"FMU, step {step:g} s, {loop_name(loop)}"
            run, runs = median_run(fmu, step, settle, window, repeats, label=label, loop=loop)
            rms, min_film = run.window()
            d_rms, d_min = accuracy(rms, min_film, reference, step)
            results.append({
                "case": label,
                "communication_step_s": step,
                "loop": loop,
                "ms_per_simulated_second": run.ms_per_simulated_second,
                "ms_per_simulated_second_all": [r.ms_per_simulated_second for r in runs],
                "ms_in_do_step_per_simulated_second": statistics.median(
                    r.in_do_step / r.simulated * 1e3 for r in runs),
                "outside_do_step_share": statistics.median(r.outside_share for r in runs),
                "max_rel_dev_rms": d_rms,
                "max_rel_dev_min_film": d_min,
            })
    return reference, results


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--fmu", type=Path, default=DEFAULT_FMU)
    p.add_argument("--settle", type=float, default=0.2, help="transient before the window [s]")
    p.add_argument("--window", type=float, default=0.5, help="statistics window [s]")
    p.add_argument("--repeats", type=int, default=5)
    p.add_argument("--json", type=Path, help="also write the results here")
    args = p.parse_args(argv)

    fmu = Fmu(args.fmu)
    reference, results = benchmark(fmu, args.settle, args.window, args.repeats)
    costs = python_side_costs(fmu)
    print(f"# FMU through fmpy: {args.fmu}")
    print(f"# machine: {machine()}")
    print(f"# case: 11-DOF idle, reference transaxle, 810 rpm, 39.4 °C; {args.settle} s "
          f"settle + {args.window} s window; median of {args.repeats} runs; reference = "
          f"production tol {REFERENCE_TOLERANCE:g} m at 1e-4 s steps "
          f"({reference.ms_per_simulated_second:.0f} ms per simulated second)")
    width = max([38] + [len(r["case"]) for r in results])
    print(f"{'case':<{width}} {'ms/sim-s':>9} {'in doStep':>10} {'outside':>8} "
          f"{'max dRMS':>9} {'max dmin h':>10}")
    for r in results:
        print(f"{r['case']:<{width}} {r['ms_per_simulated_second']:>9.1f} "
              f"{r['ms_in_do_step_per_simulated_second']:>10.1f} "
              f"{100 * r['outside_do_step_share']:>7.1f}% "
              f"{100 * r['max_rel_dev_rms']:>8.3f}% {100 * r['max_rel_dev_min_film']:>9.3f}%")
    raw = [r for r in results if r["loop"] == "raw" and r["communication_step_s"] == 1e-4]
    print(f"# Python side of one step, µs per call (raw loop): fmi2SetReal "
          f"{costs['raw_set_real_us']:.2f}, fmi2GetReal {costs['raw_get_real_us']:.2f}, timer "
          f"pair {costs['timer_pair_us']:.2f}, output copy {costs['copy_outputs_us']:.2f}, loop "
          f"{costs['empty_loop_iteration_us']:.2f}: {costs['raw_step_overhead_us']:.2f} per step; "
          f"fmpy's setReal {costs['fmpy_set_real_us']:.2f}, getReal "
          f"{costs['fmpy_get_real_us']:.2f}")
    if raw:
        do_step_us = raw[0]["ms_in_do_step_per_simulated_second"] * 1e-3 / 1e4 * 1e6
        print(f"# at 1e-4 s steps a doStep takes {do_step_us:.2f} µs; under 10 % outside would "
              f"need a doStep of at least {9 * costs['raw_step_overhead_us']:.1f} µs")
    if args.json:
        args.json.write_text(json.dumps({"machine": machine(), "settle_s": args.settle,
                                         "python_side_costs": costs,
                                         "window_s": args.window, "repeats": args.repeats,
                                         "reference_ms_per_simulated_second":
                                             reference.ms_per_simulated_second,
                                         "results": results}, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
