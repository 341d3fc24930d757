"""The verdicts `bash scripts/bench.sh` prints for the targets of issue 5
(`scripts/bench_table.py`, `judge_targets`): each target is judged on the figures of the run,
at the bounds the issue states, and a run that misses any one of them by a little says so.

The inputs are built here by hand at and just beyond each bound (no benchmark runs), in the
formats the benchmark parts write: criterion's medians, `substep_timing`'s line, the JSON of
`accuracy`, `bench_fmu.py`, `fmu_master` and `scipy_peer.py`, and the output of
`cargo test --release --test no_alloc -- --include-ignored --nocapture`.
"""

from __future__ import annotations

import copy
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "scripts"))
import bench_table  # noqa: E402

NO_ALLOC_OUTPUT = """
running 5 tests
test advance_allocates_nothing_after_the_first_call ... ok
test do_step_allocates_nothing ... ok
test linear_cost_and_flat_memory ... spans [10.0] s: CPU time per simulated second (span, the 1 s runs beside it) [(18.76, 19.09)] ms, ratios [0.983]; substeps per s (1 s, spans) [20933.0, 20960.3], evaluations per s [45169.0, 45002.9]; resident memory growth [0] KiB
ok
test linear_cost_up_to_60_s ... spans [10.0, 60.0] s: CPU time per simulated second (span, the 1 s runs beside it) [(18.72, 19.02), (18.6, 18.97)] ms, ratios [0.984, 0.981]; substeps per s (1 s, spans) [20933.0, 20960.3, 20972.4], evaluations per s [45169.0, 45002.9, 44864.8]; resident memory growth [0, 12] KiB
ok
test the_counter_sees_an_allocation ... ok

test result: ok. 5 passed; 0 failed; 0 ignored; 0 measured; 0 filtered out; finished in 3.36s
"""


def fmu_row(loop: str, step: float, share: float) -> dict:
    return {"loop": loop, "communication_step_s": step, "outside_do_step_share": share}


def passing_run() -> dict:
    """A run that meets every target, each figure inside its bound."""
    return {
        "production_settled_ms": 19.9,
        "accuracy_rows": [
            {
                "case": "production (default: tol 1e-9 m, max_step 5e-5 s)",
                "ms_per_simulated_second": 20.0,
                "max_rel_dev_rms": 0.0017,
                "max_rel_dev_min_film": 0.0099,
            },
            {
                "case": "thesis mode, h = 1 µs",
                "ms_per_simulated_second": 150.0,
                "max_rel_dev_rms": 0.0001,
                "max_rel_dev_min_film": 0.0006,
            },
        ],
        "thesis_criterion_ns": 199.0,
        "timing": bench_table.parse_timing(
            "mode=thesis samples=2000 steps=2 min=190.0 p10=192.0 median=200.0 ns/substep "
            "state=1bd7766e726b039a clock=4.05"
        ),
        "fmu": {
            "results": [
                fmu_row("fmpy", 1e-4, 0.099),
                fmu_row("raw", 1e-4, 0.05),
                fmu_row("simulate_fmu", 1e-4, 0.5),
                # The 1e-3 s step is not what the target judges.
                fmu_row("fmpy", 1e-3, 0.5),
            ]
        },
        "master": {"results": [{"step": 1e-4, "outside_do_step_share": 0.08}]},
        "peer": {"ratio": 100.0, "ratio_case": "SciPy peer LSODA, atol 1e-08 m", "equal_or_better_accuracy": True},
        "no_alloc": NO_ALLOC_OUTPUT,
    }


def verdicts(run: dict) -> list[str]:
    return [v for _, _, v in bench_table.judge_targets(**run)]


def test_a_run_inside_every_bound_meets_every_target():
    targets = bench_table.judge_targets(**passing_run())
    assert len(targets) == 6
    assert [v for _, _, v in targets] == ["met"] * 6
    # The figures are the run's own, as printed.
    text = " ".join(figures for _, figures, _ in targets)
    for expected in ("19.9 ms settled", "20.0 ms from initialisation", "criterion median 199 ns",
                     "fmpy loop 9.90 %", "compiled master: 8.00 %", "100×", "ratios 0.984, 0.981",
                     "growth 0, 12 KiB", "3 of 3 tests passed"):
        assert expected in text, expected


def set_path(run: dict, path: tuple, value) -> dict:
    run = copy.deepcopy(run)
    target = run
    for key in path[:-1]:
        target = target[key]
    target[path[-1]] = value
    return run


# Each case: what changes, and which target (index into the six) must then be missed.
JUST_BEYOND = [
    ("production settled 20.1 ms", ("production_settled_ms",), 20.1, 0),
    ("production from initialisation 20.1 ms", ("accuracy_rows", 0, "ms_per_simulated_second"), 20.1, 0),
    ("production minimum films 1.01 % off", ("accuracy_rows", 0, "max_rel_dev_min_film"), 0.0101, 0),
    ("production RMS 1.01 % off", ("accuracy_rows", 0, "max_rel_dev_rms"), 0.0101, 0),
    ("production accuracy NaN", ("accuracy_rows", 0, "max_rel_dev_rms"), float("nan"), 0),
    # NaN times are misses (Python's max(20, nan) is 20: the from-initialisation NaN once
    # passed).
    ("production settled NaN", ("production_settled_ms",), float("nan"), 0),
    ("production from initialisation NaN", ("accuracy_rows", 0, "ms_per_simulated_second"),
     float("nan"), 0),
    ("thesis criterion median 201 ns", ("thesis_criterion_ns",), 201.0, 1),
    ("thesis criterion median NaN (not measured)", ("thesis_criterion_ns",), float("nan"), 1),
    ("thesis short-sample median 201 ns", ("timing", "thesis", "median"), "201.0", 1),
    ("fmpy API share exactly 10 %", ("fmu", "results", 0, "outside_do_step_share"), 0.10, 2),
    ("peer ratio 99×", ("peer", "ratio"), 99.0, 3),
    ("peer less accurate", ("peer", "equal_or_better_accuracy"), False, 3),
]


@pytest.mark.parametrize("what,path,value,missed", JUST_BEYOND, ids=[c[0] for c in JUST_BEYOND])
def test_a_figure_just_beyond_its_bound_misses_that_target_alone(what, path, value, missed):
    result = verdicts(set_path(passing_run(), path, value))
    expected = ["met"] * 6
    expected[missed] = "MISSED"
    assert result == expected, what


@pytest.mark.parametrize(
    "what,old,new,missed",
    [
        ("a 60 s ratio of 1.101", "ratios [0.984, 0.981]", "ratios [0.984, 1.101]", 4),
        ("a 10 s ratio of 0.899", "ratios [0.984, 0.981]", "ratios [0.899, 0.981]", 4),
        # Each within 10 % of the 1 s runs, but 17 % apart from each other.
        ("10 s at 0.92 and 60 s at 1.08", "ratios [0.984, 0.981]", "ratios [0.920, 1.080]", 4),
        ("1 MiB of growth", "growth [0, 12] KiB", "growth [0, 1024] KiB", 4),
        ("no growth printed", "; resident memory growth [0, 12] KiB\nok\ntest the",
         "\nok\ntest the", 4),
        ("the 60 s test not run", "test linear_cost_up_to_60_s ... spans [10.0, 60.0]",
         "test linear_cost_up_to_60_s ... spans [10.0]", 4),
        ("fmi2DoStep allocating", "test do_step_allocates_nothing ... ok",
         "test do_step_allocates_nothing ... FAILED", 5),
        ("the allocator's control not seeing its allocation", "test the_counter_sees_an_allocation ... ok",
         "test the_counter_sees_an_allocation ... FAILED", 5),
    ],
)
def test_the_no_alloc_output_decides_linear_cost_and_allocation(what, old, new, missed):
    run = passing_run()
    assert old in run["no_alloc"], what
    run["no_alloc"] = run["no_alloc"].replace(old, new)
    expected = ["met"] * 6
    expected[missed] = "MISSED"
    assert verdicts(run) == expected, what


def test_the_wall_time_ratios_are_shown_beside_and_not_judged():
    """Since session 35 the linear-cost test also prints the span ratios in wall time, which
    issue 5's wording names; they are shown, while the verdict stays on thread CPU time (the
    guest can be descheduled for longer than 10 % of a span)."""
    run = passing_run()
    run["no_alloc"] = run["no_alloc"].replace(
        "resident memory growth [0, 12] KiB",
        "resident memory growth [0, 12] KiB; the same ratios in wall time (not judged: the guest "
        "can be descheduled) [1.250, 0.990]")
    targets = bench_table.judge_targets(**run)
    _, figures, verdict = targets[4]
    assert "ratios 0.984, 0.981 (wall time, not judged: 1.250, 0.990)" in figures, figures
    assert verdict == "met"


def test_missing_parts_are_misses_not_passes():
    run = passing_run()
    run["no_alloc"] = ""
    run["accuracy_rows"] = [r for r in run["accuracy_rows"] if not r["case"].startswith("production")]
    run["fmu"] = {"results": [r for r in run["fmu"]["results"] if r["loop"] != "fmpy"]}
    result = verdicts(run)
    assert result == ["MISSED", "met", "MISSED", "met", "MISSED", "MISSED"]


def test_the_linear_cost_line_is_read_after_the_test_name():
    ratios, growth = bench_table.parse_linear_cost(NO_ALLOC_OUTPUT)
    assert ratios == [0.984, 0.981]
    assert growth == [0, 12]
    assert bench_table.parse_linear_cost("test result: ok.") is None


def test_the_thesis_row_gives_the_step_in_cycles_at_the_measured_clock():
    # By hand, with a clock that gives whole numbers: 190 ns × 4.0 GHz = 760 cycles, and the
    # 200 ns target is 800 cycles at 4.0 GHz.
    run = passing_run()
    run["timing"] = bench_table.parse_timing(
        "mode=thesis samples=2000 steps=2 min=190.0 p10=192.0 median=200.0 ns/substep "
        "state=1bd7766e726b039a clock=4.00"
    )
    rows = bench_table.judge_targets(**run)
    thesis = next(r for r in rows if r[0].startswith("thesis"))
    assert "min 760 cycles; 200 ns is 800 cycles at this clock" in thesis[1], thesis[1]
    assert thesis[2] == "met"
    # Without a usable clock the cycles are left out, and the verdict is unchanged.
    run["timing"]["thesis"]["clock"] = "nan"
    thesis = next(r for r in bench_table.judge_targets(**run) if r[0].startswith("thesis"))
    assert "cycles" not in thesis[1] and thesis[2] == "met"


def production_run() -> dict:
    """A passing run with criterion's production substep at 1 000 ns, 20 000 substeps per
    simulated second and the short samples' clock at 4.00 GHz."""
    run = passing_run()
    run["production_substep_ns"] = 1000.0
    run["accuracy_rows"][0]["substeps_per_simulated_second"] = 20000
    run["timing"].update(
        bench_table.parse_timing(
            "mode=production samples=2000 steps=2 min=800.0 p10=810.0 median=820.0 ns/substep "
            "state=85619be0406794e7 clock=4.00"
        )
    )
    return run


def production_figures(run: dict) -> tuple[str, str]:
    """The production target's figures and verdict."""
    row = next(r for r in bench_table.judge_targets(**run) if r[0].startswith("production"))
    return row[1], row[2]


def test_the_production_row_gives_the_substep_in_cycles_and_what_20_ms_allow():
    # By hand: 1 000 ns × 4.0 GHz = 4 000 cycles; 20 ms over 20 000 substeps is 1 000 ns a
    # substep, 4 000 cycles at 4.0 GHz. The verdict stays on the milliseconds.
    run = production_run()
    figures, verdict = production_figures(run)
    assert (
        "criterion substep 1000 ns, 4000 cycles at 4.00 GHz; 20 ms over 20000 substeps is 1000 ns,"
        " 4000 cycles at this clock" in figures
    ), figures
    assert verdict == "met"
    # Without the clock, or without the substep count, the cycles are left out.
    run["timing"]["production"]["clock"] = "nan"
    figures, verdict = production_figures(run)
    assert "cycles" not in figures and verdict == "met"


def test_the_clocks_between_the_parts_are_read_by_label():
    clocks = bench_table.parse_clocks(
        "at=start mode=clock clock=2.94\n"
        "at=after-criterion mode=clock clock=3.06\n"
        "at=after-accuracy mode=clock clock=nan\n"
        "at=after-fmpy mode=clock clock=-1\n"
        "at=after-peer mode=clock clock=x\n"
        "mode=clock clock=4.0\n"
        "garbage\n"
    )
    # NaN, negative, unparsable and unlabelled clocks are left out.
    assert clocks == {"start": 2.94, "after-criterion": 3.06}
    assert bench_table.criterion_clock(clocks) == pytest.approx(3.0)
    assert bench_table.criterion_clock({"start": 2.94}) is None


def test_the_production_cycles_use_the_clock_around_criterion():
    # By hand: the clocks before and after criterion average 2.5 GHz, so 1 000 ns are 2 500
    # cycles, and the 1 000 ns that 20 ms allow over 20 000 substeps are 2 500 cycles; the
    # short samples' 4.0 GHz is not used then.
    run = production_run()
    run["clocks"] = bench_table.parse_clocks(
        "at=start mode=clock clock=2.40\nat=after-criterion mode=clock clock=2.60\n"
    )
    figures, verdict = production_figures(run)
    assert (
        "criterion substep 1000 ns, 2500 cycles at 2.50 GHz around criterion; 20 ms over 20000"
        " substeps is 1000 ns, 2500 cycles at this clock" in figures
    ), figures
    assert verdict == "met"
    # With only one of the two clocks, the short samples' clock as before.
    run["clocks"] = {"start": 2.4}
    figures, _ = production_figures(run)
    assert "4000 cycles at 4.00 GHz;" in figures, figures
