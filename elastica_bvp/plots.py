"""Figures of a run and of a sweep: force-displacement with events, shapes, maps. Matplotlib
figures made without pyplot (no backend, no screen)."""
from __future__ import annotations

import math

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from . import linear

_EVENT_STYLE = {"stick_to_slip": ("o", "tab:orange"), "slip_to_stick": ("s", "tab:green"),
                "fold": ("D", "tab:purple"), "limit_point": ("^", "tab:brown"),
                "branch_point": ("*", "tab:red"), "lift_off": ("v", "tab:gray"),
                "substrate_contact": ("X", "k"), "self_contact": ("X", "tab:pink"),
                "rolling_contact": ("P", "tab:olive"), "unroll": ("P", "tab:cyan"),
                "ends_separate": ("h", "tab:pink"), "method_switch": ("x", "k"),
                "handoff": ("d", "tab:orange"), "handback": ("d", "tab:blue"),
                "handback_declined": ("d", "0.55"), "end_pressed": ("p", "tab:olive"),
                "end_released": ("p", "tab:cyan"), "lying_contact": ("H", "tab:olive"),
                "lying_released": ("H", "tab:cyan"), "max_force": ("_", "k"),
                "indenter_lift_off": ("v", "tab:purple"), "touch_down": ("^", "tab:gray")}


def subplots(*args, figsize=None, **kw):
    """A figure and its axes, made without pyplot: no backend is chosen (a notebook
    keeps its own, and shows a returned figure), and nothing stays registered, so
    the figures of a long sweep of runs do not pile up in memory."""
    fig = Figure(figsize=figsize, layout="constrained")
    return fig, fig.subplots(*args, **kw)


def _linear_slope(scene):
    """The linear theory's small-indentation slope for the scene's first branch,
    or None where the theory does not apply (off-centre load, unlike or clamped ends)."""
    if not scene.symmetric or scene.support == "clamped":
        return None, None
    phi = scene.phi
    if scene.support == "pinned":
        return float(linear.K_pin(phi)), "K_pin"
    if scene.support == "spring":
        return float(linear.K_el(phi, scene.k)), f"K_el(k={scene.k:g})"
    mu = scene.mu if scene.support == "friction" else 0.0
    ph = linear.phase(phi, mu)
    if ph == "pinning":
        return float(linear.K_pin(phi)), "K_pin"
    K = linear.K_plus(phi, mu) if ph == "unfolding" else linear.K_minus(phi, mu)
    return float(K), "K_+" if ph == "unfolding" else "K_-"


def _model_label(result):
    if result.scene.model == "chain":
        return f"discrete chain, N = {result.scene.chain['nodes']}"
    return "exact elastica"


HERMITE_POINTS = 16     # drawn per interval between two computed points
HERMITE_MAX_TURN = 1.0  # rad between a tangent and its chord: beyond, draw the chord


def force_curve(result, start: int = 0, stop: int | None = None):
    """(dy, P) to draw for the rows start:stop: each interval between two computed
    points is a cubic Hermite curve through them, with the path's own tangents at
    both (each row's ``stiffness``, from the continuation), so that the curve between
    steps is the elastica's to O(h^4) rather than a chord. An interval is drawn as
    its chord where a row has no tangent (chain rows), where
    the model changes across it (a stick/slip or contact transition: a true kink),
    or where a tangent turns more than HERMITE_MAX_TURN from the chord."""
    rows = result.points.rows[start:stop]
    states = result._states[start:stop] if len(result._states) == len(result.points) else None
    dy = np.array([r["dy"] for r in rows], dtype=float)
    P = np.array([r["P"] for r in rows], dtype=float)
    if len(rows) < 2:
        return dy, P
    # tangents are compared in the figure's proportions, where angles are what one sees
    span = np.array([max(float(np.nanmax(result.points[k]) - np.nanmin(result.points[k])),
                         1e-12) for k in ("dy", "P")])
    xs, ys = [dy[:1]], [P[:1]]
    for i in range(len(rows) - 1):
        p0, p1 = np.array([dy[i], P[i]]) / span, np.array([dy[i + 1], P[i + 1]]) / span
        chord = p1 - p0
        length = float(np.linalg.norm(chord))
        d = [rows[k].get("stiffness") for k in (i, i + 1)]
        same = states is not None and states[i][0] is states[i + 1][0]
        tangents = []
        if same and length > 0 and all(v is not None for v in d):
            for slope in d:   # the direction (1, dP/d dy), or (0, 1) where vertical
                if math.isnan(slope):
                    break
                v = np.array([1.0, slope] if math.isfinite(slope) else [0.0, 1.0]) / span
                v = v / np.linalg.norm(v) * (1.0 if v @ chord >= 0 else -1.0)  # no sense
                if np.arccos(min(1.0, float(v @ chord) / length)) > HERMITE_MAX_TURN:
                    break
                tangents.append(v)
        if len(tangents) == 2:
            tau = np.linspace(0.0, 1.0, HERMITE_POINTS + 1)[1:, None]
            h00, h10 = 2 * tau**3 - 3 * tau**2 + 1, tau**3 - 2 * tau**2 + tau
            h01, h11 = -2 * tau**3 + 3 * tau**2, tau**3 - tau**2
            c = (h00 * p0 + h10 * length * tangents[0] + h01 * p1
                 + h11 * length * tangents[1]) * span
            c[-1] = dy[i + 1], P[i + 1]          # the computed point itself, unrounded
            xs.append(c[:, 0])
            ys.append(c[:, 1])
        else:
            xs.append(dy[i + 1:i + 2])
            ys.append(P[i + 1:i + 2])
    return np.concatenate(xs), np.concatenate(ys)


def force_figure(result):
    sc = result.scene
    fig, ax = subplots(figsize=(6.4, 4.4))
    pts = result.points
    dy, P = pts["dy"], pts["P"]
    xl, yl = r"$\Delta_y/L$", r"$PL^2/B$"   # the paper's axes, either control
    # break the line at snaps so that jumps are drawn as jumps, not as slopes
    # and at a hand-off to the chain (solver.dead_end = "chain"), drawn in its own colour
    chain = [r.get("model") == "chain" and sc.model != "chain" for r in pts.rows]
    cuts = [i for i, r in enumerate(pts.rows) if r.get("landing")
            or (i and chain[i] != chain[i - 1])]
    start, labelled = 0, set()
    for c in cuts + [len(dy)]:
        if c > start:
            later = chain[start]
            label = (f"discrete chain, N = {sc.chain['nodes']}, after the dead end" if later
                     else _model_label(result))
            ax.plot(*force_curve(result, start, c), "-",
                    color="tab:orange" if later else "tab:blue",
                    lw=1.8, label=None if label in labelled else label)
            labelled.add(label)
        start = c
    for k, br in enumerate(result.unstable):
        ax.plot(br["dy"], br["P"], ":", color="0.55", lw=1.2,
                label="unstable branch (snap)" if k == 0 else None)
    for e in result.events:
        if e["kind"] == "snap":
            xs = e["dy_snap"]
            # the chain's dynamic snap lands a little later in dy (dy_landing)
            ax.annotate("", xy=(e.get("dy_landing", xs), e["P_after"]),
                        xytext=(xs, e["P_before"]),
                        arrowprops=dict(arrowstyle="->", color="tab:red", lw=1.5))
            ax.plot([xs], [e["P_before"]], "o", color="tab:red", ms=5, zorder=3)
            ax.text(xs, e["P_before"], f"  snap, ΔP={e['force_drop']:.3g}", color="tab:red",
                    va="bottom", fontsize=8)
        elif e["kind"] in _EVENT_STYLE:
            m, c = _EVENT_STYLE[e["kind"]]
            # above the curves and ringing a snap's dot: a slip that sets off a snap
            # sits where the snap starts
            ax.plot([e["dy"]], [e["P"]], m, color=c, ms=9, mfc="none", mew=1.5, zorder=4)
    for kind, (m, c) in _EVENT_STYLE.items():
        if any(e["kind"] == kind for e in result.events):
            ax.plot([], [], m, color=c, ms=9, mfc="none", mew=1.5,
                    label=kind.replace("_", " "))
    K, name = _linear_slope(sc)
    if K is not None:
        xm = 0.25 * float(np.nanmax(dy)) if len(dy) else 0.0
        ax.plot([0, xm], [0, K * xm], "--", color="k", lw=1,
                label=f"linear theory, {name}={K:.4g}")
    ax.set_xlabel(xl)
    ax.set_ylabel(yl)
    title = sc.name or f"Φ = {sc.phi_deg:g}°, {sc.support}" + (
        f", μ = {sc.mu:g}" if sc.mu is not None else "") + (
        f", k = {sc.k:g}" if sc.k is not None else "")
    ax.set_title(title + ("" if result.success else f"  [status {result.status}]"), fontsize=10)
    ax.set_xlim(left=0)
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(P)) if len(P) else 0.0))
    ax.legend(fontsize=8, loc="best")
    ax.grid(alpha=0.3)
    return fig


def _legs(result):
    """Each row's leg of the loading path: k for the leg that runs to waypoint k. A leg
    ends at the first row on its waypoint (the protocol lands on waypoints exactly;
    a snap-back in dy within a leg does not end it)."""
    path = list(result.scene.path)
    ctrl = result.points["P" if result.scene.control == "force" else "dy"]
    legs, k = [], 1
    for c in ctrl:
        legs.append(k)
        if k < len(path) - 1 and abs(c - path[k]) <= 1e-9 * max(1.0, abs(path[k])):
            k += 1
    return legs


def shape_rows(result, count: int = 6):
    """The rows whose shapes the figure draws: ``count`` of them, evenly spaced along
    the path's travel in dy (so that a push and its release each get their share,
    in the order they were run), each the row nearest its place. A path that comes
    back to where it started leaves out its last shape, the first one again."""
    dy = result.points["dy"]
    travel = np.concatenate([[0.0], np.cumsum(np.abs(np.diff(dy)))])
    path = result.scene.path
    closed = len(path) > 2 and abs(path[-1] - path[0]) <= 1e-12 * max(1.0, abs(path[1]))
    places = np.linspace(0.0, travel[-1], count + 1)[:-1] if closed else \
        np.linspace(0.0, travel[-1], count)
    return [int(np.argmin(np.abs(travel - t))) for t in places]


def _first_touch(result):
    """The point (x, y) of the run's first self contact that says where it is, or
    else of its first rod held on the substrate, and what it is; or None: where
    the arms meet, or a rod comes down beside its end, the picture is small, and
    a second panel zooms on it."""
    for kind, ends, what in (("self_contact", None, "the first self contact"),
                             ("substrate_contact", "rod on substrate",
                              "a rod held on the substrate")):
        for e in result.events:
            where = e.get("where") or {}
            if (e["kind"] == kind and "x" in where and "y" in where
                    and (ends is None or (e.get("ends") == ends and e.get("followed")))):
                return float(where["x"]), float(where["y"]), what
    return None


def shapes_figure(result, count: int = 6):
    touch = _first_touch(result)
    if touch is None:
        fig, ax = subplots(figsize=(8.4, 3.8))
        zoom = None
    else:
        fig, (ax, zoom) = subplots(1, 2, figsize=(10.0, 3.8),
                                       gridspec_kw={"width_ratios": [1.6, 1.0]})
    dy = result.points["dy"]
    cmap = matplotlib.colormaps["viridis"]
    # after a dead end handed to the chain (solver.dead_end), some shapes are the chain's
    handed = result.scene.model != "chain" and any(
        row.get("model") == "chain" for row in result.points.rows)
    path, legs = list(result.scene.path), _legs(result)
    reverses = any((b - a) * (c - b) < 0 for a, b, c in zip(path, path[1:], path[2:]))
    rows = shape_rows(result, count)
    for i, j in enumerate(rows):
        x, y = result.shape_of_row(j)
        row = result.points.rows[j]
        c = cmap(i / max(len(rows) - 1, 1))
        states = row["state"] if row["state_left"] == row["state_right"] else \
            f"{row['state_left']}/{row['state_right']}"
        if handed and row.get("model") == "chain":
            states += ", chain"
        if reverses:
            k = legs[j]
            states += ", push" if path[k] > path[k - 1] else ", release"
        # a start at dy = 1e-16 (rounding) is the stress-free arch: say 0
        at = dy[j] if abs(dy[j]) > 1e-12 else 0.0
        ax.plot(x, y, color=c, lw=1.6, label=rf"$\Delta_y/L$ = {at:.3g} ({states})")
        ax.plot([row["x_p"]], [result.scene.height - dy[j]], "v", color=c, ms=5)
        if zoom is not None:
            zoom.plot(x, y, color=c, lw=1.2)
    ax.axhline(0.0, color="k", lw=2)
    ax.set_aspect("equal")
    ax.set_xlabel("x / L")
    ax.set_ylabel("y / L")
    if zoom is not None:
        # a box of 0.2 L about the first contact; the substrate in view where
        # the contact is within 0.08 of it
        h = 0.1
        x0, y0 = touch[0], max(touch[1], h - 0.02)
        zoom.axhline(0.0, color="k", lw=2)
        zoom.plot([touch[0]], [touch[1]], "x", color="tab:red", ms=8, mew=2)
        zoom.set_xlim(x0 - h, x0 + h)
        zoom.set_ylim(y0 - h, y0 + h)
        zoom.set_aspect("equal")
        zoom.set_xlabel("x / L")
        zoom.set_title(f"{touch[2]}, ({touch[0]:.3g}, {touch[1]:.3g})", fontsize=9)
        ax.add_patch(Rectangle((x0 - h, y0 - h), 2 * h, 2 * h, fill=False, ls=":",
                                   color="tab:red"))
    # (constrained layout makes room for it, between the panels)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    model = (f"exact elastica; discrete chain, N = {result.scene.chain['nodes']}, after the "
             "dead end" if handed else _model_label(result))
    ax.set_title(f"shapes ({model}); ▼ the indented point", fontsize=10)
    return fig


PHASE_COLORS = {"unfolding": "tab:blue", "folding": "tab:green", "pinning": "tab:red",
                "undetermined": "k"}


def phase_boundaries(ax, phi_max_deg=180.0, mu_max=1.2):
    """The linear theory's phase boundaries (paper Eqs. 24-25), Phi_c and mu_c."""
    phic = float(np.degrees(linear.phi_c()))
    p1 = np.linspace(1.0, phic - 1e-6, 400)
    ax.plot(p1, linear.mu_unfold_pin(np.radians(p1)), "k-", lw=1.5,
            label=r"$\mu = C_{xy}/C_{xx}$")
    if phi_max_deg > phic:          # a map that stops short of Phi_c does not show it
        p2 = np.linspace(phic + 1e-6, min(phi_max_deg, 180.0), 200)
        ax.plot(p2, linear.mu_fold_pin(np.radians(p2)), "k--", lw=1.5,
                label=r"$\mu = -C_{xy}/C_{xx}$")
        ax.axvline(phic, color="0.4", lw=0.8, ls=":")
        ax.text(phic, mu_max * 0.98, rf" $\Phi_c$ = {phic:.2f}°", fontsize=8, va="top")
    ax.axhline(linear.MU_C, color="0.4", lw=0.8, ls=":")
    ax.text(phi_max_deg, linear.MU_C, r"$\mu_c = 4/3\pi$ ", fontsize=8, ha="right",
            va="bottom")


# the scene keys a map is most often drawn over, in the paper's symbols
_AXIS_LABELS = {"arch.phi_deg": r"$\Phi$ [deg]", "ends.mu": r"$\mu$",
                "load.offset": r"$e/R$", "ends.k": r"$k L^3/B$"}


def sweep_map(sweep, recs):
    """Map of a sweep's results over its plot.x and plot.y grid keys: a category per
    colour for names and counts (phase, status, snaps, ...), a colour scale for the
    other numbers."""
    from .sweep import CATEGORIES
    xk, yk = sweep["plot"]["x"], sweep["plot"]["y"]
    ck = sweep["plot"].get("color", "phase" if sweep["kind"] == "phase" else None)
    fig, ax = subplots(figsize=(7.6, 4.6))
    ok = [r for r in recs if r.get("ok")]
    x = np.array([r["params"][xk] for r in ok], dtype=float)
    y = np.array([r["params"][yk] for r in ok], dtype=float)
    size = float(np.clip(6000.0 / max(len(recs), 1), 12.0, 60.0))   # a coarse grid's dots show
    if ck in CATEGORIES:
        values = [r.get(ck) for r in ok]
        seen = sorted(set(values), key=lambda v: (v is None, type(v).__name__,
                                                  0 if v is None else v))
        for i, val in enumerate(seen):
            m = np.array([v == val for v in values], dtype=bool)
            c = PHASE_COLORS.get(val, f"C{i % 10}") if val is not None else "0.7"
            label = f"{ck} = {val}" if val is not None else f"no {ck}"
            ax.scatter(x[m], y[m], s=size, color=c, label=label, edgecolors="none")
    elif ck is not None:
        v = np.array([np.nan if r.get(ck) is None else float(r[ck]) for r in ok])
        # a point without this output (no snap there): grey
        cmap = matplotlib.colormaps["viridis"].with_extremes(bad="0.8")
        sc = ax.scatter(x, y, c=v, s=size, cmap=cmap, edgecolors="none", plotnonfinite=True)
        fig.colorbar(sc, ax=ax, label=ck)
        if np.isnan(v).any():
            ax.scatter([], [], s=size, color="0.8", label=f"no {ck}")
    else:
        ax.scatter(x, y, s=size, color="k", edgecolors="none")
    bad = [r for r in recs if not r.get("ok")]
    if bad:
        ax.scatter([r["params"][xk] for r in bad], [r["params"][yk] for r in bad], marker="x",
                   color="k", s=20, label=f"failed ({len(bad)})")
    if xk == "arch.phi_deg" and yk == "ends.mu":
        phase_boundaries(ax, float(np.max(x)) if len(x) else 180.0,
                         float(np.max(y)) if len(y) else 1.2)
        ax.set_ylim(0, float(np.max(y)) * 1.02 if len(y) else 1.2)
        if len(x):
            pad = 0.02 * (np.max(x) - np.min(x) + 1.0)
            ax.set_xlim(np.min(x) - pad, np.max(x) + pad)
    ax.set_xlabel(_AXIS_LABELS.get(xk, xk))
    ax.set_ylabel(_AXIS_LABELS.get(yk, yk))
    ax.set_title(sweep.get("name") or f"sweep: {sweep['kind']}", fontsize=10)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0)
    return fig
