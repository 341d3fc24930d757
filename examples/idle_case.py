#!/usr/bin/env python3
"""The main job: the thesis's first vehicle case through the packaged FMU.

Reference transaxle, 4-cylinder diesel idle at 810 rpm (engine orders 1, 2, 4, 6; see
idlerattle/signals.py for the amplitudes and why), oil 39.4 °C, 11 DOF, 1.0 s simulated by
default. Writes to --out (default out/): the PNG figures (wheel acceleration time histories
and spectra with engine orders, meshing and rolling frequencies marked; drive and coast
films; rattle and squeeze-to-roll ratios; shaft and bearing spectra), summary.csv (one row
per gear), natural_frequencies.csv, results.npz and report.html; prints the table.

    python examples/idle_case.py [--duration S] [--quick] [--out DIR]
"""

from idlerattle.cases import main_for, vehicle_case1

if __name__ == "__main__":
    main_for(vehicle_case1, __doc__.split("\n\n")[0])
