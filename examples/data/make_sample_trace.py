"""Regenerate examples/data/sample_trace.csv: a synthetic idle speed trace.

3 s at 2 kHz of a 4-cylinder diesel idling at 810 rpm: the engine orders 1 (rotational),
2, 4 and 6 with input-shaft acceleration amplitudes 25, 250, 60 and 20 rad/s² (phases 0,
cosine convention), a slow ±5 rpm drift at 0.5 Hz (idle-governor hunting) and white
measurement noise of 0.05 rpm RMS (seed 4). Columns: time_s, speed_rpm. The numbers are
written out here (not imported) so the test can check the trace reader against them.

Run: python examples/data/make_sample_trace.py
"""

import math
from pathlib import Path

import numpy as np

MEAN_SPEED_RPM = 810.0
ORDER_AMPLITUDES = {1: 25.0, 2: 250.0, 4: 60.0, 6: 20.0}  # rad/s²
DRIFT_RPM, DRIFT_HZ = 5.0, 0.5
NOISE_RPM = 0.05
SAMPLE_RATE_HZ, DURATION_S = 2000.0, 3.0


def speed_rpm(time: np.ndarray) -> np.ndarray:
    """Noise-free speed [rpm]: mean + drift + Σ (a/ω) sin(ω t) per order (α = a cos ω t)."""
    omega = MEAN_SPEED_RPM * math.pi / 30.0 + DRIFT_RPM * math.pi / 30.0 * np.sin(
        2 * math.pi * DRIFT_HZ * time
    )
    for order, amplitude in ORDER_AMPLITUDES.items():
        w = 2 * math.pi * order * MEAN_SPEED_RPM / 60.0
        omega = omega + amplitude / w * np.sin(w * time)
    return omega * 30.0 / math.pi


def main() -> None:
    time = np.arange(int(SAMPLE_RATE_HZ * DURATION_S) + 1) / SAMPLE_RATE_HZ
    rng = np.random.default_rng(4)
    speed = speed_rpm(time) + rng.normal(0.0, NOISE_RPM, time.size)
    out = Path(__file__).with_name("sample_trace.csv")
    np.savetxt(out, np.column_stack([time, speed]), delimiter=",", fmt=("%.6f", "%.5f"),
               header="time_s,speed_rpm", comments="")
    print(f"wrote {out} ({time.size} samples)")


if __name__ == "__main__":
    main()
