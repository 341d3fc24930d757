"""The benchmark scripts of issue 5 stay runnable, and the SciPy peer agrees with the FMU.

`scripts/scipy_peer.py` is the same 11-DOF model written a second time, from the thesis and
the shared errata rather than from the Rust code (its geometry derived from the TOML, its
initial films by root finding, its right-hand side in NumPy, integrated by LSODA). Two
implementations that solve the same equations converge to the same motion: here the peer
at an absolute tolerance of 1e-9 m must come within 1 % (the accuracy criterion of issue 5)
of the FMU's converged reference (production mode, 1e-11 m, `max_step` 2e-6 s) in every
pair's RMS wheel acceleration and minimum drive film, at three oil temperatures. On the
benchmark's 0.05 s window at 39.4 °C it is 0.17 % and 0.47 % (docs/performance.md); on the
short window here 0.21 % and 0.33 %. That the comparison can fail is checked beside it: the
same peer with the film's viscosity 3 % high puts the minimum films 3.6 % off. The peer is
independent in code, not in the modelling choices: it carries the same departures from the
printed thesis (README), so this checks the implementation of the model, not the model.

The scripts themselves (`bench_fmu.py`, `scipy_peer.py`: what `bash scripts/bench.sh` runs)
are run end to end on a tiny span, so that a change of the FMU's variables or of fmpy that
breaks them shows here and not only when someone benchmarks.
"""

from __future__ import annotations

import itertools
import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import physics_check

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import bench_fmu  # noqa: E402
import scipy_peer  # noqa: E402

SETTLE = 0.01
"""Transient before the statistics window [s] (short: the peer takes ~1 s per 0.03 s)."""
WINDOW = 0.02
"""Statistics window [s]; 0.01 + 0.02 also exercises the span that once ended below the
last communication point (0.01 + 0.02 < 300 · 1e-4 in floating point)."""
PEER_TOLERANCE = 1e-9
"""The peer's absolute tolerance [m of gap], the benchmark's middle one."""
LIMIT = 0.01
"""Largest relative deviation allowed: issue 5's 1 % accuracy criterion."""


@pytest.fixture(scope="module")
def fmu(fmu_path):
    return bench_fmu.Fmu(fmu_path)


@pytest.fixture(scope="module")
def reference(fmu):
    return bench_fmu.reference_run(fmu, SETTLE, WINDOW)


def peer_deviation(temperature: float, reference, viscosity_factor: float = 1.0):
    """(RMS, minimum film) deviation of the SciPy peer at `temperature` [°C] from `reference`;
    `viscosity_factor` scales the film's viscosity (1: the model as specified)."""
    peer = scipy_peer.Gearbox(temperature=temperature)
    peer.eta *= viscosity_factor
    _, rms, min_film, evaluations = scipy_peer.run_peer(
        peer, SETTLE, WINDOW, "LSODA", PEER_TOLERANCE
    )
    assert evaluations > 0
    return bench_fmu.accuracy(rms, min_film, reference)


@pytest.mark.physics
@pytest.mark.parametrize("temperature", [24.2, 39.4, 50.0])
def test_scipy_peer_agrees_with_the_fmu(fmu, reference, cli_path, temperature):
    """At the thesis's vehicle case 2 (24.2 °C), the benchmark case (39.4 °C) and warmer oil
    (50 °C): measured 0.51 / 0.32 %, 0.21 / 0.33 % and 0.15 / 0.54 % (RMS / minimum film)."""
    # The peer's own geometry against `idle-rattle inspect`; raises SystemExit on a mismatch.
    scipy_peer.Gearbox(temperature=temperature).check_against_cli(cli_path)
    if temperature != bench_fmu.OIL_TEMPERATURE:
        reference = bench_fmu.reference_run(fmu, SETTLE, WINDOW, oil_temperature=temperature)
    d_rms, d_min = peer_deviation(temperature, reference)
    physics_check(
        d_rms < LIMIT and d_min < LIMIT,
        f"{temperature} °C: the SciPy peer (LSODA, atol {PEER_TOLERANCE:g} m) differs from the "
        f"FMU's converged reference by {100 * d_rms:.3f} % (RMS wheel acceleration) and "
        f"{100 * d_min:.3f} % (minimum drive film); both must be below {100 * LIMIT:g} %",
    )


@pytest.mark.physics
def test_the_peer_comparison_rejects_a_wrong_viscosity(reference):
    """The control of the test above: the film's viscosity 3 % high (the Petrov drag keeps
    its own) puts the peer's minimum films 3.6 % off (RMS 0.19 %: over so short a window the
    RMS hardly moves)."""
    _, d_min = peer_deviation(bench_fmu.OIL_TEMPERATURE, reference, viscosity_factor=1.03)
    physics_check(
        d_min > LIMIT,
        f"with the film viscosity 3 % high the peer's minimum films are only "
        f"{100 * d_min:.3f} % off: the comparison could not tell a wrong model",
    )


def test_bench_fmu_script_runs_end_to_end(fmu_path, tmp_path, capsys):
    out = tmp_path / "fmu.json"
    status = bench_fmu.main(
        ["--fmu", str(fmu_path), "--settle", str(SETTLE), "--window", str(WINDOW),
         "--repeats", "1", "--json", str(out)]
    )
    assert status == 0
    result = json.loads(out.read_text())
    printed = capsys.readouterr().out
    assert "under 10 % outside would need a doStep" in printed, printed
    rows = result["results"]
    # The four loops (fmpy API, preallocated ctypes, fmpy.simulate_fmu, fmpy API with the
    # built-in excitation) at both steps.
    assert {(r["loop"], r["communication_step_s"]) for r in rows} == {
        (loop, step)
        for loop in ("fmpy", "raw", "simulate_fmu", "fmpy_builtin")
        for step in (1e-4, 1e-3)
    }, rows
    for r in rows:
        assert r["ms_per_simulated_second"] > 0, r
        assert 0 < r["outside_do_step_share"] < 1, r
        # The defaults against the converged reference: the 1 % of issue 5 at 1e-4 s. At
        # 1e-3 s the inputs are held ten times longer, a different excitation from the
        # reference's, and the RMS is sampled at ten times fewer points (1.26 % off on the
        # benchmark's window, 3.2 % on this one), so there only a bound that catches a
        # broken run (a wrong variable read, NaN).
        bound = LIMIT if r["communication_step_s"] == 1e-4 else 0.10
        assert r["max_rel_dev_rms"] < bound and r["max_rel_dev_min_film"] < bound, r
    costs = result["python_side_costs"]
    assert costs["raw_step_overhead_us"] > 0 and costs["raw_set_real_us"] > 0, costs


def test_the_benchmarks_extraction_directory_is_gone_when_the_process_ends(fmu_path, tmp_path):
    """bench_fmu.Fmu extracts the FMU once per process (scipy_peer.py and bench_fmu.py each
    make one); the directory is removed when the process ends. Before session 31 each run
    left a 4 MB directory in the temporary directory, and so did every importer test's fmpy
    half (tests/python/test_robustness.py --drive, checked below)."""
    script = ("import sys; sys.path.insert(0, sys.argv[1]); import bench_fmu; "
              "fmu = bench_fmu.Fmu(sys.argv[2]); fmu.run(1e-4, 0.0, 1e-3, label='leak'); "
              "print(fmu.unzipdir)")
    done = subprocess.run([sys.executable, "-c", script, str(ROOT / "scripts"), str(fmu_path)],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-3000:]
    unzipdir = Path(done.stdout.strip().splitlines()[-1])
    assert unzipdir.name.startswith("idlerattle-bench-"), unzipdir
    assert not unzipdir.exists(), f"{unzipdir} left behind"

    # The robustness tests' fmpy driver, one row of inputs and one step, in its own temporary
    # directory so that what it leaves there can be listed.
    inputs = tmp_path / "in.csv"
    inputs.write_text("time,input_shaft.angle,input_shaft.speed,input_shaft.acceleration,"
                      "oil_temperature\n0.0,0.0,84.823,0.0,39.4\n1e-4,0.0084823,84.823,0.0,39.4\n")
    own_tmp = tmp_path / "tmp"
    own_tmp.mkdir()
    env = dict(os.environ, TMPDIR=str(own_tmp))
    done = subprocess.run([sys.executable, str(ROOT / "tests" / "python" / "test_robustness.py"),
                           "--drive", str(fmu_path), str(inputs), str(tmp_path / "out.csv")],
                          capture_output=True, text=True, timeout=300, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    assert len((tmp_path / "out.csv").read_text().splitlines()) == 3
    assert list(own_tmp.iterdir()) == [], list(own_tmp.iterdir())


def test_the_simulate_fmu_loop_drives_the_fmu_as_the_others_do(fmu):
    """fmpy.simulate_fmu with the benchmark's input table and start values gives the raw
    loop's outputs bit for bit (the same inputs at the same times, the same parameters), and
    a parameter given as a start value does reach the FMU (a tighter tolerance changes them)."""
    import numpy as np

    runs = {(loop, tol): fmu.run(1e-4, SETTLE, WINDOW, tolerance=tol, loop=loop)
            for loop in ("raw", "simulate_fmu") for tol in (None, 1e-10)}
    for tol in (None, 1e-10):
        raw, sim = runs[("raw", tol)], runs[("simulate_fmu", tol)]
        assert sim.acceleration.shape == raw.acceleration.shape == (300, 7)
        assert np.array_equal(sim.acceleration, raw.acceleration), tol
        assert np.array_equal(sim.min_film, raw.min_film), tol
        assert 0 < sim.in_do_step < sim.wall
    assert not np.array_equal(runs[("simulate_fmu", None)].acceleration,
                              runs[("simulate_fmu", 1e-10)].acceleration)


def test_the_builtin_excitation_loop_runs_what_the_input_loops_run(fmu):
    """The loop with the FMU's built-in excitation (no setReal per step) gives the fmpy loop's
    outputs bit for bit at 1e-4 s (the excitation inside the FMU is the one the benchmark
    gives as inputs), while the parameter does reach the FMU: with `excitation.enabled` and
    the parameter off the same loop runs on the inputs of t = 0 held (the control)."""
    import numpy as np

    fmpy_run = fmu.run(1e-4, SETTLE, WINDOW, loop="fmpy")
    builtin = fmu.run(1e-4, SETTLE, WINDOW, loop="fmpy_builtin")
    assert builtin.acceleration.shape == fmpy_run.acceleration.shape == (300, 7)
    assert np.array_equal(builtin.acceleration, fmpy_run.acceleration)
    assert np.array_equal(builtin.min_film, fmpy_run.min_film)
    assert 0 < builtin.in_do_step < builtin.wall
    # Control: the same loop with the parameter off never sets the inputs after
    # initialisation, so the FMU takes the angle as unconnected and integrates it from the
    # speed, acceleration and jerk of t = 0 held (its warning says so): another motion.
    held = fmu.run(1e-4, SETTLE, WINDOW, loop="fmpy_builtin", builtin_excitation=False)
    assert not np.allclose(held.acceleration, fmpy_run.acceleration)


def test_scipy_peer_script_runs_end_to_end(fmu_path, cli_path, tmp_path, capsys):
    out = tmp_path / "peer.json"
    status = scipy_peer.main(
        ["--fmu", str(fmu_path), "--cli", str(cli_path), "--settle", str(SETTLE),
         "--window", str(WINDOW), "--tolerances", "1e-8", "--repeats", "1", "--peer-repeats",
         "2", "--json", str(out)]
    )
    assert status == 0
    result = json.loads(out.read_text())
    printed = capsys.readouterr().out
    assert "FMU / peer speed ratio" in printed, printed
    assert "not built: geometry not cross-checked" not in printed, printed
    assert [r["case"] for r in result["rows"]] == [
        "FMU production (defaults), 1e-4 s, raw loop",
        "SciPy peer LSODA, atol 1e-08 m",
    ]
    assert result["ratio"] > 0 and result["ratio_case"] == "SciPy peer LSODA, atol 1e-08 m"
    # The FMU ran once before the first peer run and once after each of the two; each peer
    # run is set against the two FMU runs around it, and the ratio is the median (here the
    # mean) of the two runs' ratios, the peer's wall time the median of its two runs.
    fmu_row, peer_row = result["rows"]
    assert len(fmu_row["wall_s_all"]) == 3 and fmu_row["wall_s"] in fmu_row["wall_s_all"]
    assert sorted(fmu_row["wall_s_all"]) == fmu_row["wall_s_all"]  # sorted: order is lost
    walls, besides = peer_row["wall_s_runs"], peer_row["fmu_wall_s_beside_runs"]
    assert len(walls) == len(besides) == len(peer_row["ratios"]) == 2
    # Each the mean of two different FMU runs, the two pairs sharing one run (the one between
    # the peer runs): three distinct runs in all.
    means = {pair: (fmu_row["wall_s_all"][pair[0]] + fmu_row["wall_s_all"][pair[1]]) / 2
             for pair in itertools.combinations(range(3), 2)}
    found = [[pair for pair, mean in means.items() if mean == b] for b in besides]
    assert any(len(set(p) | set(q)) == 3 for p in found[0] for q in found[1]), (
        besides, fmu_row["wall_s_all"])
    assert peer_row["ratios"] == pytest.approx([w / b for w, b in zip(walls, besides)])
    assert result["ratio"] == pytest.approx(sum(peer_row["ratios"]) / 2)
    assert peer_row["wall_s"] == pytest.approx(sum(walls) / 2)


def _peer_row(label: str, rms: float, film: float, wall: float) -> dict:
    return {"case": label, "max_rel_dev_rms": rms, "max_rel_dev_min_film": film, "wall_s": wall,
            "ratio": wall / 0.005}


def test_the_peer_of_the_headline_ratio_is_chosen_by_worst_case_accuracy():
    """The rule of issue 5's "equal or better accuracy", worked by hand on session 34's
    figures: the FMU is 0.16 % (RMS) / 0.98 % (films) off, so its worse deviation is 0.98 %.
    The 1e-8 m peer's worse one is 0.77 % (≤ 0.98 %: qualifies, and it is the fastest that
    does); the 1e-7 m peer's 1.2 % does not, though it is faster."""
    fmu = (0.0016, 0.0098)
    peers = [_peer_row("1e-7", 0.012, 0.009, 0.2), _peer_row("1e-8", 0.0057, 0.0077, 0.6),
             _peer_row("1e-10", 0.0006, 0.0042, 3.9)]
    chosen, good = scipy_peer.choose_peer(fmu, peers)
    assert (chosen["case"], good) == ("1e-8", True)
    # With no peer as accurate, the most accurate one, flagged.
    chosen, good = scipy_peer.choose_peer((0.0001, 0.0002), peers)
    assert (chosen["case"], good) == ("1e-10", False)
    # Equal counts as good enough.
    chosen, good = scipy_peer.choose_peer((0.0077, 0.0), peers)
    assert (chosen["case"], good) == ("1e-8", True)


def test_the_fmpy_loops_time_the_c_call_alone():
    """`TimedCFunction` adds up the time inside the function fmpy calls and nothing of fmpy's
    wrapper around it: a stand-in slave whose C function takes 20 ms and whose Python wrapper
    spends 30 ms more is timed at about 20 ms a call (before session 35 the fmpy loops timed
    the wrapper too), and uninstalling puts the function back."""
    import time

    def c_function(*args):
        time.sleep(0.020)
        return 0

    c_function.argtypes, c_function.restype = [], int

    class Slave:
        def __init__(self):
            self._functions = {"fmi2DoStep": c_function}

        def doStep(self):  # fmpy's doStep → _call: look the function up, call, check
            time.sleep(0.030)
            return self._functions["fmi2DoStep"]()

    slave = Slave()
    timed = bench_fmu.TimedCFunction.install(slave, "fmi2DoStep")
    start = time.perf_counter()
    for _ in range(3):
        assert slave.doStep() == 0
    total = time.perf_counter() - start
    assert 0.060 <= timed.seconds < 0.5 * total, (timed.seconds, total)
    timed.uninstall()
    assert slave._functions["fmi2DoStep"] is c_function


def test_a_nan_deviation_never_counts_as_accurate():
    """NaN in either metric is infinitely far off: a peer with a NaN film deviation does not
    qualify however fast (Python's max(0.001, nan) is 0.001: it once did), and an FMU with a
    NaN is matched by no peer."""
    nan = float("nan")
    peers = [_peer_row("nan film", 0.001, nan, 0.1), _peer_row("1e-8", 0.0057, 0.0077, 0.6)]
    chosen, good = scipy_peer.choose_peer((0.0016, 0.0098), peers)
    assert (chosen["case"], good) == ("1e-8", True)
    chosen, good = scipy_peer.choose_peer((0.0016, nan), peers)
    assert good is False
