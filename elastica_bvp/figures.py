"""The seed paper's figures, one spec file each (examples/figures/*.toml), one command each:

    elastica-bvp figure examples/figures/fig4a.toml --out out/

A spec names the figure and may set ``tol`` and the figure's own parameters
(``[params]``); ``--coarse`` swaps in coarse settings for a fast check. Axes use
the paper's scaling; linear-theory lines are drawn where the paper has them.
"""
from __future__ import annotations

import math
import pathlib
import tomllib

import numpy as np

from . import linear
from .plots import force_curve, subplots
from .runner import run


def _scene(phi_deg, path, tol, **ends):
    return {"arch": {"phi_deg": phi_deg}, "ends": ends, "load": {"path": list(path)},
            "solver": {"tol": tol}}


def _curve(ax, r, **kw):
    """P vs dy of a run, broken at snaps, with the snaps drawn as vertical jumps."""
    cuts = [i for i, row in enumerate(r.points.rows) if row.get("landing")] + [len(r.points)]
    start, label = 0, kw.pop("label", None)
    for c in cuts:
        ax.plot(*force_curve(r, start, c), label=label, **kw)
        label, start = None, c
    for e in r.events:
        if e["kind"] == "snap":
            ax.plot([e["dy_snap"]] * 2, [e["P_before"], e["P_after"]], ":", color=kw.get("color"))


def _inset_shapes(fig, ax, r, dys, rect, color):
    ins = ax.inset_axes(rect)
    for d in dys:
        x, y = r.shapes(d)
        ins.plot(x, y, color=color, lw=1)
    ins.axhline(0, color="k", lw=1)
    ins.set_aspect("equal")
    ins.set_xticks([])
    ins.set_yticks([])
    return ins


def _finish_force_axes(ax, title, loc="best"):
    """The paper's force-displacement axes: P L^2/B against dy/L from the origin."""
    ax.set_xlabel(r"$\Delta_y/L$")
    ax.set_ylabel(r"$PL^2/B$")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc=loc)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)


def _shape_insets(fig, ax, r, left_dys, right_dys, color):
    """Two shape insets in the upper corners of a force plot."""
    _inset_shapes(fig, ax, r, left_dys, [0.05, 0.62, 0.3, 0.33], color)
    _inset_shapes(fig, ax, r, right_dys, [0.62, 0.62, 0.33, 0.33], color)


def fig2a(p, tol, out_dir):
    """Phase diagram from the exact solver: a phase sweep on all cores, streamed to
    ``<out>/fig2a_sweep/`` (rerunning resumes it)."""
    from .plots import sweep_map
    from .sweep import load_sweep, points, read_results, run_sweep
    n = int(p.get("n", 60))
    sweep = load_sweep({"kind": "phase", "tol": tol, "name": "Fig. 2a: phase diagram "
                        "(exact elastica at small indentation; lines: linear theory)",
                        "base": {"arch": {"phi_deg": 90},
                                 "ends": {"support": "friction", "mu": 0.2}},
                        "grid": {"arch.phi_deg": {"start": 20, "stop": 178, "num": n},
                                 "ends.mu": {"start": 0.0, "stop": 1.2, "num": n}},
                        "plot": {"x": "arch.phi_deg", "y": "ends.mu", "color": "phase"}})
    folder = pathlib.Path(out_dir) / f"fig2a_sweep_{n}"
    run_sweep(sweep, folder, progress=False)
    done = read_results(folder / "results.jsonl")
    return sweep_map(sweep, [done[k] for k, _ in points(sweep)])


def fig2b(p, tol, out_dir):
    mu = float(p.get("mu", 0.2))
    cases = [("(i) unfolding", 90.0, "tab:blue"), ("(ii) folding", 170.0, "tab:green"),
             ("(iii) pinning", 150.0, "tab:red")]
    fig, ax = subplots(figsize=(6.4, 4.6))
    ins = ax.inset_axes([0.12, 0.52, 0.38, 0.42])
    runs, top = {}, 0.0
    for name, phi_deg, c in cases:
        h = (1 - math.cos(math.radians(phi_deg))) / math.radians(phi_deg)
        r = run(_scene(phi_deg, [0, float(p.get("dy_max_frac", 0.85)) * h], tol,
                       support="friction", mu=mu))
        runs[name] = r
        _curve(ax, r, color=c, lw=1.8, label=f"{name}, Φ = {phi_deg:g}°"
               + ("" if r.status == 0 else f" (stops: {r.events[-1]['kind']})"))
        phi = math.radians(phi_deg)
        # the drawn curve (plots.force_curve) up to its first point past the inset's
        # edge, which clips it there: the computed points alone stop short of it
        x, y = force_curve(r)
        k = int(np.searchsorted(x, 0.05)) + 1
        ins.plot(x[:k], y[:k] / phi**2, color=c, lw=1.5)
        K = {"unfolding": linear.K_plus(phi, mu), "folding": linear.K_minus(phi, mu),
             "pinning": linear.K_pin(phi)}[linear.phase(phi, mu)]
        ins.plot([0, 0.05], [0, float(K) * 0.05 / phi**2], "--", color=c, lw=1)
        top = max(top, float(K) * 0.05 / phi**2, float(np.interp(0.05, x, y)) / phi**2)
    ins.set_xlim(0, 0.05)
    ins.set_ylim(0, 1.05 * top)
    ins.set_xlabel(r"$\Delta_y/L$", fontsize=7)
    ins.set_ylabel(r"$PL^2/B\Phi^2$", fontsize=7)
    ins.tick_params(labelsize=6)
    ins.set_title("small indentation; dashed: linear theory", fontsize=6)
    ax.set_xlabel(r"$\Delta_y/L$")
    ax.set_ylabel(r"$PL^2/B$")
    ax.set_title(f"Fig. 2b: force-displacement at μ = {mu:g} (exact elastica)", fontsize=10)
    # between the unfolding curve below and the pinned one above
    ax.legend(fontsize=7, loc="center right", bbox_to_anchor=(1.0, 0.33))
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=0)
    fig._runs = runs
    return fig


def fig2c(p, tol, out_dir):
    mu = float(p.get("mu", 0.2))
    fig, axs = subplots(1, 3, figsize=(10, 3.4))
    for ax, (name, phi_deg, c) in zip(axs, [("(i) unfolding", 90.0, "tab:blue"),
                                           ("(ii) folding", 170.0, "tab:green"),
                                           ("(iii) pinning", 150.0, "tab:red")]):
        h = (1 - math.cos(math.radians(phi_deg))) / math.radians(phi_deg)
        r = run(_scene(phi_deg, [0, 0.85 * h], tol, support="friction", mu=mu))
        top = float(np.max(r.points["dy"]))
        for i, d in enumerate(np.linspace(0, top, 4)):
            x, y = r.shapes(d)
            ax.plot(x, y, color=c, alpha=0.35 + 0.65 * i / 3, lw=1.5,
                    label=rf"({i + 1}) $\Delta_y/L$={d:.2f}")
        ax.axhline(0, color="k", lw=1.5)
        ax.set_aspect("equal")
        ax.set_title(f"{name}, Φ = {phi_deg:g}°", fontsize=9)
        ax.legend(fontsize=6, loc="upper right")
    fig.suptitle(f"Fig. 2c: shapes at increasing indentation, μ = {mu:g}", fontsize=10)
    return fig


def _fig3(kind):
    def make(p, tol, out_dir):
        ks = [0.0, 1.0, 10.0, 100.0, np.inf]
        phi = np.radians(np.linspace(1, 179.5, 500))
        fig, ax = subplots(figsize=(6.0, 4.2))
        for k in ks:
            y = (linear.K_el(phi, k) / linear.K_pin(phi) if kind == "a"
                 else linear.dx_over_dy(phi, k))
            ax.plot(np.degrees(phi), y, label=f"k = {k:g}")
        # the exact elastica at a small indentation, as dots on the lines
        check = [float(v) for v in p.get("check_phi_deg", [30, 90, 150])]
        for k in (0.0, 10.0):
            for d in check:
                ph = math.radians(d)
                dy = 1e-4 * (1 - math.cos(ph)) / ph
                sup = {"support": "spring", "k": k} if k else {"support": "frictionless"}
                r = run(_scene(d, [0, dy], tol, **sup))
                val = (r.points["P"][-1] / dy / float(linear.K_pin(ph)) if kind == "a"
                       else r.points["dx"][-1] / dy)
                ax.plot([d], [val], "ko", ms=4, mfc="none")
        ax.plot([], [], "ko", mfc="none", label="exact elastica, Δy = 1e-4 h")
        ax.axvline(np.degrees(linear.phi_c()), color="0.5", ls=":", lw=0.8)
        ax.set_xlabel(r"$\Phi$ [deg]")
        ax.set_ylabel(r"$K_{el}/K_{pin}$" if kind == "a" else r"$\Delta_x/\Delta_y$")
        if kind == "a":
            ax.set_yscale("log")
        ax.set_title(f"Fig. 3{kind}: linear theory, spring ends", fontsize=10)
        ax.legend(fontsize=7)
        ax.grid(alpha=0.3)
        return fig
    return make


def _fig4_runs(p, tol):
    h = (1 - math.cos(math.radians(110))) / math.radians(110)
    top = float(p.get("dy_max", 0.6))
    r02 = run(_scene(110, [0, top], tol, support="friction", mu=0.2))
    r04 = run(_scene(110, [0, top], tol, support="friction", mu=0.4))
    hh = run(_scene(110, [0, min(top, 0.95 * h)], tol, support="pinned"))
    return r02, r04, hh


def fig4a(p, tol, out_dir):
    r02, r04, hh = _fig4_runs(p, tol)
    fig, ax = subplots(figsize=(6.4, 4.6))
    _curve(ax, hh, color="0.3", ls="--", lw=1.2, label="hinge-hinge")
    _curve(ax, r02, color="tab:red", lw=1.8, label="μ = 0.2 (unfolding)")
    _curve(ax, r04, color="tab:blue", lw=1.8, label="μ = 0.4 (pinning, then snap)")
    _shape_insets(fig, ax, r04, [0.1, 0.3], [0.4, 0.55], "tab:blue")
    _finish_force_axes(ax, "Fig. 4a: Φ = 110°", "center right")
    return fig


def fig4b(p, tol, out_dir):
    r02, r04, hh = _fig4_runs(p, tol)
    fig, ax = subplots(figsize=(6.4, 4.2))
    for r, c, lab in ((r02, "tab:red", "μ = 0.2"), (r04, "tab:blue", "μ = 0.4")):
        ok = r.points["fy"] > 0
        ax.plot(r.points["dy"][ok], np.abs(r.points["fx_over_fy"][ok]), color=c, lw=1.8,
                label=lab)
    ok = hh.points["fy"] > 0
    ax.plot(hh.points["dy"][ok], np.abs(hh.points["fx_over_fy"][ok]), ":", color="k",
            label="hinge-hinge")
    for e in r04.events:
        if e["kind"] == "snap":
            ax.plot([e["dy_snap"]], [0.4], "*", color="tab:blue", ms=12, label="snap point")
    ax.axhline(float(linear.mu_unfold_pin(math.radians(110))), color="0.5", lw=0.8, ls="--",
               label=r"linear theory $C_{xy}/C_{xx}$")
    ax.set_xlabel(r"$\Delta_y/L$")
    ax.set_ylabel(r"$|F_x/F_y|$")
    ax.set_title("Fig. 4b: friction ratio at the ends, Φ = 110°", fontsize=10)
    ax.legend(fontsize=7)
    ax.set_xlim(left=0)
    return fig


def _fig5(mu):
    def make(p, tol, out_dir):
        top = float(p.get("dy_max", 0.3 if mu < 0.3 else 0.45))
        r = run(_scene(110, [0, top, 0], tol, support="friction", mu=mu))
        phi = math.radians(110)
        fig, ax = subplots(figsize=(6.0, 4.4))
        _curve(ax, r, color="tab:blue", lw=1.8, label=f"exact elastica, μ = {mu:g}")
        x = np.array([0, 0.06])
        if linear.phase(phi, mu) == "unfolding":
            ax.plot(x, float(linear.K_plus(phi, mu)) * x, "--", color="k",
                    label=r"$K_+(\mu)$ (push)")
            ax.plot(x, float(linear.K_minus(phi, mu)) * x, "-", color="k", lw=1,
                    label=r"$K_+(-\mu) = K_-(\mu)$ (release)")
        else:
            ax.plot(x, float(linear.K_pin(phi)) * x, "--", color="k", label=r"$K_{pin}$")
        ax.set_xlabel(r"$\Delta_y/L$")
        ax.set_ylabel(r"$PL^2/B$")
        ax.set_title(f"Fig. 5{'a' if mu < 0.3 else 'b'}: push and release, Φ = 110°",
                     fontsize=10)
        ax.legend(fontsize=7)
        ax.set_xlim(left=0)
        ax.set_ylim(bottom=0, top=1.1 * float(np.max(r.points["P"])))
        return fig
    return make


# panel (c) of Fig. 5d: how each off-centre push snaps (label, colour, marker)
SNAP_CLASSES = {
    "one": ("one snap, both ends slip", "tab:purple", "o"),
    "split": ("two snaps, far end first", "tab:blue", "s"),
    "slides": ("far end slips from the start", "0.6", "^"),
    "other": ("other", "tab:red", "x"),
}


def _snap_class(r):
    """How a push snaps: one snap setting both ends slipping, two snaps whose
    first sets one end slipping alone, a far end slipping from dy = 0, or other."""
    slips = [e for e in r.events if e["kind"] == "stick_to_slip"]
    if slips and slips[0]["dy"] <= 1e-12:
        return "slides"
    snaps = [e for e in r.events if e["kind"] == "snap"]
    both = [s["ends_slipping"] in (["both"], ["left", "right"]) for s in snaps]
    if both == [True]:
        return "one"
    if len(snaps) == 2 and both == [False, True]:
        return "split"
    return "other"


def fig5d(p, tol, out_dir):
    """(a) P against dy, centred and at two offsets: the caption's e/R = 0.077
    (one snap in the exact model) and e/R = 0.128 (two). (b) Every snap of a scan
    over e/R: where it happens and which ends it sets slipping. (c) How the push
    snaps on a grid of mu and e/R (``_snap_class``). ``params``: ``offset``
    (0.077), ``split_offset`` (0.128), ``scan`` (number of offsets, 17; 8 under
    --coarse, which also keeps every third grid point), ``scan_max`` (0.2),
    ``dy_max`` (0.6), ``map_mus`` (0.36 to 0.6), ``map_offsets`` (0 to 0.3 by
    0.025)."""
    off, off2 = float(p.get("offset", 0.077)), float(p.get("split_offset", 0.128))
    n = int(p.get("n", p.get("scan", 17)))
    sc = _scene(110, [0, float(p.get("dy_max", 0.6))], tol, support="friction", mu=0.4)

    def at(e, mu=None):
        s = sc if mu is None else {**sc, "ends": {**sc["ends"], "mu": mu}}
        return run({**s, "load": {**s["load"], "offset": e}} if e else s)

    cen, r, r2 = at(0.0), at(off), at(off2)
    fig, (ax, bx, cx) = subplots(1, 3, figsize=(15.0, 4.6),
                                     gridspec_kw={"width_ratios": [1.25, 1, 0.8]})
    _curve(ax, cen, color="0.5", lw=1.2, ls="--", label="e/R = 0")
    _curve(ax, r, color="tab:purple", lw=1.8, label=f"e/R = {off:g} (one snap)")
    _curve(ax, r2, color="tab:orange", lw=1.4, label=f"e/R = {off2:g} (two snaps)")
    _shape_insets(fig, ax, r2, [0.15, 0.2], [0.215, 0.3], "tab:orange")
    _finish_force_axes(ax, "Fig. 5d: off-centre indentation, Φ = 110°, μ = 0.4",
                       "center right")
    # (b) the snaps of a scan over the offset
    colors = {("left", "right"): "tab:purple", ("left",): "tab:blue", ("right",): "tab:red"}
    names = {("left", "right"): "both ends slip", ("left",): "far end (left) slips",
             ("right",): "near end (right) slips"}
    seen = set()
    for e_r in np.linspace(0.0, float(p.get("scan_max", 0.2)), n):
        res = at(float(e_r))
        for i, ev in enumerate(e for e in res.events if e["kind"] == "snap"):
            slipping = ev.get("ends_slipping", [])
            # the centred scene runs on the half arch, whose snaps list "both"
            key = ("left", "right") if "both" in slipping else \
                tuple(x for x in ("left", "right") if x in slipping)
            key = key if key in colors else ("left", "right")
            # open: no mode pair obeyed friction on the way, the jump's route is the
            # sequential rules' fallback (friction_rules.py); the landing is admissible
            obeys = ev.get("path_obeys_friction", True)
            bx.plot([e_r], [ev["dy_snap"]], "o" if i == 0 else "s", color=colors[key], ms=6,
                    mfc=colors[key] if obeys else "none",
                    label=None if key in seen else names[key])
            seen.add(key)
            if not obeys and "fallback" not in seen:
                bx.plot([], [], "o", color="0.3", mfc="none", ms=6,
                        label="open: jump route not fixed by statics")
                seen.add("fallback")
    bx.axvline(off, color="0.4", lw=0.8, ls=":")
    bx.text(off, bx.get_ylim()[1], " the paper's e/R", fontsize=7, va="top", color="0.3")
    bx.set_xlabel("e/R (load point toward the right end)")
    bx.set_ylabel(r"$\Delta_y/L$ at the snap (o first, □ second)")
    bx.set_title("(b) the snaps against the offset", fontsize=10)
    bx.legend(fontsize=7, loc="lower left")
    # (c) how the push snaps, on a grid of mu and e/R
    coarse = n <= 8
    mus = [float(m) for m in p.get("map_mus", [0.36, 0.38, 0.4, 0.45, 0.5, 0.6])]
    offs = [float(e) for e in p.get("map_offsets", np.arange(0.0, 0.3001, 0.025))]
    if coarse:
        mus, offs = mus[::3], offs[::3]
    drawn = set()
    for mu in mus:
        for e_r in offs:
            kind = _snap_class(at(e_r, mu))
            label, color, marker = SNAP_CLASSES[kind]
            cx.plot([mu], [e_r], marker, color=color, ms=6,
                    label=None if kind in drawn else label)
            drawn.add(kind)
    cx.plot([0.4], [off], "*", color="k", ms=12, mfc="none",
            label=f"the paper: μ = 0.4, e/R = {off:g}")
    cx.set_xlabel("μ")
    cx.set_ylabel("e/R")
    cx.set_title("(c) how the push snaps, Φ = 110°", fontsize=10)
    cx.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.13), ncol=2,
              frameon=False)
    return fig


FIGURES = {"fig2a": fig2a, "fig2b": fig2b, "fig2c": fig2c, "fig3a": _fig3("a"),
           "fig3b": _fig3("b"), "fig4a": fig4a, "fig4b": fig4b, "fig5a": _fig5(0.2),
           "fig5b": _fig5(0.4), "fig5d": fig5d}
COARSE_TOL = 1e-5


def render(spec, out=None, fmt="png", coarse=False):
    """Render the figure a spec file names; returns the written path(s)."""
    path = pathlib.Path(spec)
    try:
        raw = tomllib.loads(path.read_text())
    except OSError as exc:
        raise ValueError(f"cannot read figure file {spec}: {exc.strerror or exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ValueError(f"figure file {spec} is not valid TOML: {exc}") from None
    for k in raw:
        if k not in ("figure", "tol", "params", "name", "description"):
            raise ValueError(f"unknown key {k!r} in {spec} (known: figure, tol, params)")
    name = raw.get("figure")
    if name not in FIGURES:
        raise ValueError(f"figure must be one of {', '.join(FIGURES)}, got {name!r}")
    tol = raw.get("tol", 1e-8)
    if isinstance(tol, bool) or not isinstance(tol, (int, float)) or not 1e-12 <= tol <= 1e-3:
        raise ValueError(f"tol must be a number in [1e-12, 1e-3], got {tol!r}")
    params = dict(raw.get("params", {}))
    if coarse:
        tol = max(tol, COARSE_TOL)
        params["n"] = min(int(params.get("n", 8)), 8)
    target = pathlib.Path(out) if out else pathlib.Path("out")
    if target.suffix.lower() in (".png", ".pdf", ".svg"):
        file = target
    else:
        file = target / f"{name}.{fmt}"
    fig = FIGURES[name](params, tol, file.parent)
    file.parent.mkdir(parents=True, exist_ok=True)
    tmp = file.with_name(f".{file.stem}.tmp{file.suffix}")
    fig.savefig(tmp, dpi=140)
    tmp.replace(file)
    return [file]
