"""Results of a run: the points table, events, shapes, status; CSV/JSON writers.

Every row carries its own evidence: ``residual`` is the largest scaled
residual of the three equations re-evaluated by an independent integration
100x tighter than the solve (for collocation rows: the multiple-shooting
defect on the mesh); collocation rows add ``mesh_rms`` (solve_bvp's largest
relative rms residual on the mesh) and ``nodes``. ``stiffness`` is dP/d dy along
the path, from the continuation's tangent (+-inf where the path is vertical in
dy; absent on chain rows); at the start, the slope of the path that leaves it (the
linear theory's K); on a snap's unstable branch (``Result.unstable``), that
branch's. ``lift_<end>``, on the rows where that end is off the
substrate (a held indenter's one-foot states), is its tip's height. Chain rows
(``model = "chain"``) carry the out-of-balance force relative to the force
scale as ``residual``, the kinetic energy ``ke``, and ``settled`` at waypoints.
"""
from __future__ import annotations

import csv
import json
import math
import os
import pathlib
import shutil
import tempfile
from dataclasses import dataclass, field

import numpy as np

COLUMNS = ("branch", "dy", "P", "fx", "fy", "dx", "fx_over_fy", "state", "theta_end", "Q", "x_p",
           "fx_left", "fy_left", "dx_left", "state_left",
           "fx_right", "fy_right", "dx_right", "state_right",
           "stiffness", "model", "residual", "method", "newton_iters", "mesh_rms", "nodes", "landing",
           "ke", "settled", "s_contact", "s_contact_left", "s_contact_right", "N_tips", "N_contact",
           "lift_left", "lift_right", "s_substrate_left", "s_substrate_right",
           "N_substrate_left", "N_substrate_right", "T_substrate_left", "T_substrate_right",
           "state_substrate_left", "state_substrate_right")


class Points:
    """A small column table: ``pts["P"]`` is an array, ``pts.rows`` a list of dicts."""

    def __init__(self, rows):
        self.rows = [dict(r) for r in rows]
        for r in self.rows:
            r["fx_over_fy"] = r["fx"] / r["fy"] if r["fy"] > 0 else float("nan")

    def __len__(self):
        return len(self.rows)

    def __getitem__(self, col):
        vals = [r.get(col) for r in self.rows]
        if all(isinstance(v, (int, float, np.floating)) and not isinstance(v, bool) or v is None
               for v in vals) and any(v is not None for v in vals):
            return np.array([np.nan if v is None else float(v) for v in vals])
        return np.array(vals, dtype=object)

    @property
    def columns(self):
        return [c for c in COLUMNS if any(c in r for r in self.rows)]


@dataclass
class Result:
    """What ``elastica_bvp.run`` returns, with scipy-style status and message.

    ``status``: 0 path completed, 1 ended at lift-off, 2 stopped at a contact, 3 and
    4 stopped as asked (the first snap, solver.max_force), < 0 failed (see
    ``status.TERMINATION_MESSAGES``). ``success`` is ``status >= 0``.
    """

    scene: object
    points: Points
    events: list
    status: int
    message: str
    model: str
    effects: dict
    solver: dict
    wall_time: float
    unstable: list = field(default_factory=list)
    _states: list = field(default_factory=list, repr=False)
    _shape_fn: object = field(default=None, repr=False)

    @property
    def success(self) -> bool:
        return self.status >= 0

    def shapes(self, dy=None, n: int = 101):
        """(x, y) of the full arch at the stored point nearest to each dy.

        ``dy`` a number gives one (x, y); a sequence gives a list; None gives all
        stored points. Coordinates in units of L, the substrate is y = 0.
        """
        dys = self.points["dy"]
        if dy is None:
            idx = range(len(dys))
        elif np.ndim(dy) == 0:
            return self.shape_of_row(int(np.argmin(np.abs(dys - dy))), n)
        else:
            idx = [int(np.argmin(np.abs(dys - d))) for d in dy]
        return [self.shape_of_row(i, n) for i in idx]

    def shape_of_row(self, i: int, n: int = 101):
        """(x, y) of the full arch at stored point i (row i of ``points``); a chain
        state gives its nodes."""
        return self._shape_fn(self._states[i], n)

    def energies(self):
        """Bending energy of the arch at every stored point (units B/L)."""
        return np.array([st[0].energy(st[1]) for st in self._states])

    def summary(self) -> dict:
        res = self.points["residual"]
        chain = [r for r in self.points.rows if r.get("model") == "chain"]
        handed = bool(chain) and len(chain) < len(self.points)
        if handed:      # solver.dead_end = "chain": the exact rows' residual against tol,
            # the chain's out-of-balance apart (a different measure, nonzero in motion)
            res = np.array([r["residual"] for r in self.points.rows
                            if r.get("model") != "chain"])
        out = {
            "scene": self.scene.as_dict(),
            "model": self.model,
            "effects": self.effects,
            "solver": self.solver,
            "points": len(self.points),
            "max_residual": float(np.max(res)) if len(res) else None,
            "events": {k: sum(e["kind"] == k for e in self.events)
                       for k in sorted({e["kind"] for e in self.events})},
            "wall_time_s": round(self.wall_time, 4),
            "status": self.status,
            "success": self.success,
            "message": self.message,
        }
        coarse = [e for e in self.events if "located_within" in e]
        if coarse:      # events whose root the corrector could not reach to tol
            out["events_not_located_to_tol"] = len(coarse)
        unstable = [r["residual"] for br in self.unstable for r in br.rows]
        if unstable:    # the snaps' searches (unstable.csv), with their own evidence
            out.update(unstable_branches=len(self.unstable), unstable_points=len(unstable),
                       # (np.max: a NaN shows; the builtin max can pass over one)
                       unstable_max_residual=float(np.max(unstable)))
        if handed:
            settled = [r["residual"] for r in chain if r.get("settled")]
            out.update(chain_points=len(chain), chain_settled_out_of_balance=(
                float(np.max(settled)) if settled else None))
        return out


def _jsonable(obj):
    if isinstance(obj, dict):
        return {k: _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    return obj


def to_json(obj) -> str:
    return json.dumps(_jsonable(obj), indent=2)


def unstable_points(result: Result) -> Points:
    """Every unstable branch of a run in one table, ``branch`` its index (0, 1, ...
    in the order they were followed). A snap's branch runs from its snap point
    (dy_snap, P_before) to its landing (P_after); a search that found no landing
    ends where it stopped."""
    return Points([{"branch": k, **row} for k, br in enumerate(result.unstable)
                   for row in br.rows])


def write_csv(points: Points, path, columns=None):
    """``columns`` (default: those the rows have) names the columns of an empty table."""
    cols = points.columns if points.rows else list(columns or [])
    with open(path, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in points.rows:
            row = []
            for c in cols:
                v = r.get(c, "")
                if isinstance(v, (float, np.floating)):
                    v = "" if not math.isfinite(v) else repr(float(v))
                row.append(v)
            w.writerow(row)


def check_out_dir(out_dir) -> pathlib.Path:
    """Refuse, before any work, an --out that is not ours to replace or cannot be made."""
    out = pathlib.Path(out_dir)
    if out.exists() and (not out.is_dir() or (any(out.iterdir())
                                             and not (out / "summary.json").exists())):
        raise ValueError(f"--out {out}: exists and is not an elastica-bvp output folder; "
                         "refusing to overwrite it")
    parent = next((p for p in out.parents if p.exists()), None)
    if parent is not None and (not parent.is_dir() or not os.access(parent, os.W_OK)):
        raise ValueError(f"--out {out}: cannot create it under {parent} "
                         f"({'not a folder' if not parent.is_dir() else 'not writable'})")
    return out


def write_outputs(result: Result, out_dir, figures=True):
    """Write points.csv, unstable.csv (the snaps' unstable branches), events.json,
    summary.json and the figures to out_dir.

    Files are written into a temporary sibling folder that is renamed into place
    only when everything is written: out_dir is complete or untouched.
    """
    out = check_out_dir(out_dir)
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{out.name}.", dir=out.parent))
    except OSError as exc:
        raise ValueError(f"--out {out}: cannot create it: {exc.strerror or exc}") from None
    try:
        write_csv(result.points, tmp / "points.csv")
        write_csv(unstable_points(result), tmp / "unstable.csv",
                  ["branch"] + result.points.columns)
        (tmp / "events.json").write_text(to_json(result.events) + "\n")
        (tmp / "summary.json").write_text(to_json(result.summary()) + "\n")
        if figures:
            from . import plots
            plots.force_figure(result).savefig(tmp / "force.png", dpi=130)
            plots.shapes_figure(result).savefig(tmp / "shapes.png", dpi=130)
        if out.exists():
            shutil.rmtree(out)
        os.replace(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out
