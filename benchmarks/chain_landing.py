"""Where the chain's dynamic snap lands, against the exact solver's quasi-static rule.

The scene of Fig. 4a (110 deg, mu = 0.4): the exact solver jumps at fixed dy to
the first admissible equilibrium on the continued branch (docs/rules.md, "Landing").
The chain snaps by its own dynamics: the ends slide outward with inertia and
stick where friction has eaten their kinetic energy. Light damping lets them
slide further. This script runs the chain at several damping values and prints
(and writes to chain_landing.md / .png) the snap's dy, the force before and
after it, and the ends' landing position dx_after, beside the exact values.

    python benchmarks/chain_landing.py [--nodes 33]
"""
import argparse
import pathlib
import time

from results_log import MACHINE

from elastica_bvp import run

HERE = pathlib.Path(__file__).resolve().parent
DAMPING = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0]
BASE = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
        "load": {"path": [0.0, 0.36]}}


def snap(r):
    s = [e for e in r.events if e["kind"] == "snap"]
    return s[0] if s else None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--nodes", type=int, default=33)
    args = ap.parse_args()
    ex = snap(run({**BASE, "solver": {"tol": 1e-10}}))
    rows = [("exact, quasi-static rule", "", ex["dy_snap"], ex["dy_snap"], ex["P_before"],
             ex["P_after"], ex["dx_after"], 0.0)]
    for g in DAMPING:
        t0 = time.perf_counter()
        r = run({**BASE, "solver": {"model": "chain"},
                 "chain": {"nodes": args.nodes, "damping": g, "samples": 10}})
        wall = time.perf_counter() - t0
        e = snap(r)
        if e is None:
            rows.append((f"chain N={args.nodes}", g, None, None, None, None, None, wall))
            continue
        rows.append((f"chain N={args.nodes}", g, e["dy_snap"], e["dy_landing"], e["P_before"],
                     e["P_after"], e["dx_after"], wall))
        print(f"damping {g:5.2f}: dy_snap {e['dy_snap']:.4f}, P {e['P_before']:.3f} -> "
              f"{e['P_after']:.3f}, dx_after {e['dx_after']:.4f}  ({wall:.1f} s)", flush=True)
    lines = ["| model | damping | dy_snap | dy_landing | P_before | P_after | dx_after | wall [s] |",
             "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for m, g, ds, dl, pb, pa, dxa, w in rows:
        f = (lambda v: "no snap" if v is None else f"{v:.4f}")
        lines.append(f"| {m} | {g} | {f(ds)} | {f(dl)} | {f(pb)} | {f(pa)} | {f(dxa)} | {w:.1f} |")
    machine = MACHINE
    text = "\n".join(lines) + f"\n\nMachine: {machine}\n"
    print(text)
    (HERE / "chain_landing.md").write_text("# Chain snap landing vs damping (110 deg, mu = 0.4)\n\n"
                                          + text)
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.6, 3.8), constrained_layout=True)
    pts = [(g, dxa) for m, g, ds, dl, pb, pa, dxa, w in rows[1:] if dxa is not None]
    ax.semilogx([g for g, _ in pts], [d for _, d in pts], "^-", label=f"chain, N = {args.nodes}")
    ax.axhline(ex["dx_after"], color="k", ls="--", label="exact, quasi-static landing")
    ax.set_xlabel("damping gamma")
    ax.set_ylabel(r"end position after the snap, $\Delta_x/L$")
    ax.set_title("snap landing vs damping (110°, μ = 0.4)", fontsize=10)
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3, which="both")
    fig.savefig(HERE / "chain_landing.png", dpi=130)


if __name__ == "__main__":
    main()
