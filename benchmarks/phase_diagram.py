"""Benchmark: the 60 x 60 exact-solver phase diagram (Fig. 2a) on all cores.

Target (issue 5): <= 30 s on a 2-core machine. Prints a markdown table row and
appends it to benchmarks/RESULTS.md with the machine it ran on.

    python benchmarks/phase_diagram.py [--n 60] [--workers N]
"""
import argparse
import os
import pathlib
import shutil
import tempfile
import time

from results_log import append_row

from elastica_bvp.sweep import load_sweep, run_sweep

HERE = pathlib.Path(__file__).resolve().parent


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=60)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    args = ap.parse_args()
    sweep = load_sweep(HERE.parent / "examples" / "sweeps" / "fig2a_phase_diagram.toml")
    sweep["axes"] = {k: v[: args.n] if args.n < len(v) else v for k, v in sweep["axes"].items()}
    out = pathlib.Path(tempfile.mkdtemp())
    try:
        t0 = time.perf_counter()
        s = run_sweep(sweep, out / "sw", workers=args.workers, progress=False)
        wall = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    row = append_row(f"phase diagram {s['points']} points", f"{args.workers} processes",
                     f"{wall:.1f} s", f"{s['points'] / wall:.0f} points/s",
                     f"agree with linear theory: {s['agree_with_linear_theory']}/{s['done']}")
    print("| benchmark | workers | wall | rate | check | machine |")
    print("| --- | --- | --- | --- | --- | --- |")
    print(row)


if __name__ == "__main__":
    main()
