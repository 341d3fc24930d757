#!/usr/bin/env python3
"""The thesis's rig case (section 6.4): 616.4 rpm mean with a 10 Hz sinusoid, oil 28.51 °C.

Reference transaxle, 11 DOF. The sinusoid's amplitude is an assumption (the thesis gives
none; see idlerattle/signals.py). Same outputs as idle_case.py; the meshing frequencies
marked are those at 616.4 rpm (thesis table 6.3).

    python examples/rig_case.py [--duration S] [--quick] [--out DIR (default out/rig_case)]
"""

from idlerattle.cases import main_for, rig_case

if __name__ == "__main__":
    main_for(rig_case, __doc__.split("\n\n")[0], default_out="out/rig_case")
