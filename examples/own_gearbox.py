#!/usr/bin/env python3
"""Your own gearbox: a transmission definition file and a measured speed/angle trace in,
the same report as the main job out.

The transmission file (TOML, the format of resources/reference-transaxle.toml) is passed to
the FMU as the parameter transmission_file (absolute path); the trace CSV (time plus speed
in rpm or rad/s, or angle in rad or deg; see idlerattle/signals.py for the columns and the
zero-phase differentiation filter) becomes the input-shaft angle, speed, acceleration and
jerk. Defaults: the reference transaxle and the shipped synthetic sample trace
examples/data/sample_trace.csv.

    python examples/own_gearbox.py [--transmission FILE.toml] [--trace FILE.csv]
                                   [--temperature C] [--duration S] [--quick]
                                   [--out DIR (default out/own_gearbox)]
"""

import argparse
import math
from pathlib import Path

from idlerattle import paths, signals
from idlerattle.cases import CaseStudy, add_common_arguments, check_solver_arguments, run_study


#: The solver settings a measured trace runs at: tighter than the FMU's defaults, which are
#: calibrated on the built-in idle excitation. With the shipped sample trace at 40 °C the
#: defaults (1e-9 m, 5e-5 s) put the solver check 1.14 % (RMS, 5th) and 1.22 % (minimum film,
#: 1st) off; these are 0.05 % and 0.07 % off at about 1.06 times the wall time of the whole
#: script (session 35; README "From your gearbox to a report"). --tolerance and --max-step
#: override them.
TRACE_TOLERANCE_M = 5e-11
TRACE_MAX_STEP_S = 5e-6


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--transmission", type=Path, default=None,
                        help="transmission definition TOML (default resources/reference-transaxle.toml)")
    parser.add_argument("--trace", type=Path, default=paths.SAMPLE_TRACE,
                        help="trace CSV (default examples/data/sample_trace.csv)")
    parser.add_argument("--temperature", type=float, default=39.4, help="oil temperature [°C] (default 39.4)")
    parser.add_argument("--cutoff", type=float, default=signals.DEFAULT_TRACE_CUTOFF_HZ,
                        help="cut-off of the zero-phase Butterworth differentiation filter [Hz] "
                             f"(default {signals.DEFAULT_TRACE_CUTOFF_HZ:g})")
    parser.add_argument("--dof", type=int, choices=[1, 7, 11], default=11, help="model.dof (default 11)")
    parser.add_argument("--single-pair", type=int, choices=range(1, 8), default=5,
                        help="model.single_pair for --dof 1 (1..7 = 1st..reverse, default 5)")
    add_common_arguments(parser, default_duration_s=1.0, default_out="out/own_gearbox",
                         default_tolerance=TRACE_TOLERANCE_M, default_max_step=TRACE_MAX_STEP_S)
    args = parser.parse_args(argv)
    check_solver_arguments(parser, args, getattr(args, "fmu", None))
    transmission = (args.transmission or paths.reference_transmission()).resolve()
    if not transmission.is_file():
        raise SystemExit(f"--transmission {transmission}: no such file")
    try:
        excitation = signals.read_trace(args.trace, cutoff_hz=args.cutoff)
    except (OSError, UnicodeDecodeError, ValueError) as err:
        text = str(err).replace("cutoff_hz = ", "--cutoff ")
        raise SystemExit(f"--trace {args.trace}: {text}") from None
    if args.duration is None and not args.quick and args.output_interval > 0:
        # Whole output intervals inside the trace: its last sample may fall short of a whole
        # number of them (a 0.5 s trace at 25.6 kHz ends at 0.49996 s).
        steps = math.floor(min(1.0, excitation.duration_s) / args.output_interval + 1e-9)
        args.duration = steps * args.output_interval
    study = CaseStudy(
        name="own_gearbox",
        title=f"Own gearbox ({transmission.name}, trace {Path(args.trace).name}, {args.dof} DOF)",
        excitation=excitation,
        oil_temperature_c=args.temperature,
        parameters={"model.dof": args.dof,
                    **({"model.single_pair": args.single_pair} if args.dof == 1 else {}),
                    "solver.tolerance": TRACE_TOLERANCE_M, "solver.max_step": TRACE_MAX_STEP_S},
        transmission=transmission,
        pairs=(args.single_pair,) if args.dof == 1 else tuple(range(1, 8)),
    )
    return run_study(study, args, extra_notes=[f"trace: {n}" for n in excitation.notes])


if __name__ == "__main__":
    main()
