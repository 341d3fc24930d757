"""Frequencies to mark on spectra: engine orders, meshing and rolling frequencies per pair,
natural frequencies, and the mode shapes — from the ``idle-rattle`` CLI.

``idle-rattle inspect FILE --json [--speed-rpm N] [--oil-temp C]`` prints ``pairs`` (name,
mesh_frequency_hz, rolling_frequency_hz, transverse_contact_ratio) and
``natural_frequencies_hz``; ``idle-rattle modes FILE --json`` prints ``modes``
[{frequency_hz, shape: [12 numbers]}]. When the CLI (or a subcommand) is missing the
functions return ``None`` and say why in :data:`LAST_PROBLEM`, so the examples still run and
simply mark less.
"""

from __future__ import annotations

import json
import subprocess
from dataclasses import dataclass
from pathlib import Path

from . import GEAR_NAMES, paths

#: Why the last CLI query returned None (for the report).
LAST_PROBLEM: list[str] = []


@dataclass(frozen=True)
class PairFrequencies:
    """Meshing and rolling frequency [Hz] and transverse contact ratio of one pair."""

    name: str
    mesh_frequency_hz: float
    rolling_frequency_hz: float
    transverse_contact_ratio: float


@dataclass(frozen=True)
class Inspection:
    pairs: tuple[PairFrequencies, ...]
    natural_frequencies_hz: tuple[float, ...]
    source: str


def _cli(args: list[str], timeout_s: float = 60.0) -> dict | None:
    exe = paths.cli_path()
    if not exe.is_file():
        LAST_PROBLEM.append(
            f"{exe} not found (build it with `cargo build --release --bin idle-rattle`)"
        )
        return None
    try:
        done = subprocess.run(
            [str(exe), *args], capture_output=True, text=True, timeout=timeout_s, check=False
        )
    except (OSError, subprocess.TimeoutExpired) as err:
        LAST_PROBLEM.append(f"{exe} {' '.join(args)}: {err}")
        return None
    if done.returncode != 0:
        LAST_PROBLEM.append(
            f"`idle-rattle {' '.join(args)}` exited {done.returncode}: {done.stderr.strip()[:300]}"
        )
        return None
    try:
        return json.loads(done.stdout)
    except json.JSONDecodeError as err:
        LAST_PROBLEM.append(f"`idle-rattle {' '.join(args)}` printed no JSON ({err})")
        return None


def inspect(
    transmission: str | Path | None = None,
    speed_rpm: float | None = None,
    oil_temperature_c: float | None = None,
) -> Inspection | None:
    """Mesh/rolling frequencies and natural frequencies at an operating point, or None."""
    transmission = Path(transmission) if transmission else paths.reference_transmission()
    args = ["inspect", str(transmission), "--json"]
    if speed_rpm is not None:
        args += ["--speed-rpm", f"{speed_rpm:g}"]
    if oil_temperature_c is not None:
        args += ["--oil-temp", f"{oil_temperature_c:g}"]
    data = _cli(args)
    if data is None:
        return None
    try:
        pairs = tuple(
            PairFrequencies(
                name=str(p.get("name", GEAR_NAMES[i] if i < len(GEAR_NAMES) else str(i + 1))),
                mesh_frequency_hz=float(p["mesh_frequency_hz"]),
                rolling_frequency_hz=float(p["rolling_frequency_hz"]),
                transverse_contact_ratio=float(p.get("transverse_contact_ratio", float("nan"))),
            )
            for i, p in enumerate(data.get("pairs", []))
        )
        natural = tuple(float(f) for f in data.get("natural_frequencies_hz", []))
    except (KeyError, TypeError, ValueError) as err:
        LAST_PROBLEM.append(f"`idle-rattle inspect` JSON has an unexpected layout ({err})")
        return None
    return Inspection(pairs, natural, " ".join(args))


@dataclass(frozen=True)
class Mode:
    frequency_hz: float
    shape: tuple[float, ...]


def modes(transmission: str | Path | None = None, speed_rpm: float | None = None,
          oil_temperature_c: float | None = None) -> tuple[list[Mode], list[str]] | None:
    """Mode shapes from ``idle-rattle modes FILE --json``, or None (subcommand missing).

    Returns (modes, coordinate labels); the labels come from the JSON's ``coordinates`` if
    it gives them, else :data:`DEFAULT_COORDINATES`."""
    transmission = Path(transmission) if transmission else paths.reference_transmission()
    args = ["modes", str(transmission), "--json"]
    if speed_rpm is not None:
        args += ["--speed-rpm", f"{speed_rpm:g}"]
    if oil_temperature_c is not None:
        args += ["--oil-temp", f"{oil_temperature_c:g}"]
    data = _cli(args)
    if data is None:
        return None
    try:
        found = [
            Mode(float(m["frequency_hz"]), tuple(float(x) for x in m["shape"]))
            for m in data["modes"]
        ]
    except (KeyError, TypeError, ValueError) as err:
        LAST_PROBLEM.append(f"`idle-rattle modes` JSON has an unexpected layout ({err})")
        return None
    labels = [str(c) for c in data.get("coordinates", [])]
    width = len(found[0].shape) if found else 12
    if len(labels) != width:
        labels = DEFAULT_COORDINATES[:width] if width <= len(DEFAULT_COORDINATES) else [
            f"q{k + 1}" for k in range(width)
        ]
    return found, labels


#: Generalised coordinates of the 12-coordinate linearised model, in the assumed order
#: (input shaft, seven wheels in thesis order, x1, y1, x2, y2), used when the CLI does not
#: name them.
DEFAULT_COORDINATES = [
    "φ_in", "φ_1st", "φ_2nd", "φ_3rd", "φ_4th", "φ_5th", "φ_6th", "φ_rev", "x1", "y1", "x2", "y2",
]
