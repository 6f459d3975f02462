"""The speed target of issue 6: the 110 deg, mu = 0.4 push to dy = 0.6 with its snap,
at tol 1e-8 (target: 0.3 s wall on a 2-core machine). Best of five runs, with the
lean DOP853 (the default) and with scipy's solve_ivp doing every shot (before).

    python benchmarks/speed_target.py
"""
import os
import platform
import time

from elastica_bvp import run
from elastica_bvp.elastica import ode

SCENE = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
         "load": {"path": [0.0, 0.6]}, "solver": {"tol": 1e-8}}


def best(n=5):
    times, r = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        r = run(SCENE)
        times.append(time.perf_counter() - t0)
    return min(times), r


def main():
    rows = []
    lean = ode.dop853
    for label, integ in (("solve_ivp for every shot (before)", None),
                         ("lean DOP853 for the shots (now)", lean)):
        ode.dop853 = integ
        t, r = best()
        snap = [e for e in r.events if e["kind"] == "snap"][0]
        rows.append((label, t, r.solver["steps"], len(r.points), snap["dy_snap"]))
    ode.dop853 = lean
    print("| integrator | best of 5 [s] | steps | points | dy_snap |")
    print("| --- | --- | --- | --- | --- |")
    for label, t, steps, pts, ds in rows:
        print(f"| {label} | {t:.2f} | {steps} | {pts} | {ds:.10f} |")
    print(f"\ntarget: 0.3 s. Machine: {platform.machine()}, {os.cpu_count()} cores, "
          f"Python {platform.python_version()}")


if __name__ == "__main__":
    main()
