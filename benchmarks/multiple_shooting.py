"""What multiple shooting buys on the full arch at large forces.

The deep push of examples/deep_push_max_force.toml (147.6 deg, hinged, free
indenter, e/R = 0.445), capped at P = 150, 300 and 600, on single shooting (the
switch to pieces disabled) and on the default, which doubles each end's pieces
where a piece amplifies a change of its start more than 1e3-fold. For each: the
wall time, the rows, the shots by kind, the largest re-checked residual, and dy
where P reaches the cap (both locate it to tol, so the two should agree to it).
Writes benchmarks/multiple_shooting.md and a row to RESULTS.md.

    python benchmarks/multiple_shooting.py [--caps 150 300 600]
"""
import argparse
import math
import pathlib
import time
import tomllib

from results_log import MACHINE, append_row

from elastica_bvp import run
from elastica_bvp.elastica import full_arch

HERE = pathlib.Path(__file__).resolve().parent
SCENE = tomllib.loads((HERE.parent / "examples" / "deep_push_max_force.toml").read_text())


def one(cap, single):
    scene = {**SCENE, "solver": {**SCENE["solver"], "max_force": cap}}
    saved = full_arch.PIECE_AMPLIFICATION
    if single:
        full_arch.PIECE_AMPLIFICATION = math.inf
    try:
        t0 = time.perf_counter()
        r = run(scene)
        wall = time.perf_counter() - t0
    finally:
        full_arch.PIECE_AMPLIFICATION = saved
    pieces = max([e["pieces"] for e in r.events if e["kind"] == "method_switch"] or [1])
    return {"wall": wall, "rows": len(r.points), "status": r.status, "pieces": pieces,
            "shots": r.solver["shot_counts"], "residual": max(r.points["residual"]),
            "dy": r.points["dy"][-1]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--caps", type=float, nargs="+", default=[150.0, 300.0, 600.0])
    args = ap.parse_args()
    lines = ["| P cap | shooting | pieces | wall | rows | closed / integrated / re-check shots "
             "| max residual | dy at the cap | status |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    print("\n".join(lines), flush=True)
    worst = 0.0
    for cap in args.caps:
        got = {}
        for single in (True, False):
            g = got[single] = one(cap, single)
            s = g["shots"]
            line = (f"| {cap:g} | {'single' if single else 'multiple'} | {g['pieces']} | "
                    f"{g['wall']:.1f} s | {g['rows']} | {s['closed']} / {s['integrate']} / "
                    f"{s['verify']} | {g['residual']:.1e} | {g['dy']:.12f} | {g['status']} |")
            print(line, flush=True)
            lines.append(line)
        worst = max(worst, abs(got[True]["dy"] - got[False]["dy"]))
    tol = SCENE["solver"]["tol"]
    note = (f"\nLargest difference in dy at the cap between the two: {worst:.1e} "
            f"(tol {tol:g}).")
    print(note)
    machine = MACHINE
    (HERE / "multiple_shooting.md").write_text(
        "# Multiple shooting on the deep push\n\n" + (__doc__.split("\n\n")[1]) + "\n\n"
        + "\n".join(lines) + "\n" + note + f"\n\nMachine: {machine}.\n")
    single, multiple = got[True], got[False]          # of the largest cap
    append_row(f"multiple shooting, deep push to P = {args.caps[-1]:g}", "1 process",
               f"{single['wall']:.1f} s single; {multiple['wall']:.1f} s multiple",
               f"{single['rows']} / {multiple['rows']} rows",
               f"dy at the caps agree to {worst:.1e}")

if __name__ == "__main__":
    main()
