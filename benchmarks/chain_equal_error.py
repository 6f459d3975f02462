"""Exact solver vs the chain at equal error (issue 6: >= 10^3x at 1e-3 in P).

The hinge-hinge 110 deg scene of work_precision.py, the chain at N = 97 and 129 with
EA = 1e5 (the finer and stiffer it must be for 1e-3), against the exact solver's
fastest run at 1e-3 or better (shooting at tol 1e-3, best of 5, with closed-form shots
and with DOP853 shots). Error: max relative error in P
at the waypoints, against shooting at tol 1e-12. Prints a table and appends its rows
to RESULTS.md. About 15 minutes.

    python benchmarks/chain_equal_error.py
"""
import time

import numpy as np

from results_log import MACHINE, append_row
from work_precision import WAYPOINTS, at_waypoints, chain_scene, scene

from elastica_bvp import run

ENDS = {"support": "pinned"}


def timed(sc, repeat=1):
    best = np.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        r = run(sc)
        best = min(best, time.perf_counter() - t0)
    return r, best


def main():
    ref, _ = timed(scene(ENDS, 110, WAYPOINTS, 1e-12, "shooting"))
    Pref = at_waypoints(ref, WAYPOINTS)
    rows = []
    for shots in ("integrate", "closed"):
        sc = scene(ENDS, 110, WAYPOINTS, 1e-3, "shooting")
        sc["solver"]["shots"] = shots
        ex, t_ex = timed(sc, repeat=5)
        e_ex = float(np.nanmax(np.abs(at_waypoints(ex, WAYPOINTS) / Pref - 1)))
        rows.append((f"exact, shooting tol 1e-3, {shots} shots", e_ex, t_ex, ""))
    # the ratio is against the fastest exact run (closed-form shots)
    for n in (97, 129):
        r, t = timed(chain_scene(ENDS, 110, WAYPOINTS, n, 1e5))
        e = float(np.nanmax(np.abs(at_waypoints(r, WAYPOINTS) / Pref - 1)))
        rows.append((f"chain N={n}, EA=1e5", e, t, f"x{t / t_ex:.0f}"))
        print(f"N={n}: error {e:.2e} in {t:.0f} s", flush=True)
    machine = MACHINE
    print("| model | max rel. error in P | wall [s] | time / exact |")
    print("| --- | --- | --- | --- |")
    for m, e, t, ratio in rows:
        print(f"| {m} | {e:.1e} | {t:.2f} | {ratio} |")
    print(f"\nMachine: {machine}")
    for m, e, t, ratio in rows[2:]:
        append_row(f"equal error, 110 deg hinge-hinge: {m}", "1 process", f"{t:.0f} s",
                   f"error {e:.1e}", f"exact at 1e-3: {t_ex:.2f} s, {ratio}")


if __name__ == "__main__":
    main()
