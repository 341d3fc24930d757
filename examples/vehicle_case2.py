#!/usr/bin/env python3
"""The thesis's second vehicle case (section 6.3): as case 1 but oil at 24.2 °C.

Reference transaxle, 810 rpm idle, 11 DOF; the colder, stiffer oil (η = 0.09512 Pa·s)
shifts the response to higher frequencies (thesis figures 6.19–6.32). Same outputs as
idle_case.py.

    python examples/vehicle_case2.py [--duration S] [--quick] [--out DIR (default out/vehicle_case2)]
"""

from idlerattle.cases import main_for, vehicle_case2

if __name__ == "__main__":
    main_for(vehicle_case2, __doc__.split("\n\n")[0], default_out="out/vehicle_case2")
