"""Work-precision: what accuracy costs in time, for shooting and collocation (issue 6).

For each scene and tolerance, the error in P at fixed dy (waypoints, so every run
has points exactly there) and in the snap locations, against a reference at
tol 1e-12 (shooting) that is itself checked against collocation at tol 1e-10.
Two full-arch scenes show what the full arch costs: the symmetric snap scene on
it (its half-arch twin is the cheaper way to the same answer), and an off-centre
one with two snaps.
Also wall time and peak Python memory (tracemalloc). Writes a markdown table to
stdout and benchmarks/work_precision.md (and a compact one, the README's, to
work_precision_compact.md), and a log-log plot (error vs time) to
benchmarks/work_precision.png.

    python benchmarks/work_precision.py [--quick] [--plot-only] [--only SCENE ...]

The paper's discrete chain (``solver.model = "chain"``) runs the same scenes at
several N (and, on the hinge-hinge scene, stiffer stretching and a halved time
step), so that its error and cost sit on the same plot. Its error is
discretisation (O(1/N^2)) plus stretching (O(f/EA)), not a tolerance. The last
lines compare the two at equal error in P (1e-3): exact vs chain time.
"""
import argparse
import math
import pathlib
import time
import tracemalloc

import numpy as np

from results_log import MACHINE

from elastica_bvp import run

HERE = pathlib.Path(__file__).resolve().parent
WAYPOINTS = [0.0, 0.1, 0.2, 0.3, 0.45, 0.6]
# the off-centre scene's load sits exactly on a chain node at N = 31 (one node off
# centre) and N = 61 (two): e/R = Phi a, a = 2/(N - 1) = 1/15
OFFSET = math.radians(110) / 15
# no waypoint within 0.05 of its snaps (dy = 0.2016, 0.2207): P at a waypoint just
# before a snap measures when a run snaps (the chain's dynamics snap early), not its
# error in P; the snap column has that
OFFCENTRE_WAYPOINTS = [0.0, 0.1, 0.15, 0.3, 0.45, 0.6]
# (ends, Phi, waypoints, scene keys beyond the symmetric half arch's); the last two
# are on the full arch
SCENES = {
    "110deg mu=0.2": ({"support": "friction", "mu": 0.2}, 110, WAYPOINTS, {}),
    "110deg mu=0.4 (snap)": ({"support": "friction", "mu": 0.4}, 110, WAYPOINTS, {}),
    "110deg hinge-hinge": ({"support": "pinned"}, 110, WAYPOINTS, {}),
    "170deg hinge-hinge": ({"support": "pinned"}, 170, [0.0, 0.02, 0.04], {}),
    "110deg mu=0.4 (snap), full arch": ({"support": "friction", "mu": 0.4}, 110, WAYPOINTS,
                                        {"solver": {"model": "full"}}),
    "110deg mu=0.4 e/R=0.128 (two snaps)": ({"support": "friction", "mu": 0.4}, 110,
                                            OFFCENTRE_WAYPOINTS,
                                            {"load": {"offset": OFFSET}, "solver": {}}),
}


def on_full_arch(extra):
    return extra.get("solver", {}).get("model") == "full" or "offset" in extra.get("load", {})


def scene(ends, phi, path, tol, method, shots="closed", extra=None):
    extra = extra or {}
    solver = {"tol": tol, "method": method, "shots": shots,
              **({} if on_full_arch(extra) else {"follow": "symmetric"}),
              **extra.get("solver", {})}
    return {"arch": {"phi_deg": phi}, "ends": ends,
            "load": {"path": path, **extra.get("load", {})}, "solver": solver}


# (label, solver.method, solver.shots): closed-form shots are the default; the
# DOP853 rows show what they save, and how cost grows with tol without them
METHODS = [("shooting", "shooting", "closed"), ("shooting, DOP853 shots", "shooting", "integrate"),
           ("collocation", "collocation", "closed")]


def chain_scene(ends, phi, path, nodes, stretch=1e4, dt_factor=1.0, rate=0.02, extra=None):
    from elastica_bvp.chain.model import Chain
    dt = 0.0 if dt_factor == 1.0 else dt_factor * Chain(math.radians(phi), nodes,
                                                        stretch).stable_dt()
    return {"arch": {"phi_deg": phi}, "ends": ends,
            "load": {"path": path, **(extra or {}).get("load", {})},
            "solver": {"model": "chain"},
            "chain": {"nodes": nodes, "stretch": stretch, "dt": dt, "rate": rate,
                      "samples": 10}}


# chain variants (label, nodes, stretch EA, dt factor, loading rate); the extra ones
# on one scene: a halved time step, stiffer springs, and a 4x slower loading
CHAIN = [("N=17", 17, 1e4, 1.0, 0.02), ("N=33", 33, 1e4, 1.0, 0.02),
         ("N=65", 65, 1e4, 1.0, 0.02)]
CHAIN_EXTRA = {"110deg hinge-hinge": [("N=33, dt/2", 33, 1e4, 0.5, 0.02),
                                      ("N=65, EA=1e5", 65, 1e5, 1.0, 0.02),
                                      ("N=65, EA=1e5, rate/4", 65, 1e5, 1.0, 0.005)]}
# scenes whose chain runs differ from CHAIN: the symmetric scene on the full arch has
# the chain runs of its half-arch twin; the off-centre load needs N with a node there
CHAIN_FOR = {"110deg mu=0.4 (snap), full arch": [],
             "110deg mu=0.4 e/R=0.128 (two snaps)": [("N=31", 31, 1e4, 1.0, 0.02),
                                                     ("N=61", 61, 1e4, 1.0, 0.02)]}


def measure(sc, memory=True):
    """Wall time of a plain run; peak memory from a second, traced run (tracemalloc
    slows Python several-fold, so it must not be in the timed one)."""
    t0 = time.perf_counter()
    r = run(sc)
    wall = time.perf_counter() - t0
    peak = 0
    if memory:
        tracemalloc.start()
        run(sc)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return r, wall, peak


def at_waypoints(r, path, tol=1e-8):
    """P at each waypoint; a run lands on a waypoint to its tol (in dy/h <= 1), so a
    coarse run's point may sit up to ~tol away: that offset is part of its error."""
    out = []
    for w in path[1:]:
        d = np.abs(r.points["dy"] - w)
        i = int(np.argmin(d))
        out.append(r.points["P"][i] if d[i] < max(1e-6, 10 * tol) else np.nan)
    return np.array(out)


def snap_error(r, ref):
    """The largest error in dy_snap over the reference's snaps, in order; None
    without snaps; inf where the run has another number of snaps (a missed or an
    extra snap is no small error)."""
    s = [e["dy_snap"] for e in r.events if e["kind"] == "snap"]
    s0 = [e["dy_snap"] for e in ref.events if e["kind"] == "snap"]
    if not s0 and not s:
        return None
    if len(s) != len(s0):
        return math.inf
    return max(abs(a - b) for a, b in zip(s, s0))


def fmt_snap(serr):
    return "" if serr is None else "snap count differs" if math.isinf(serr) else f"{serr:.1e}"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true", help="tol 1e-4, 1e-6, 1e-8 only")
    ap.add_argument("--plot-only", action="store_true",
                    help="re-draw the plot from benchmarks/work_precision.md, without running")
    ap.add_argument("--only", nargs="+", metavar="SCENE", choices=list(SCENES),
                    help="run these scenes only (names as in the table); the tables keep "
                         "the other scenes' rows as written")
    args = ap.parse_args()
    if args.plot_only:
        plot(curves_from_rows(rows_from_table()))
        return
    tols = [1e-4, 1e-6, 1e-8] if args.quick else [10.0 ** -k for k in range(3, 11)]
    rows = []
    for name, (ends, phi, path, extra) in SCENES.items():
        if args.only and name not in args.only:
            continue
        ref, _, _ = measure(scene(ends, phi, path, 1e-12, "shooting", extra=extra), memory=False)
        chk, _, _ = measure(scene(ends, phi, path, 1e-10, "collocation", extra=extra),
                            memory=False)
        Pref = at_waypoints(ref, path)
        agree = float(np.nanmax(np.abs(at_waypoints(chk, path) / Pref - 1)))
        for method, solver_method, shots in METHODS:
            for tol in tols:
                r, wall, peak = measure(scene(ends, phi, path, tol, solver_method, shots, extra))
                err = float(np.nanmax(np.abs(at_waypoints(r, path, tol) / Pref - 1)))
                serr = snap_error(r, ref)
                nodes = int(np.nanmax(r.points["nodes"])) if method == "collocation" else ""
                rows.append((name, method, f"{tol:.0e}", err, serr, wall, peak / 2**20,
                             len(r.points), nodes, agree))
                print(f"{name:22s} {method:22s} tol {tol:.0e}  err_P {err:.2e}  "
                      f"t {wall:.2f}s", flush=True)
        variants = CHAIN_FOR.get(name, CHAIN + CHAIN_EXTRA.get(name, []))
        for label, nodes, stretch, dtf, rate in variants[:2] if args.quick else variants:
            r, wall, _ = measure(chain_scene(ends, phi, path, nodes, stretch, dtf, rate, extra),
                                 memory=False)
            err = float(np.nanmax(np.abs(at_waypoints(r, path) / Pref - 1)))
            serr = snap_error(r, ref)
            rows.append((name, "chain", label, err, serr, wall, float("nan"), len(r.points),
                         "", agree))
            print(f"{name:22s} chain       {label:14s} err_P {err:.2e}  t {wall:.2f}s "
                  f"({r.solver['steps']} steps, status {r.status})", flush=True)
    if args.only:       # the other scenes' rows as written, every scene in SCENES' order
        kept = [r for r in rows_from_table() if r[0] not in args.only]
        rows = [r for n in SCENES for r in (rows if n in args.only else kept) if r[0] == n]
    curves = curves_from_rows(rows)
    machine = MACHINE
    lines = ["| scene | method | tol / chain | max rel. error in P | error in dy_snap | wall [s] | "
             "peak mem [MiB] | points | max nodes | reference check |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for (n, m, tol, err, serr, wall, mem, pts, nodes, agree) in rows:
        lines.append(f"| {n} | {m} | {tol} | {err:.1e} | "
                     f"{fmt_snap(serr)} | {wall:.2f} | "
                     f"{'' if math.isnan(mem) else f'{mem:.1f}'} | {pts} | {nodes} | {agree:.1e} |")
    growth = []
    for (n, m), c in curves.items():
        c = sorted(c)
        t = np.array([w for w, e in c])
        e = np.array([max(e, 1e-16) for w, e in c])
        if len(c) > 2 and np.ptp(np.log10(e)) > 0:
            slope = np.polyfit(-np.log10(e), np.log(t), 1)[0]
            growth.append(f"- {n}, {m}: x{math.exp(slope):.2f} in time per extra digit")
    growth = [g for g in growth if ", chain" not in g]   # the chain has no tol to fit
    for (n, m), c in curves.items():
        t = {tol: w for (nn, mm, tol, err, serr, w, *_r) in rows if nn == n and mm == m}
        if "1e-04" in t and "1e-10" in t:
            growth.append(f"- {n}, {m}: tol 1e-4 -> 1e-10 costs x{t['1e-10'] / t['1e-04']:.2f} "
                          "(target <= 3)")
    ratio = []
    for n in SCENES:
        exact_t = [w for (nn, m, tol, err, serr, w, *_r) in rows
                   if nn == n and m != "chain" and err <= 1e-3]
        chain_ok = [(w, lab) for (nn, m, lab, err, serr, w, *_r) in rows
                    if nn == n and m == "chain" and err <= 1e-3]
        best_chain = min((r for r in rows if r[0] == n and r[1] == "chain"),
                         key=lambda r: r[3], default=None)
        if not exact_t or best_chain is None:
            continue
        if chain_ok:
            w, lab = min(chain_ok)
            ratio.append(f"- {n}: at error <= 1e-3 in P, the exact solver takes {min(exact_t):.2f} s "
                         f"and the chain ({lab}) {w:.1f} s: x{w / min(exact_t):.0f}")
        else:
            ratio.append(f"- {n}: no chain run reached 1e-3 in P (best {best_chain[3]:.1e} with "
                         f"{best_chain[2]}, {best_chain[5]:.1f} s, x{best_chain[5] / min(exact_t):.0f} "
                         f"the exact solver's {min(exact_t):.2f} s at 1e-3 or better)")
    compact = ["| scene | method | tol / chain | max rel. error in P | error in dy_snap | wall [s] |",
               "| --- | --- | --- | --- | --- | --- |"]
    for (n, m, tol, err, serr, wall, *_r) in rows:
        if m == "chain" or tol in ("1e-04", "1e-06", "1e-08", "1e-10"):
            compact.append(f"| {n} | {m} | {tol} | {err:.1e} | "
                           f"{fmt_snap(serr)} | {wall:.2f} |")
    (HERE / "work_precision_compact.md").write_text("\n".join(compact) + "\n")
    text = "\n".join(lines) + "\n\nCost per extra digit (fit of log time vs digits):\n\n" + \
        "\n".join(growth) + "\n\nExact solver vs the chain at equal error:\n\n" + \
        "\n".join(ratio) + f"\n\nMachine: {machine}\n"
    print(text)
    (HERE / "work_precision.md").write_text("# Work-precision\n\n" + text)
    plot(curves)


def rows_from_table(path=HERE / "work_precision.md"):
    """The rows of a written table, as main() makes them (to re-plot, or to keep
    the scenes that --only does not run)."""
    rows = []
    for line in path.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 10 or cells[0] in ("scene", "---"):
            continue
        n, m, tol, err, serr, wall, mem, pts, nodes, agree = cells
        serr = (None if not serr else math.inf if serr == "snap count differs"
                else float(serr))
        rows.append((n, m, tol, float(err), serr, float(wall),
                     float(mem) if mem else float("nan"), int(pts),
                     int(nodes) if nodes else "", float(agree)))
    return rows


def curves_from_rows(rows):
    """The (wall, error) curves to plot: one per scene and method, one per chain
    variant beyond the plain N series."""
    curves = {}
    for (name, method, label, err, _s, wall, *_r) in rows:
        key = (name, method if method != "chain" or "," not in label
               else "chain," + label.split(",", 1)[1])
        curves.setdefault(key, []).append((wall, err))
    return curves


# one colour per scene, one line style per method: 20 curves stay readable
STYLE = {"shooting": ("o", "-"), "shooting, DOP853 shots": ("d", "-."),
         "collocation": ("s", "--"), "chain": ("^", ":")}


def plot(curves, path=HERE / "work_precision.png"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    scenes = list(dict.fromkeys(n for n, _ in curves))
    colour = {n: f"C{i}" for i, n in enumerate(scenes)}
    fig, ax = plt.subplots(figsize=(7.6, 4.8), constrained_layout=True)
    for (n, m), c in curves.items():
        c = sorted(c)
        marker, ls = STYLE.get(m, STYLE["chain"])
        ax.loglog([w for w, e in c], [max(e, 1e-16) for w, e in c], marker=marker, ls=ls,
                  color=colour[n], ms=4, lw=1.2, alpha=0.9 if m in STYLE else 0.5)
    handles = [Line2D([], [], color=colour[n], lw=2, label=n) for n in scenes]
    handles += [Line2D([], [], color="k", marker=mk, ls=ls, label=m)
                for m, (mk, ls) in STYLE.items()]
    ax.legend(handles=handles, fontsize=7, loc="center left", bbox_to_anchor=(1.01, 0.5))
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("max relative error in P at fixed dy")
    ax.set_title("work-precision (reference: shooting at tol 1e-12); chain variants faint",
                 fontsize=9)
    ax.grid(alpha=0.3, which="both")
    fig.savefig(path, dpi=130)


if __name__ == "__main__":
    main()
