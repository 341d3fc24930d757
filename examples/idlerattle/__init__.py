"""IdleRattle examples: drive the packaged FMU (target/fmu/IdleRattle.fmu) from fmpy.

Modules:
- :mod:`idlerattle.paths`: where the FMU, the CLI and the reference transaxle are;
- :mod:`idlerattle.signals`: input-shaft excitations (analytic idle/rig signals, CSV traces);
- :mod:`idlerattle.run`: one FMU instance, runs on it (FMU2Slave loop, progress bar);
- :mod:`idlerattle.analysis`: settling, amplitude spectra, peaks, per-gear rattle metrics;
- :mod:`idlerattle.frequencies`: mesh/rolling/natural frequencies from the ``idle-rattle`` CLI;
- :mod:`idlerattle.plots`: the thesis-style figures (matplotlib, Agg);
- :mod:`idlerattle.report`: summary table (CSV, printed) and the HTML report;
- :mod:`idlerattle.cases`: the case studies and the command line shared by the scripts;
- :mod:`idlerattle.sweep`: parameter sweeps as dask.distributed tasks;
- :mod:`idlerattle.study`: study axes by FMU variable name, in the FMU's units
  (``parameter_study.py``).

Nothing here calls into the Rust library directly: every run goes through the FMU.
"""

#: Gear pairs in thesis order (FMI index i = 1..7).
GEAR_NAMES = ("1st", "2nd", "3rd", "4th", "5th", "6th", "reverse")
#: Number of gear pairs.
PAIRS = len(GEAR_NAMES)
