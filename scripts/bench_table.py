"""The table of `bash scripts/bench.sh`, and the targets of issue 5 judged on that one run.

Use: `bench_table.py OUT CRITERION_DIR`, where OUT is bench.sh's result directory
(`target/bench`: machine.txt, clocks.txt, substep_timing.txt, accuracy.json, fmu.json,
fmu_master.json, peer.json, no_alloc.txt) and CRITERION_DIR criterion's (`target/criterion`).

The verdicts (`judge_targets`) read only this run's figures, so a run on a slow or busy host
says "MISSED" where an earlier run said "met": the README's Performance section keeps every
session's runs side by side.
"""

from __future__ import annotations

import json
import math
import re
import sys
from pathlib import Path

from bench_fmu import loop_name

PRODUCTION_MS_PER_SIMULATED_SECOND = 20.0
"""Issue 5: production mode at most 20 ms of wall time per simulated second …"""
ACCURACY = 0.01
"""… with RMS accelerations and minimum films within 1 % of the reference."""
THESIS_NS_PER_SUBSTEP = 200.0
"""Thesis mode at 1 µs: at most 200 ns per substep."""
OUTSIDE_DO_STEP_SHARE = 0.10
"""Through fmpy at a 1e-4 s communication step: under 10 % of the time outside fmi2DoStep."""
PEER_RATIO = 100.0
"""At least 100× faster than the SciPy peer at equal or better accuracy."""
LINEAR_COST = 0.10
"""Wall time per simulated second of 10 s and 60 s runs within 10 % of that of 1 s runs."""
FLAT_MEMORY_KIB = 1024
"""Resident memory growth of a long run below 1 MiB (as `tests/no_alloc.rs` asserts)."""
ALLOCATION_TESTS = (
    "advance_allocates_nothing_after_the_first_call",
    "do_step_allocates_nothing",
    "the_counter_sees_an_allocation",
)
"""The counting allocator's tests in `tests/no_alloc.rs` (the last: the control that must see
an allocation)."""


def pct(x: float) -> str:
    return f"{100 * x:.2f} %"


def deviations(row: dict) -> str:
    """A row's accuracy as printed: its RMS and minimum-film deviations from the reference."""
    return f"ΔRMS {pct(row['max_rel_dev_rms'])}, Δmin h {pct(row['max_rel_dev_min_film'])}"


def verdict(ok: bool) -> str:
    return "met" if ok else "MISSED"


def worst_deviation(row: dict) -> float:
    """The larger of a row's RMS and minimum-film deviations (∞ if either is NaN: a miss)."""
    rms, film = row["max_rel_dev_rms"], row["max_rel_dev_min_film"]
    return math.inf if math.isnan(rms) or math.isnan(film) else max(rms, film)


def key_values(line: str) -> dict[str, str]:
    """The `key=value` words of a line of substep_timing.txt or clocks.txt."""
    return dict(f.split("=", 1) for f in line.split() if "=" in f)


def usable_clock(value: str) -> float | None:
    """A clock [GHz] as written, or None where it cannot be used (unparsable, NaN, not
    positive)."""
    try:
        clock = float(value)
    except ValueError:
        return None
    return clock if math.isfinite(clock) and clock > 0.0 else None


def parse_timing(text: str) -> dict[str, dict[str, str]]:
    """substep_timing.txt: one `key=value …` line per mode."""
    timing = {}
    for line in text.splitlines():
        fields = key_values(line)
        if "mode" in fields:
            timing[fields["mode"]] = fields
    return timing


def within_each_other(values: list[float], fraction: float) -> bool:
    """Whether every value is within ``fraction`` of every other (largest / smallest − 1 below
    it; NaN or a value ≤ 0 is not): issue 5's "within 10 % of each other" for the cost per
    simulated second of the 1, 10 and 60 s runs (the 1 s runs as 1)."""
    if not values or not all(math.isfinite(v) and v > 0 for v in values):
        return False
    return max(values) / min(values) - 1.0 < fraction


def parse_linear_cost(no_alloc: str) -> tuple[list[float], list[int]] | None:
    """The ratios and resident-memory growths [KiB] of the 10 s and 60 s spans from the
    output of `cargo test --release --test no_alloc -- --include-ignored --nocapture` (the
    test's own `test … ...` may precede the line: its output is not captured)."""
    lines = [l[l.index("spans [10.0, 60.0]"):] for l in no_alloc.splitlines() if "spans [10.0, 60.0]" in l]
    if not lines:
        return None
    line = lines[-1]
    ratios = [float(x) for x in re.search(r"ratios \[([^\]]*)\]", line).group(1).split(",")]
    growth = re.search(r"resident memory growth \[([^\]]*)\] KiB", line)
    growth_kib = [int(x) for x in growth.group(1).split(",")] if growth else []
    return ratios, growth_kib


def parse_linear_wall_ratios(no_alloc: str) -> list[float] | None:
    """The 10 s and 60 s spans' ratios in wall time (since session 35; shown beside the thread
    CPU time ratios the target is judged on), or None when the output has none."""
    lines = [l for l in no_alloc.splitlines() if "spans [10.0, 60.0]" in l]
    found = re.search(r"in wall time[^\[]*\[([^\]]*)\]", lines[-1]) if lines else None
    return [float(x) for x in found.group(1).split(",")] if found else None


def measured_clock(timing: dict[str, dict[str, str]], mode: str) -> float | None:
    """The core clock [GHz] `substep_timing` measured in `mode`, or None where it gave none
    that can be used (missing, NaN, not positive)."""
    return usable_clock(timing.get(mode, {}).get("clock", "nan"))


def parse_clocks(text: str) -> dict[str, float]:
    """clocks.txt: the core clock [GHz] bench.sh measured at each boundary between its parts,
    one `at=LABEL mode=clock clock=GHz` line each, by label in the order measured; a clock that
    is missing, NaN or not positive is left out."""
    clocks = {}
    for line in text.splitlines():
        fields = key_values(line)
        clock = usable_clock(fields.get("clock", "nan"))
        if "at" in fields and clock:
            clocks[fields["at"]] = clock
    return clocks


def criterion_clock(clocks: dict[str, float]) -> float | None:
    """The clock criterion ran at: the mean of those measured just before and just after it
    (None without both)."""
    if "start" in clocks and "after-criterion" in clocks:
        return 0.5 * (clocks["start"] + clocks["after-criterion"])
    return None


def judge_targets(
    *,
    production_settled_ms: float,
    accuracy_rows: list[dict],
    production_substep_ns: float = math.nan,
    thesis_criterion_ns: float,
    timing: dict[str, dict[str, str]],
    fmu: dict,
    master: dict,
    peer: dict,
    no_alloc: str,
    clocks: dict[str, float] | None = None,
) -> list[tuple[str, str, str]]:
    """(target, this run's figures, "met" / "MISSED") for each target of issue 5. `clocks`
    (clocks.txt, `parse_clocks`): the clocks around the parts, for the cycles beside
    criterion's production substep; without them, the short samples' clock."""
    targets = []
    production = next((r for r in accuracy_rows if r["case"].startswith("production (default")), None)
    if production:
        from_init = production["ms_per_simulated_second"]
        ok = (
            all(math.isfinite(x) and x <= PRODUCTION_MS_PER_SIMULATED_SECOND
                for x in (production_settled_ms, from_init))
            and worst_deviation(production) <= ACCURACY
        )
        figures = (
            f"{production_settled_ms:.1f} ms settled, {from_init:.1f} ms from initialisation; "
            + deviations(production)
        )
        # The substep in core cycles at the clock measured around criterion (else at the short
        # samples'), beside what the 20 ms allow per substep at this run's substeps per
        # simulated second: whether a host meets the target is then a matter of its clock,
        # which the figures show.
        around = criterion_clock(clocks or {})
        clock = around or measured_clock(timing, "production")
        substeps = float(production.get("substeps_per_simulated_second", math.nan))
        if clock and math.isfinite(production_substep_ns) and substeps > 0.0:
            allowed_ns = PRODUCTION_MS_PER_SIMULATED_SECOND * 1e6 / substeps
            where = " around criterion" if around else ""
            figures += (
                f" (criterion substep {production_substep_ns:.0f} ns, {production_substep_ns * clock:.0f}"
                f" cycles at {clock:.2f} GHz{where}; 20 ms over {substeps:.0f} substeps is {allowed_ns:.0f} ns,"
                f" {allowed_ns * clock:.0f} cycles at this clock)"
            )
    else:
        ok, figures = False, "not measured (no production row in accuracy.json)"
    targets.append(
        ("production ≤ 20 ms per simulated second, RMS and minimum films within 1 %", figures, verdict(ok))
    )

    # Medians, as the issue asks: criterion's and that of the short samples; both must pass.
    medians = [thesis_criterion_ns]
    figures = f"criterion median {thesis_criterion_ns:.0f} ns"
    t = timing.get("thesis")
    if t:
        medians.append(float(t["median"]))
        figures += (
            f"; short samples min / median {float(t['min']):.0f} / {float(t['median']):.0f} ns"
            f" at {t['clock']} GHz"
        )
        # The same in core cycles (the clock is `substep_timing`'s chain of dependent
        # additions, one a cycle), which compares hosts and runs at different clocks; the
        # verdict stays on the nanoseconds the issue states.
        clock = measured_clock(timing, "thesis")
        if clock:
            figures += (
                f" (min {float(t['min']) * clock:.0f} cycles; 200 ns is"
                f" {THESIS_NS_PER_SUBSTEP * clock:.0f} cycles at this clock)"
            )
    ok = all(m <= THESIS_NS_PER_SUBSTEP for m in medians)  # NaN: a miss
    targets.append(("thesis mode at 1 µs ≤ 200 ns per substep", figures, verdict(ok)))

    fine = [r for r in fmu["results"] if abs(r["communication_step_s"] - 1e-4) < 1e-12]
    by_loop = {r["loop"]: r["outside_do_step_share"] for r in fine}
    figures = ", ".join(f"{loop_name(loop)} {pct(share)}" for loop, share in by_loop.items()) or "not measured"
    fine_master = [r for r in master["results"] if abs(r["step"] - 1e-4) < 1e-12]
    if fine_master:
        figures += f" (compiled master: {pct(fine_master[0]['outside_do_step_share'])})"
    # Judged on fmpy's own API (FMU2Slave.setReal / doStep / getReal), what an fmpy user runs.
    ok = by_loop.get("fmpy", math.inf) < OUTSIDE_DO_STEP_SHARE
    targets.append(
        ("through fmpy at 1e-4 s, under 10 % of the time outside fmi2DoStep (fmpy's API)", figures, verdict(ok))
    )

    ok = peer["ratio"] >= PEER_RATIO and bool(peer["equal_or_better_accuracy"])
    figures = f"{peer['ratio']:.0f}× ({peer['ratio_case']}" + (
        ")" if peer["equal_or_better_accuracy"] else "; the peer NOT as accurate)"
    )
    targets.append(("≥ 100× the SciPy peer at equal or better (worst-case) accuracy, one run",
                    figures, verdict(ok)))

    linear = parse_linear_cost(no_alloc)
    if linear:
        ratios, growth_kib = linear
        ok = (
            len(growth_kib) == len(ratios)
            and within_each_other([1.0, *ratios], LINEAR_COST)
            and all(g < FLAT_MEMORY_KIB for g in growth_kib)
        )
        figures = "ratios " + ", ".join(f"{r:.3f}" for r in ratios)
        wall = parse_linear_wall_ratios(no_alloc)
        if wall:
            figures += " (wall time, not judged: " + ", ".join(f"{r:.3f}" for r in wall) + ")"
        figures += "; resident memory growth " + (", ".join(str(g) for g in growth_kib) or "?") + " KiB"
    else:
        ok, figures = False, "not measured (see no_alloc.txt)"
    targets.append(
        ("cost linear in simulated time (1, 10 and 60 s within 10 % of each other), flat memory", figures, verdict(ok))
    )

    passed = [name for name in ALLOCATION_TESTS if f"test {name} ... ok" in no_alloc]
    targets.append(
        (
            "no heap allocation inside fmi2DoStep (counting allocator; its control must see one)",
            f"{len(passed)} of {len(ALLOCATION_TESTS)} tests passed",
            verdict(len(passed) == len(ALLOCATION_TESTS)),
        )
    )
    return targets


def print_table(head: tuple[str, ...], rows: list[tuple[str, ...]]) -> None:
    w = [max([len(h)] + [len(r[i]) for r in rows]) for i, h in enumerate(head)]
    print("| " + " | ".join(h.ljust(n) for h, n in zip(head, w)) + " |")
    print("|" + "|".join("-" * (n + 2) for n in w) + "|")
    for r in rows:
        print("| " + " | ".join(c.ljust(n) for c, n in zip(r, w)) + " |")


def main(out: Path, criterion: Path) -> None:
    def crit(name):
        """Median [ns] of a criterion benchmark, e.g. 'evaluate/force_only_11dof'."""
        try:
            est = json.loads((criterion / name / "new" / "estimates.json").read_text())
            return est["median"]["point_estimate"]
        except (OSError, KeyError, ValueError):
            return float("nan")

    fmu = json.loads((out / "fmu.json").read_text())
    master = json.loads((out / "fmu_master.json").read_text())
    peer = json.loads((out / "peer.json").read_text())
    accuracy_rows = json.loads((out / "accuracy.json").read_text())
    timing_file = out / "substep_timing.txt"
    timing = parse_timing(timing_file.read_text()) if timing_file.exists() else {}
    no_alloc_file = out / "no_alloc.txt"
    no_alloc = no_alloc_file.read_text() if no_alloc_file.exists() else ""
    clocks_file = out / "clocks.txt"
    clocks = parse_clocks(clocks_file.read_text()) if clocks_file.exists() else {}

    def mode_accuracy(prefix):
        """The accuracy bench's deviations of the same configuration (criterion times it
        settled; the accuracy bench runs it in this same bench.sh run)."""
        for r in accuracy_rows:
            if r["case"].startswith(prefix):
                return (f"{deviations(r)} "
                        "(same configuration, accuracy bench)")
        return "accuracy: see the accuracy bench"

    production_accuracy = mode_accuracy("production (default")
    thesis_accuracy = mode_accuracy("thesis mode, h = 1 µs")
    rows = []
    if clocks:
        rows.append(("Core clock under load at the start and after each part",
                     ", ".join(f"{label} {clock:.2f}" for label, clock in clocks.items()) + " GHz",
                     "a chain of dependent additions, one a cycle",
                     "cargo bench --bench substep_timing -- clock"))
    rows.append(("One force + Jacobian evaluation, 11 DOF", f"{crit('evaluate/force_and_jacobian_11dof'):.0f} ns", "", "cargo bench --bench hot_path"))
    rows.append(("One force evaluation, 11 DOF", f"{crit('evaluate/force_only_11dof'):.0f} ns", "", "cargo bench --bench hot_path"))
    rows.append(("One force evaluation at the same time (Newton iterate)", f"{crit('evaluate/force_only_11dof_same_time'):.0f} ns", "", "cargo bench --bench hot_path"))
    rows.append(("One substep, production mode", f"{crit('substep/production'):.0f} ns", production_accuracy, "cargo bench --bench hot_path"))
    rows.append(("One substep, thesis mode (1 µs)", f"{crit('substep/thesis_1us'):.0f} ns", "target ≤ 200 ns; " + thesis_accuracy, "cargo bench --bench hot_path"))
    for mode, label, acc in (("production", "production mode", production_accuracy),
                             ("thesis", "thesis mode (1 µs)", thesis_accuracy)):
        t = timing.get(mode)
        if t:
            rows.append((f"One substep, {label}, {t['samples']} short samples: min / 10th percentile / median",
                         f"{float(t['min']):.0f} / {float(t['p10']):.0f} / {float(t['median']):.0f} ns",
                         f"core clock under load {t['clock']} GHz; " + acc,
                         "cargo bench --bench substep_timing"))
    rows.append(("Production mode, per simulated second", f"{crit('per_simulated_second/production') / 1e6:.1f} ms", "target ≤ 20 ms; " + production_accuracy, "cargo bench --bench hot_path"))
    rows.append(("Thesis mode 1 µs, per simulated second", f"{crit('per_simulated_second/thesis_1us') / 1e6:.0f} ms", thesis_accuracy, "cargo bench --bench hot_path"))
    for r in accuracy_rows:
        rows.append((f"Library: {r['case']}", f"{r['ms_per_simulated_second']:.1f} ms/s",
                     deviations(r),
                     "cargo bench --bench accuracy"))
    for r in fmu["results"]:
        rows.append((f"FMU via fmpy: {r['case'].removeprefix('FMU, ')}",
                     f"{r['ms_per_simulated_second']:.1f} ms/s",
                     f"outside doStep {pct(r['outside_do_step_share'])}; {deviations(r)}",
                     "scripts/bench_fmu.py"))
    c = fmu.get("python_side_costs")
    if c:
        rows.append(("Python side of one FMU step, raw loop (set + get + timer + copy)",
                     f"{c['raw_step_overhead_us']:.2f} µs",
                     f"ctypes fmi2SetReal {c['raw_set_real_us']:.2f} µs, fmi2GetReal {c['raw_get_real_us']:.2f} µs; fmpy's setReal {c['fmpy_set_real_us']:.2f} µs, getReal {c['fmpy_get_real_us']:.2f} µs",
                     "scripts/bench_fmu.py"))
    for r in master["results"]:
        rows.append((f"FMU via compiled master (fmi crate): {r['step']:g} s steps",
                     f"{r['ms_per_simulated_second']:.1f} ms/s",
                     f"outside doStep {pct(r['outside_do_step_share'])} (setReal+getReal {r['set_get_us']:.2f} µs/step); {deviations(r)}",
                     "cargo bench --bench fmu_master"))
    for r in peer["rows"]:
        spread = ""
        if r.get("wall_s_all"):  # the FMU, run before the first and after every peer run
            spread = (f"; {len(r['wall_s_all'])} runs between the peer's, "
                      f"{min(r['wall_s_all']):.4f}–{max(r['wall_s_all']):.4f} s")
        elif "ratios" in r:  # the median of the peer runs' ratios (session 31 on)
            spread = (f"; {r['ratio']:.0f}× the FMU runs beside it ({r['fmu_wall_s_beside']:.4f} s;"
                      f" median of {len(r['ratios'])} runs' ratios "
                      f"{', '.join(f'{x:.0f}' for x in r['ratios'])})")
        elif "ratio" in r:
            spread = f"; {r['ratio']:.0f}× the FMU runs beside it ({r['fmu_wall_s_beside']:.4f} s)"
        rows.append((f"Peer comparison: {r['case']}", f"{r['wall_s']:.3f} s ({r['ms_per_simulated_second']:.0f} ms/s)",
                     f"{deviations(r)}{spread}",
                     "scripts/scipy_peer.py"))
    rows.append(("FMU / SciPy peer speed ratio", f"{peer['ratio']:.0f}×",
                 ("at equal or better worst-case accuracy" if peer["equal_or_better_accuracy"] else "peer NOT as accurate") + f" ({peer['ratio_case']})",
                 "scripts/scipy_peer.py"))

    print((out / "machine.txt").read_text().strip())
    print(f"FMU/fmpy: {fmu['settle_s']} s settle + {fmu['window_s']} s window, median of {fmu['repeats']}; "
          f"peer: {peer['settle_s']} s + {peer['window_s']} s. Accuracy = largest relative deviation over the "
          "7 pairs from a converged reference (production mode, tolerance 1e-11 m, max_step 2e-6 s).")
    print_table(("quantity", "median", "accuracy / target", "command"), rows)

    targets = judge_targets(
        production_settled_ms=crit("per_simulated_second/production") / 1e6,
        accuracy_rows=accuracy_rows,
        production_substep_ns=crit("substep/production"),
        thesis_criterion_ns=crit("substep/thesis_1us"),
        timing=timing,
        fmu=fmu,
        master=master,
        peer=peer,
        no_alloc=no_alloc,
        clocks=clocks,
    )
    print()
    print("Targets of issue 5, judged on this run alone (the README keeps every session's runs):")
    print_table(("target", "this run", "verdict"), targets)


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit("usage: bench_table.py OUT CRITERION_DIR (bash scripts/bench.sh calls it)")
    main(Path(sys.argv[1]), Path(sys.argv[2]))
