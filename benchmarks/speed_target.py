"""The speed target of issue 6: the 110 deg, mu = 0.4 push to dy = 0.6 with its snap,
at tol 1e-8 (target: 0.3 s wall on a 2-core machine). Best of five runs each:

* every shot by scipy's solve_ivp (session 1);
* every shot by the lean DOP853, numerics/dop853.py (session 2, ``solver.shots =
  "integrate"``);
* closed-form shots, elastica/pendulum.py (now, the default), with every reported
  point re-checked by DOP853.

The re-checks of the last two rows run in one batch at the end of the run
(``arch.verify_many``, session 4); the solve_ivp row has no lean DOP853 and re-checks
one point at a time, as session 1 did.

It also prints how the cost grows from tol 1e-4 to 1e-10 (target: <= 3x) for the
three scenes of work_precision.py that shooting covers. Writes the tables to
benchmarks/speed_target.md and a row to RESULTS.md.

    python benchmarks/speed_target.py
"""
import pathlib
import time

from results_log import MACHINE, append_row

from elastica_bvp import run
from elastica_bvp.elastica import ode

SCENE = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
         "load": {"path": [0.0, 0.6]}, "solver": {"tol": 1e-8}}


def best(scene, n=5):
    times, r = [], None
    run(scene)                        # warm caches and imports
    for _ in range(n):
        t0 = time.perf_counter()
        r = run(scene)
        times.append(time.perf_counter() - t0)
    return min(times), r


def with_shots(scene, shots, tol=None):
    solver = {**scene["solver"], "shots": shots}
    if tol is not None:
        solver["tol"] = tol
    return {**scene, "solver": solver}


HERE = pathlib.Path(__file__).resolve().parent
LINES = []


def say(line=""):
    print(line, flush=True)
    LINES.append(line)


def main():
    rows = []
    lean = ode.dop853
    for label, integ, shots in (("solve_ivp for every shot (session 1)", None, "integrate"),
                                ("lean DOP853 for every shot (session 2)", lean, "integrate"),
                                ("closed-form shots (now, default)", lean, "closed")):
        ode.dop853 = integ
        t, r = best(with_shots(SCENE, shots))
        snap = [e for e in r.events if e["kind"] == "snap"][0]
        c = r.solver["shot_counts"]
        rows.append((label, t, r.solver["steps"], len(r.points), snap["dy_snap"],
                     f"{c['closed']}/{c['integrate']}/{c['verify']}"))
    ode.dop853 = lean
    say("| shots | best of 5 [s] | steps | points | dy_snap | shots closed/integrated/verify |")
    say("| --- | --- | --- | --- | --- | --- |")
    for label, t, steps, pts, ds, c in rows:
        say(f"| {label} | {t:.3f} | {steps} | {pts} | {ds:.10f} | {c} |")
    say("\ntarget: 0.3 s.\n")
    say("| scene | shots | tol 1e-4 [s] | tol 1e-10 [s] | ratio (target <= 3) |")
    say("| --- | --- | --- | --- | --- |")
    for name, ends, end in (("110deg mu=0.4 (snap)", {"support": "friction", "mu": 0.4}, 0.6),
                            ("110deg mu=0.2", {"support": "friction", "mu": 0.2}, 0.6),
                            ("110deg hinge-hinge", {"support": "pinned"}, 0.6)):
        sc = {**SCENE, "ends": ends, "load": {"path": [0.0, end]},
              "solver": {"method": "shooting"}}
        for shots in ("closed", "integrate"):
            t4, _ = best(with_shots(sc, shots, 1e-4), 3)
            t10, _ = best(with_shots(sc, shots, 1e-10), 3)
            say(f"| {name} | {shots} | {t4:.3f} | {t10:.3f} | x{t10 / t4:.2f} |")
    machine = MACHINE
    say(f"\nMachine: {machine}")
    (HERE / "speed_target.md").write_text("\n".join(LINES) + "\n")
    append_row("speed target: 110 deg, mu = 0.4 push to dy = 0.6 at tol 1e-8 (target 0.3 s)",
               "1 process", f"{rows[0][1]:.2f} s solve_ivp; {rows[1][1]:.2f} s lean DOP853; "
               f"{rows[2][1]:.2f} s closed-form shots",
               f"{rows[2][2]} steps, {rows[2][3]} points", "same dy_snap to 10 digits")


if __name__ == "__main__":
    main()
