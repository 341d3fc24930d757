#!/usr/bin/env python3
"""Eigen-analysis of the linearised 12-coordinate model (thesis 4.5, figures 6.11 and 6.15).

Natural frequencies as the FMU reports them (calculated parameters eigen.frequency[1..12],
evaluated at the initial operating point: speed and oil temperature), compared with
``idle-rattle inspect`` and with the thesis's values (1st-gear mode ≈ 250 Hz; output-shaft
modes ≈ 1775/1800 Hz and 2016/2139 Hz). Mode shapes, as bar plots over the 12 coordinates,
come from ``idle-rattle modes FILE --json``; when that subcommand is missing they are skipped
with a message.

Writes to --out: natural_frequencies.csv, natural_frequencies.png, mode_shapes.csv
(mass-weighted, √M φ) and mode_shapes.png (when available), report.html.

    python examples/eigen_modes.py [--speed-rpm N] [--temperature C] [--quick] [--out DIR]
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from idlerattle import frequencies, report, signals  # noqa: E402
from idlerattle.cases import output_dir  # noqa: E402
from idlerattle.run import FmuSession, RunFailed, RunSpec  # noqa: E402

#: Thesis values to compare with (section 6.3, figures 6.11 and 6.15).
THESIS_MODES_HZ = [(250.0, "1st gear ≈ 250 Hz"), (1775.0, "shaft 1 x ≈ 1775 Hz"),
                   (1800.0, "shaft 1 y ≈ 1800 Hz"), (2016.0, "shaft 2 ≈ 2016 Hz"),
                   (2139.0, "shaft 2 ≈ 2139 Hz")]


#: Largest relative difference accepted between the FMU's and the CLI's natural frequencies
#: (0.1 %; both come from the same library, eigen::analyse, and agree to their printed digits
#: when the FMU and the CLI are one build). A floor of 0.01 Hz covers the 0 Hz rigid-body mode.
AGREEMENT_RTOL = 1e-3
AGREEMENT_ATOL_HZ = 0.01


def disagreements(fmu_freqs, cli_freqs, source: str = "idle-rattle inspect") -> list[str]:
    """One line per mode whose FMU and CLI frequencies differ by more than
    :data:`AGREEMENT_RTOL` (and per count that differs); empty when they agree."""
    found = []
    if len(fmu_freqs) != len(cli_freqs):
        found.append(f"the FMU reports {len(fmu_freqs)} natural frequencies, `{source}` "
                     f"{len(cli_freqs)}")
    for k, (f, c) in enumerate(zip(fmu_freqs, cli_freqs), start=1):
        if abs(f - c) > max(AGREEMENT_RTOL * max(abs(f), abs(c)), AGREEMENT_ATOL_HZ):
            found.append(f"mode {k}: FMU eigen.frequency[{k}] = {f:.6g} Hz, `{source}` "
                         f"{c:.6g} Hz ({100.0 * (f / c - 1.0) if c else float('inf'):+.3f} %)")
    return found


def disagreement_warning(found: list[str]) -> str:
    return ("WARNING: the FMU and the idle-rattle CLI disagree on the natural frequencies by "
            f"more than {100 * AGREEMENT_RTOL:g} %: " + "; ".join(found) + ". They come from "
            "the same library and must agree: the FMU and the CLI are from different builds "
            "(rebuild both: bash scripts/setup.sh, cargo build --release --bin idle-rattle)")


def fmu_natural_frequencies(fmu, speed_rpm, temperature, transmission) -> list[float]:
    """Initialise the FMU at the operating point and read eigen.frequency[k] (one interval)."""
    parameters = {"transmission_file": str(Path(transmission).resolve())} if transmission else {}
    spec = RunSpec(signals.engine_idle_excitation(speed_rpm, amplitudes={}), temperature,
                   duration_s=1e-4, output_interval_s=1e-4, parameters=parameters,
                   label="eigen")
    with FmuSession(fmu) as session:
        result = session.run(spec, raise_on_failure=True)
    return result.natural_frequencies()


def plot_frequencies(fmu_freqs, cli_freqs, title, out: Path) -> Path:
    fig, ax = plt.subplots(figsize=(10, 5))
    k = np.arange(1, max(len(fmu_freqs), len(cli_freqs)) + 1)
    if fmu_freqs:
        ax.bar(k[: len(fmu_freqs)] - 0.2, fmu_freqs, width=0.4, label="FMU eigen.frequency[k]")
    if cli_freqs:
        ax.bar(k[: len(cli_freqs)] + 0.2, cli_freqs, width=0.4, label="idle-rattle inspect")
    for n, (freq, _) in enumerate(THESIS_MODES_HZ):
        ax.axhline(freq, color="0.3", linestyle=":", linewidth=0.9,
                   label="thesis 6.3: " + ", ".join(lab for _, lab in THESIS_MODES_HZ) if n == 0 else None)
    ax.set_xticks(k)
    ax.set_xlabel("mode number k [–]")
    ax.set_ylabel("natural frequency [Hz]")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=8, loc="upper left")
    ax.grid(True, axis="y", alpha=0.3)
    fig.tight_layout()
    path = out / "natural_frequencies.png"
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_shapes(modes, labels, title, out: Path) -> Path:
    cols = 4
    rows = int(np.ceil(len(modes) / cols))
    fig, axes = plt.subplots(rows, cols, figsize=(16, 2.8 * rows), squeeze=False)
    for ax, (k, mode) in zip(axes.ravel(), enumerate(modes, start=1)):
        shape = np.asarray(mode.shape, dtype=float)
        peak = np.max(np.abs(shape)) or 1.0
        values = shape / peak
        ax.bar(range(len(values)), values,
               color=["tab:red" if v < 0 else "tab:blue" for v in values])
        ax.axhline(0.0, color="k", linewidth=0.6)
        ax.set_ylim(-1.1, 1.1)
        ax.set_xticks(range(len(values)))
        ax.set_xticklabels(labels, rotation=90, fontsize=7)
        ax.set_ylabel("√M φ, largest 1 [–]", fontsize=7)
        ax.set_title(f"mode {k}: {mode.frequency_hz:.1f} Hz", fontsize=9)
    for ax in axes.ravel()[len(modes):]:
        ax.axis("off")
    fig.suptitle(title + " (mass-weighted √M φ over the input shaft and wheel angles and the "
                 "output-shaft x/y: a bar's square is proportional to that coordinate's share of "
                 "the modal kinetic energy; sign = phase)", fontsize=10)
    fig.tight_layout()
    path = out / "mode_shapes.png"
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--speed-rpm", type=float, default=810.0, help="input speed [rpm] (default 810)")
    parser.add_argument("--temperature", type=float, default=39.4, help="oil temperature [°C] (default 39.4)")
    parser.add_argument("--transmission", type=Path, default=None,
                        help="transmission definition (default: the reference transaxle)")
    parser.add_argument("--quick", action="store_true",
                        help="accepted for uniformity (the eigen-analysis is quick anyway)")
    parser.add_argument("--out", type=Path, default=Path("out/eigen"), help="output directory (default out/eigen)")
    parser.add_argument("--fmu", type=Path, default=None, help="the FMU")
    args = parser.parse_args(argv)
    if args.transmission is not None and not args.transmission.is_file():
        parser.error(f"--transmission {args.transmission}: no such file")
    if not args.speed_rpm > 0:
        parser.error(f"--speed-rpm {args.speed_rpm:g}: must be positive")
    out = output_dir(args.out)
    title = (f"Reference transaxle, linearised model, {args.speed_rpm:g} rpm, oil {args.temperature:g} °C"
             if args.transmission is None else
             f"{args.transmission.name}, {args.speed_rpm:g} rpm, oil {args.temperature:g} °C")
    notes = []
    try:
        fmu_freqs = fmu_natural_frequencies(args.fmu, args.speed_rpm, args.temperature,
                                            args.transmission)
    except RunFailed as failure:
        print(failure.result.failure_report(), file=sys.stderr)
        raise SystemExit(1) from None
    except (FileNotFoundError, RuntimeError, ValueError) as err:
        print(f"eigen_modes: {err}", file=sys.stderr)
        raise SystemExit(1) from None
    frequencies.LAST_PROBLEM.clear()
    inspection = frequencies.inspect(args.transmission, args.speed_rpm, args.temperature)
    cli_freqs = list(inspection.natural_frequencies_hz) if inspection else []
    notes += [f"note: {p}" for p in frequencies.LAST_PROBLEM]
    with (out / "natural_frequencies.csv").open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["mode", "fmu_frequency_hz", "cli_frequency_hz"])
        for k in range(max(len(fmu_freqs), len(cli_freqs))):
            writer.writerow([k + 1, f"{fmu_freqs[k]:.6g}" if k < len(fmu_freqs) else "",
                             f"{cli_freqs[k]:.6g}" if k < len(cli_freqs) else ""])
    print(report.format_natural_frequencies(fmu_freqs) + "  (FMU eigen.frequency)")
    if cli_freqs:
        print(report.format_natural_frequencies(cli_freqs) + "  (idle-rattle inspect)")
    warnings = []
    found_here = disagreements(fmu_freqs, cli_freqs) if cli_freqs else []
    if found_here:
        warnings.append(disagreement_warning(found_here))
    figures = [plot_frequencies(fmu_freqs, cli_freqs, "Natural frequencies — " + title, out)]
    links = [("natural_frequencies.csv", "natural_frequencies.csv")]
    frequencies.LAST_PROBLEM.clear()
    found = frequencies.modes(args.transmission, args.speed_rpm, args.temperature)
    if found is None:
        why = "; ".join(frequencies.LAST_PROBLEM) or "no modes"
        message = f"mode shapes skipped: `idle-rattle modes FILE --json` is not available ({why})"
        print(message)
        notes.append(message)
    else:
        modes, labels = found
        with (out / "mode_shapes.csv").open("w", newline="") as handle:
            writer = csv.writer(handle)
            writer.writerow(["mode", "frequency_hz", *labels])
            for k, mode in enumerate(modes, start=1):
                writer.writerow([k, f"{mode.frequency_hz:.6g}", *(f"{x:.6g}" for x in mode.shape)])
        found_modes = disagreements(fmu_freqs, [m.frequency_hz for m in modes], "idle-rattle modes")
        if found_modes:
            warnings.append(disagreement_warning(found_modes))
        figures.append(plot_shapes(modes, labels, "Mode shapes — " + title, out))
        links.append(("mode_shapes.csv (mass-weighted, √M φ)", "mode_shapes.csv"))
        notes.append("mode shapes (mode_shapes.csv and the bars) are mass-weighted, √M φ with the "
                     "largest |entry| 1, so that angles and shaft displacements compare (the "
                     "squares are proportional to the coordinates' shares of the modal kinetic "
                     "energy); `idle-rattle modes FILE --json` also gives them as mass-normalised "
                     "displacements (`displacement`, φᵀ M φ = 1) with the inertias (`inertia`)")
        print(f"{len(modes)} mode shapes plotted (mass-weighted, √M φ)")
    for warning in warnings:
        print(warning)
        print(warning, file=sys.stderr)
    report.write_figure_page(out / "report.html", "IdleRattle — eigen-analysis",
                             [*warnings, title, *notes], figures, links)
    print(f"wrote {out / 'natural_frequencies.csv'}, {len(figures)} figures and {out / 'report.html'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
