"""The rattle report: ``summary.csv``, a printed table, ``natural_frequencies.csv`` and one
``report.html`` page with the table and the figures (relative links: open it in a browser
straight from the output directory)."""

from __future__ import annotations

import csv
import html
import math
from pathlib import Path

#: Columns of summary.csv, with the printed heading and format of each.
SUMMARY_COLUMNS = (
    ("gear", "gear", "{}"),
    ("rms_acceleration_rad_s2", "RMS acc [rad/s²]", "{:.1f}"),
    ("min_drive_film_um", "min drive film [µm]", "{:.2f}"),
    ("min_coast_film_um", "min coast film [µm]", "{:.2f}"),
    ("peak_rattle_ratio", "peak RR", "{:.3f}"),
    ("time_fraction_rattle_above_1", "time RR>1", "{:.1%}"),
    ("peak_wheel_rattle_ratio", "peak RR (wheel acc.)", "{:.3f}"),
    ("peak_squeeze_to_roll", "peak squeeze/roll", "{:.3f}"),
    ("impacts_per_s", "impacts/s", "{:.1f}"),
    ("regime_warning_fraction", "regime warn.", "{:.1%}"),
)


def _fmt(value, pattern: str) -> str:
    if isinstance(value, float) and not math.isfinite(value):
        return "n/a"
    try:
        return pattern.format(value)
    except (ValueError, TypeError):
        return str(value)


def write_summary_csv(rows: list[dict], path: Path) -> Path:
    """One row per gear with the :data:`SUMMARY_COLUMNS` (raw numbers, SI units as named)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    keys = [c[0] for c in SUMMARY_COLUMNS]
    extra = [k for r in rows for k in r if k not in keys and k != "pair"]
    keys += list(dict.fromkeys(extra))
    with path.open("w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=keys, extrasaction="ignore")
        writer.writeheader()
        for row in rows:
            writer.writerow({k: row.get(k, "") for k in keys})
    return path


def write_natural_frequencies_csv(frequencies: list[float], path: Path) -> Path:
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["mode", "frequency_hz"])
        for k, f in enumerate(frequencies, start=1):
            writer.writerow([k, f"{f:.6g}"])
    return path


def format_table(rows: list[dict], leading: tuple = ()) -> str:
    """The summary as a fixed-width text table; ``leading`` = extra (key, heading, format)
    columns put first (e.g. sweep coordinates)."""
    columns = tuple(leading) + SUMMARY_COLUMNS
    headings = [c[1] for c in columns]
    cells = [[_fmt(r.get(key, ""), fmt) for key, _, fmt in columns] for r in rows]
    widths = [max(len(h), *(len(c[i]) for c in cells)) if cells else len(h)
              for i, h in enumerate(headings)]
    line = "  ".join(h.rjust(w) for h, w in zip(headings, widths))
    out = [line, "-" * len(line)]
    out += ["  ".join(c.rjust(w) for c, w in zip(cell, widths)) for cell in cells]
    return "\n".join(out)


def format_natural_frequencies(frequencies: list[float]) -> str:
    if not frequencies:
        return "natural frequencies: not available"
    return "natural frequencies [Hz] (linearised model): " + ", ".join(
        f"{f:.1f}" for f in frequencies
    )


def write_html(
    path: Path,
    title: str,
    rows: list[dict],
    natural_frequencies: list[float],
    figures: list[Path],
    notes: list[str],
) -> Path:
    """One self-contained page: notes, the table, natural frequencies, every figure (linked
    relative to the page)."""
    base = path.parent
    esc = html.escape
    head = "".join(f"<th>{esc(h)}</th>" for _, h, _ in SUMMARY_COLUMNS)
    body_rows = []
    for r in rows:
        cells = "".join(
            f"<td>{esc(_fmt(r.get(key, ''), fmt))}</td>" for key, _, fmt in SUMMARY_COLUMNS
        )
        flag = ' class="rattle"' if r.get("peak_rattle_ratio", 0) > 1 else ""
        body_rows.append(f"<tr{flag}>{cells}</tr>")
    nat = "".join(
        f"<tr><td>{k}</td><td>{f:.1f}</td></tr>" for k, f in enumerate(natural_frequencies, 1)
    ) or '<tr><td colspan="2">not available</td></tr>'
    figs = []
    for fig in figures:
        rel = Path(fig).resolve().relative_to(base.resolve()).as_posix()
        figs.append(
            f'<figure><a href="{esc(rel)}"><img src="{esc(rel)}" alt="{esc(rel)}"></a>'
            f"<figcaption>{esc(rel)}</figcaption></figure>"
        )
    notes_html = "".join(f"<li>{esc(n)}</li>" for n in notes)
    page = f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>
<style>
body {{ font-family: sans-serif; margin: 1.5em; max-width: 1300px; }}
table {{ border-collapse: collapse; margin: 0.5em 0 1.5em; }}
th, td {{ border: 1px solid #bbb; padding: 3px 8px; text-align: right; }}
th {{ background: #eee; }} tr.rattle td {{ background: #fde2e2; }}
figure {{ margin: 1em 0; }} img {{ max-width: 100%; border: 1px solid #ddd; }}
figcaption {{ font-size: 0.8em; color: #555; }}
</style></head><body>
<h1>{esc(title)}</h1>
<ul>{notes_html}</ul>
<h2>Per-gear rattle summary</h2>
<p>Rows in red: the rattle ratio crossed 1. Source: <a href="summary.csv">summary.csv</a>.</p>
<table><thead><tr>{head}</tr></thead><tbody>{''.join(body_rows)}</tbody></table>
<h2>Natural frequencies (linearised model)</h2>
<table><thead><tr><th>mode</th><th>frequency [Hz]</th></tr></thead><tbody>{nat}</tbody></table>
<h2>Figures</h2>
{''.join(figs)}
</body></html>
"""
    path.write_text(page, encoding="utf-8")
    return path


def write_figure_page(path: Path, title: str, notes: list[str], figures: list[Path],
                      links: list[tuple[str, str]] = ()) -> Path:
    """A page for a study without a single per-gear table (sweeps, eigen-analysis): notes,
    links to the data files (label, relative path) and the figures."""
    base = path.parent.resolve()
    esc = html.escape
    items = "".join(f"<li>{esc(n)}</li>" for n in notes)
    link_items = "".join(f'<li><a href="{esc(href)}">{esc(label)}</a></li>' for label, href in links)
    figs = "".join(
        f'<figure><a href="{esc(rel)}"><img src="{esc(rel)}" alt="{esc(rel)}"></a>'
        f"<figcaption>{esc(rel)}</figcaption></figure>"
        for rel in (Path(f).resolve().relative_to(base).as_posix() for f in figures)
    )
    path.write_text(
        f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>{esc(title)}</title>
<style>body {{ font-family: sans-serif; margin: 1.5em; max-width: 1300px; }}
img {{ max-width: 100%; border: 1px solid #ddd; }} figcaption {{ font-size: 0.8em; color: #555; }}
</style></head><body><h1>{esc(title)}</h1><ul>{items}</ul>
<h2>Data</h2><ul>{link_items}</ul><h2>Figures</h2>{figs}</body></html>
""",
        encoding="utf-8",
    )
    return path
