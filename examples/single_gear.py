#!/usr/bin/env python3
"""The single-gear study of thesis section 3.8: the 5th pair alone (model.dof = 1).

The input shaft drives the 5th wheel directly with the idle excitation (810 rpm). Full
factorial: oil 20 / 39.4 / 80 °C × backlash 79 / 158 µm × bore clearance 10 / 35 / 60 µm
(18 runs, as dask tasks). Per run a figure like thesis figures 3.11–3.26: wheel acceleration
spectrum with engine orders, the 5th pair's meshing and rolling frequencies marked, rattle
ratio with the threshold 1, and the drive/coast films. Plus an overview grid of the spectra
(clearance × temperature), single_gear.csv with the metrics of every run and
single_gear_series.npz with the kept time series (keys "<run index>:<output name>").

    python examples/single_gear.py [--quick] [--scheduler tcp://HOST:PORT] [--out DIR]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from idlerattle import report, signals  # noqa: E402
from idlerattle.analysis import DEFAULT_SETTLE_S, RATTLE_THRESHOLD, settled_mask  # noqa: E402
from idlerattle.cases import (  # noqa: E402
    QUICK_SETTLE_S,
    add_solver_arguments,
    durations,
    model_options,
    output_dir,
    pair_frequencies,
)
from idlerattle.plots import WHEEL_SPECTRUM_MAX_HZ, PlotContext, mark_pair, spectrum_axes  # noqa: E402
from idlerattle.run import DEFAULT_OUTPUT_INTERVAL_S, RunSpec  # noqa: E402
from idlerattle.sweep import SweepPoint, add_sweep_arguments, run_sweep  # noqa: E402

PAIR = 5  # the 5th gear (thesis 3.8)
TEMPERATURES = [20.0, 39.4, 80.0]
BACKLASHES_UM = [79.0, 158.0]
CLEARANCES_UM = [10.0, 35.0, 60.0]
QUICK_TEMPERATURES = [20.0, 80.0]
QUICK_BACKLASHES_UM = [158.0]
QUICK_CLEARANCES_UM = [10.0, 60.0]
DEFAULT_DURATION_S = 1.0
QUICK_DURATION_S = 0.4
SPEED_RPM = 810.0
KEEP = (f"wheel[{PAIR}].acceleration", f"mesh[{PAIR}].film_thickness",
        f"mesh[{PAIR}].coast_film_thickness", f"mesh[{PAIR}].rattle_ratio",
        "input_shaft.acceleration")


def point_figure(series, tags, ctx: PlotContext, out: Path) -> Path:
    time = series["time"]
    mask = settled_mask(time, ctx.settle_s)
    t = time[mask]
    fig, (ax_f, ax_r, ax_h) = plt.subplots(3, 1, figsize=(10, 9))
    spectrum_axes(ax_f, t, series[f"wheel[{PAIR}].acceleration"][mask], WHEEL_SPECTRUM_MAX_HZ, "rad/s²")
    mark_pair(ax_f, ctx, PAIR, WHEEL_SPECTRUM_MAX_HZ)
    ax_f.set_title(
        f"Single gear (5th, 1 DOF, {SPEED_RPM:g} rpm) — oil {tags['temperature_c']:g} °C, backlash "
        f"{tags['backlash_um']:g} µm, bore clearance {tags['bore_clearance_um']:g} µm — wheel "
        "acceleration spectrum", fontsize=9)
    ax_r.plot(t, series[f"mesh[{PAIR}].rattle_ratio"][mask], linewidth=0.7)
    ax_r.axhline(RATTLE_THRESHOLD, color="tab:red", linestyle="--", label="rattle threshold RR = 1")
    ax_r.set_ylabel("rattle ratio [–]")
    ax_r.set_xlabel(f"time [s] (first {ctx.settle_s:g} s discarded as settling)")
    ax_r.legend(fontsize=8, loc="upper right")
    ax_r.grid(True, alpha=0.3)
    ax_h.plot(t, series[f"mesh[{PAIR}].film_thickness"][mask] * 1e6, linewidth=0.7, label="drive flank")
    coast = series.get(f"mesh[{PAIR}].coast_film_thickness")
    if coast is not None:
        ax_h.plot(t, coast[mask] * 1e6, linewidth=0.7, label="coast flank")
    ax_h.set_ylabel("film thickness [µm]")
    ax_h.set_xlabel(f"time [s] (first {ctx.settle_s:g} s discarded as settling)")
    ax_h.legend(fontsize=8, loc="upper right")
    ax_h.grid(True, alpha=0.3)
    fig.tight_layout()
    path = out / (f"single_T{tags['temperature_c']:g}_b{tags['backlash_um']:g}_"
                  f"c{tags['bore_clearance_um']:g}.png")
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def overview_figure(result, ctx: PlotContext, temperatures, clearances, out: Path) -> Path:
    fig, axes = plt.subplots(len(clearances), len(temperatures), squeeze=False,
                             figsize=(4.2 * len(temperatures), 3.0 * len(clearances)))
    for index, point in enumerate(result.points):
        series = result.series.get(index)
        tags = point.tags
        if series is None:
            continue
        i = clearances.index(tags["bore_clearance_um"])
        j = temperatures.index(tags["temperature_c"])
        ax = axes[i][j]
        mask = settled_mask(series["time"], ctx.settle_s)
        first = not ax.lines
        color = "tab:blue" if tags["backlash_um"] == min(BACKLASHES_UM) else "tab:orange"
        spectrum_axes(ax, series["time"][mask], series[f"wheel[{PAIR}].acceleration"][mask],
                      WHEEL_SPECTRUM_MAX_HZ, "rad/s²", label=f"backlash {tags['backlash_um']:g} µm",
                      color=color)
        if first:
            mark_pair(ax, ctx, PAIR, WHEEL_SPECTRUM_MAX_HZ, label_orders=False)
        ax.legend(loc="upper right", fontsize=6)
        ax.set_title(f"{tags['temperature_c']:g} °C, clearance {tags['bore_clearance_um']:g} µm",
                     fontsize=8)
    fig.suptitle("Single gear (5th, 1 DOF, 810 rpm): wheel acceleration spectra, bore clearance "
                 "(rows) × oil temperature (columns)", fontsize=10)
    fig.tight_layout()
    path = out / "single_gear_overview.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--quick", action="store_true",
                        help=f"few short runs: {QUICK_TEMPERATURES} °C × {QUICK_BACKLASHES_UM} µm × "
                             f"{QUICK_CLEARANCES_UM} µm, {QUICK_DURATION_S:g} s each")
    parser.add_argument("--duration", type=float, default=None,
                        help=f"simulated time per run [s] (default {DEFAULT_DURATION_S:g})")
    parser.add_argument("--settle", type=float, default=None,
                        help=f"settling time discarded [s] (default {DEFAULT_SETTLE_S:g}; --quick {QUICK_SETTLE_S:g})")
    parser.add_argument("--output-interval", type=float, default=DEFAULT_OUTPUT_INTERVAL_S,
                        help=f"output interval [s] (default {DEFAULT_OUTPUT_INTERVAL_S:g})")
    parser.add_argument("--out", type=Path, default=Path("out/single_gear"),
                        help="output directory (default out/single_gear)")
    parser.add_argument("--fmu", type=Path, default=None, help="the FMU")
    parser.add_argument("--solver", choices=["adaptive", "thesis"], default=None, help="solver.method")
    parser.add_argument("--flank-model", choices=["two_flank", "thesis"], default=None,
                        help="model.flank_model (thesis = the printed single film and squeeze "
                             "sign of section 3.5, for comparison only: at idle it shuts a film "
                             "within about 10 ms)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bar")
    add_solver_arguments(parser)
    add_sweep_arguments(parser)
    args = parser.parse_args(argv)
    duration, settle = durations(args, DEFAULT_DURATION_S, QUICK_DURATION_S)
    temperatures = QUICK_TEMPERATURES if args.quick else TEMPERATURES
    backlashes = QUICK_BACKLASHES_UM if args.quick else BACKLASHES_UM
    clearances = QUICK_CLEARANCES_UM if args.quick else CLEARANCES_UM
    excitation = signals.engine_idle_excitation(SPEED_RPM)
    extra = model_options(args)
    points = []
    for temp in temperatures:
        for backlash in backlashes:
            for clearance in clearances:
                parameters = {"model.dof": 1, "model.single_pair": PAIR,
                              f"mesh[{PAIR}].backlash": backlash * 1e-6,
                              f"mesh[{PAIR}].bore_clearance": clearance * 1e-6, **extra}
                spec = RunSpec(excitation, temp, duration, args.output_interval, parameters,
                               label=f"T={temp:g} b={backlash:g} c={clearance:g}")
                points.append(SweepPoint(spec, {"temperature_c": temp, "backlash_um": backlash,
                                                "bore_clearance_um": clearance}))
    out = output_dir(args.out)
    where = args.scheduler or f"a LocalCluster with {args.workers} workers"
    print(f"single-gear study: {len(points)} runs of {duration:g} s on {where}")
    result = run_sweep(points, fmu=args.fmu, scheduler=args.scheduler, n_workers=args.workers,
                       settle_s=settle, keep=KEEP, progress=not args.no_progress)
    result.rows = [r for r in result.rows if r["pair"] == PAIR]
    table = result.write_csv(out / "single_gear.csv")
    failures = result.write_failures(out / "sweep_failures.csv")
    if result.failures:
        print(result.report_failures(), file=sys.stderr)
    series_file = out / "single_gear_series.npz"
    np.savez_compressed(series_file, **{f"{index}:{name}": values
                                        for index, series in result.series.items()
                                        for name, values in series.items()})
    marks, _, problems = pair_frequencies(None, SPEED_RPM, temperatures[0])
    figures = []
    for index, point in enumerate(points):
        if index in result.series:
            ctx = PlotContext("Single gear", point.spec.oil_temperature_c, settle, out,
                              excitation.marked_frequencies(), marks)
            figures.append(point_figure(result.series[index], point.tags, ctx, out))
    if result.series:
        ctx = PlotContext("Single gear", temperatures[0], settle, out, excitation.marked_frequencies(), marks)
        figures.insert(0, overview_figure(result, ctx, temperatures, clearances, out))
    print(report.format_table(result.rows, (("temperature_c", "T [°C]", "{:g}"),
                                            ("backlash_um", "backlash [µm]", "{:g}"),
                                            ("bore_clearance_um", "clearance [µm]", "{:g}"))))
    notes = [f"5th pair alone (model.dof = 1), {excitation.describe()}",
             f"{len(points)} runs of {duration:g} s ({len(result.failures)} failed) on {where}; "
             f"metrics after {settle:g} s settling"] + [f"note: {p}" for p in problems]
    links = [("single_gear.csv", table.name)] + ([("sweep_failures.csv", failures.name)] if failures else [])
    report.write_figure_page(out / "report.html", "IdleRattle — single-gear study (thesis 3.8)",
                             notes, figures, links)
    print(f"wrote {table}, {len(figures)} figures and {out / 'report.html'}")
    return 0 if result.rows else 1


if __name__ == "__main__":
    sys.exit(main())
