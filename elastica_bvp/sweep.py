"""Parameter sweeps: grids of scenes on worker processes or dask.distributed, streamed to disk.

A sweep file (TOML)::

    kind = "phase"                 # phase | snap | run  (what is computed per point)
    [base]                         # a scene, as in a scene file (or base = "scene.toml")
    arch.phi_deg = 110
    ends = { support = "friction", mu = 0.4 }
    [grid]                         # scene keys -> values; the grid is their product
    "arch.phi_deg" = { start = 20, stop = 178, num = 60 }
    "ends.mu" = [0.0, 0.2, 0.4]
    [plot]                         # optional: the map
    x = "arch.phi_deg"
    y = "ends.mu"
    color = "phase"

Per point, ``kind`` computes:

* ``phase``: the exact elastica's phase at a small indentation
  (``phases.small_indentation_phase``), with the linear theory's phase beside it;
* ``snap``: the snap prediction (``phases.predict_snap``): dy_snap, P_before,
  P_after, force_drop, dx_after;
* ``run``: the whole scene (``run``): status, points, the exact rows' largest
  residual and tol, the end that slips first, the first two snaps, end force.

Results stream to ``DIR/results.jsonl``, one line per finished point, flushed
to disk as it comes: a killed sweep loses nothing, and a rerun of the same sweep
into the same folder skips what is done. ``DIR/results.csv``, ``DIR/map.png`` and
``DIR/summary.json`` are written (atomically) when the sweep completes.
"""
from __future__ import annotations

import copy
import csv
import hashlib
import itertools
import json
import math
import os
import pathlib
import sys
import time
import tomllib

import numpy as np

KINDS = ("phase", "snap", "run")
EXECUTORS = ("process", "serial", "dask")
OUTPUTS = {
    "phase": ("phase", "linear_phase", "fx_over_fy_stuck", "dx", "residual"),
    "snap": ("snap", "dy_snap", "P_before", "P_after", "force_drop", "dx_after", "residual"),
    "run": ("status", "points", "max_residual", "tol", "events_not_located_to_tol",
            "first_slip_end", "first_slip_dy",
            "snaps", "first_snap_ends", "dy_snap", "P_before", "P_after", "force_drop",
            "dy_snap_2", "P_before_2", "P_after_2", "force_drop_2", "P_end", "dx_end",
            "model"),
}
# a run's snap, as a run sweep reports its first two (the second's with "_2")
SNAP_FIELDS = ("dy_snap", "P_before", "P_after", "force_drop")
# outputs that are names, not numbers: a map colours them by category
CATEGORIES = {"phase", "linear_phase", "snap", "status", "snaps", "first_slip_end",
              "first_snap_ends", "model"}
SWEEP_KEYS = {"kind", "base", "grid", "plot", "name", "description", "tol"}


# -- the sweep file ---------------------------------------------------------------
def _set(d: dict, key: str, value):
    parts = key.split(".")
    for p in parts[:-1]:
        d = d.setdefault(p, {})
    d[parts[-1]] = value


def _get(d: dict, key: str, default=None):
    for p in key.split("."):
        if not isinstance(d, dict) or p not in d:
            return default
        d = d[p]
    return d


def _values(key, spec):
    if isinstance(spec, list):
        if not spec:
            raise ValueError(f"grid.{key} is an empty list")
        return list(spec)
    if isinstance(spec, dict):
        extra = set(spec) - {"start", "stop", "num"}
        if extra or not {"start", "stop", "num"} <= set(spec):
            raise ValueError(f"grid.{key} must be a list or {{start, stop, num}}, got {spec!r}")
        for k in ("start", "stop"):
            v = spec[k]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise ValueError(f"grid.{key}.{k} must be a finite number, got {v!r}")
        n = spec["num"]
        if isinstance(n, bool) or not isinstance(n, int) or n < 1:
            raise ValueError(f"grid.{key}.num must be a positive integer, got {n!r}")
        return [float(v) for v in np.linspace(spec["start"], spec["stop"], n)]
    raise ValueError(f"grid.{key} must be a list or {{start, stop, num}}, got {spec!r}")


def load_sweep(src) -> dict:
    """Read and validate a sweep; every point's scene is validated before anything runs."""
    from .scene import load_scene
    source = "<dict>"
    if isinstance(src, (str, pathlib.Path)):
        source = str(src)
        try:
            raw = tomllib.loads(pathlib.Path(src).read_text())
        except OSError as exc:
            raise ValueError(f"cannot read sweep file {source}: {exc.strerror or exc}") from None
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"sweep file {source} is not valid TOML: {exc}") from None
    else:
        raw = copy.deepcopy(src)
    if not isinstance(raw, dict):
        raise ValueError("a sweep is a TOML file or a dict")
    for k in raw:
        if k not in SWEEP_KEYS:
            raise ValueError(f"unknown key {k!r} (known: {', '.join(sorted(SWEEP_KEYS))})")
    kind = raw.get("kind", "run")
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {' | '.join(KINDS)}, got {kind!r}")
    base = raw.get("base", {})
    if isinstance(base, str):
        path = pathlib.Path(base)
        if not path.is_absolute() and source != "<dict>":
            path = pathlib.Path(source).parent / path
        try:
            base = tomllib.loads(path.read_text())
        except (OSError, tomllib.TOMLDecodeError) as exc:
            raise ValueError(f"base: cannot read scene {path}: {exc}") from None
    if not isinstance(base, dict):
        raise ValueError("base must be a scene table or a scene file name")
    grid = raw.get("grid")
    if not isinstance(grid, dict) or not grid:
        raise ValueError("grid must be a table of scene keys -> values")
    axes = {k: _values(k, v) for k, v in grid.items()}
    plot = raw.get("plot", {})
    if not isinstance(plot, dict) or set(plot) - {"x", "y", "color"}:
        raise ValueError("plot takes x, y and color")
    for k in ("x", "y"):
        if k in plot and plot[k] not in axes:
            raise ValueError(f"plot.{k} = {plot[k]!r} is not a grid key ({', '.join(axes)})")
    if "color" in plot and plot["color"] not in OUTPUTS[kind]:
        raise ValueError(f"plot.color = {plot['color']!r} is not an output of kind {kind!r} "
                         f"({', '.join(OUTPUTS[kind])})")
    tol = raw.get("tol")
    sweep = {"kind": kind, "base": base, "axes": axes, "plot": plot, "source": source,
             "name": raw.get("name", ""), "tol": tol}
    for key, params in points(sweep):          # validate every scene before any solve
        scene = scene_of(sweep, params)
        if kind != "run" and _get(scene, "load.path") is None:
            _set(scene, "load.path", [0.0, 1e-9])   # phase and snap set their own loading
        try:
            load_scene(scene)
        except ValueError as exc:
            raise ValueError(f"grid point {key}: {exc}") from None
        if kind in ("phase", "snap"):
            if _get(scene, "ends.support", "friction") != "friction" or _get(scene, "ends.mu") is None:
                raise ValueError(f"kind = {kind!r} needs friction ends with ends.mu "
                                 f"(grid point {key})")
    return sweep


def points(sweep):
    keys = list(sweep["axes"])
    for combo in itertools.product(*(sweep["axes"][k] for k in keys)):
        params = dict(zip(keys, combo))
        yield json.dumps(params, sort_keys=True), params


def scene_of(sweep, params) -> dict:
    scene = copy.deepcopy(sweep["base"])
    for k, v in params.items():
        _set(scene, k, v)
    if sweep.get("tol") is not None:
        _set(scene, "solver.tol", sweep["tol"])
    return scene


def fingerprint(sweep) -> str:
    text = json.dumps({k: sweep[k] for k in ("kind", "base", "axes", "tol")}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


# -- one point ---------------------------------------------------------------------
def evaluate(kind: str, scene: dict) -> dict:
    """The outputs of one grid point. Runs in a worker: imports stay inside."""
    from . import linear
    t0 = time.perf_counter()
    try:
        if kind == "phase":
            from .phases import small_indentation_phase
            tol = _get(scene, "solver.tol", 1e-6)
            r = small_indentation_phase(float(_get(scene, "arch.phi_deg")),
                                        float(_get(scene, "ends.mu")), tol=tol)
            out = {k: r[k] for k in OUTPUTS["phase"] if k in r}
            out["linear_phase"] = linear.phase(math.radians(r["phi_deg"]), r["mu"])
        elif kind == "snap":
            from .phases import predict_snap
            r = predict_snap(float(_get(scene, "arch.phi_deg")), float(_get(scene, "ends.mu")),
                             tol=_get(scene, "solver.tol", 1e-8))
            out = {k: r.get(k) for k in OUTPUTS["snap"]}
            out["message"] = r["message"]
        else:
            from .runner import run
            res = run(scene)
            summary = res.summary()
            snaps = [e for e in res.events if e["kind"] == "snap"]
            # the exact rows' residual (against tol); a chain row's is its out-of-balance
            # force, a different measure (Result.summary)
            out = {"status": res.status, "points": len(res.points),
                   "max_residual": summary["max_residual"], "tol": res.solver["tol"],
                   # events whose root is known only to a bracket (README: located_within)
                   "events_not_located_to_tol": summary.get("events_not_located_to_tol", 0),
                   "snaps": len(snaps),
                   "P_end": float(res.points["P"][-1]), "dx_end": float(res.points["dx"][-1]),
                   "model": res.model, "message": res.message}
            for n, snap in enumerate(snaps[:2]):   # an off-centre push's second: the other end's
                out.update({k + ("_2" if n else ""): snap[k] for k in SNAP_FIELDS})
            if snaps:
                out["first_snap_ends"] = _snap_ends(snaps[0])
            out.update(_first_slip(res.events, res.solver["tol"]))
        out["ok"] = True
    except (FloatingPointError, ValueError, RuntimeError) as exc:
        out = {"ok": False, "error": f"{type(exc).__name__}: {exc}"}
    out["seconds"] = time.perf_counter() - t0
    return {k: (float(v) if isinstance(v, np.floating) else v) for k, v in out.items()}


def _snap_ends(snap) -> str:
    """Which ends a snap sets slipping: "left", "right" or "both" (a half arch's two
    ends snap together)."""
    ends = snap.get("ends_slipping", ["left", "right"])
    return ends[0] if len(ends) == 1 else "both"


def _first_slip(events, tol) -> dict:
    """The end that starts to slip first on the loading path (not on a snap's jump):
    "left", "right", or "both" where the two start together (a half arch's ends,
    or both at the start of the push); and the dy where it does. Empty if none slips."""
    slips = [e for e in events if e["kind"] == "stick_to_slip" and e.get("during") is None]
    if not slips:
        return {}
    first = slips[0]
    together = {e["end"] for e in slips if abs(e["dy"] - first["dy"]) <= tol}
    end = first["end"] if len(together) == 1 else "both"
    return {"first_slip_end": end, "first_slip_dy": first["dy"]}


def _evaluate_chunk(kind, items):
    return [(key, params, evaluate(kind, scene)) for key, params, scene in items]


# -- the sweep ------------------------------------------------------------------------
class _Progress:
    def __init__(self, total, done, enabled):
        self.total, self.n, self.enabled = total, done, enabled
        self.t0, self.start = time.perf_counter(), done

    def update(self, k=1):
        self.n += k
        if not self.enabled:
            return
        el = time.perf_counter() - self.t0
        rate = (self.n - self.start) / el if el > 0 else 0.0
        eta = (self.total - self.n) / rate if rate > 0 else float("inf")
        w = 30
        fill = int(w * self.n / max(self.total, 1))
        sys.stderr.write(f"\r  [{'#' * fill}{'.' * (w - fill)}] {self.n}/{self.total} "
                         f"{rate:.1f}/s eta {eta:.0f}s   ")
        sys.stderr.flush()

    def close(self):
        if self.enabled:
            sys.stderr.write("\n")


def read_results(path: pathlib.Path) -> dict:
    """The streamed records of a sweep folder's results.jsonl, by point key."""
    done = {}
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                rec = json.loads(line)
            except json.JSONDecodeError:
                continue   # a line cut by a kill: that point is simply redone
            done[rec["key"]] = rec
    return done


def run_sweep(sweep, out_dir, executor="process", workers=None, scheduler=None,
              progress=None, chunk=None) -> dict:
    """Run (or resume) a sweep into out_dir; returns the summary."""
    if executor not in EXECUTORS:
        raise ValueError(f"--executor must be one of {' | '.join(EXECUTORS)}, got {executor!r}")
    out = pathlib.Path(out_dir)
    fp = fingerprint(sweep)
    meta = out / "sweep.json"
    if out.exists():
        if not meta.exists():
            if any(out.iterdir()):
                raise ValueError(f"--out {out}: exists and is not a sweep folder; refusing to "
                                 "write into it")
        elif json.loads(meta.read_text()).get("fingerprint") != fp:
            raise ValueError(f"--out {out}: holds a different sweep; use another folder")
    out.mkdir(parents=True, exist_ok=True)
    if not meta.exists():
        meta.write_text(json.dumps({"fingerprint": fp, "kind": sweep["kind"],
                                    "source": sweep["source"], "axes": sweep["axes"]}, indent=2))
    stream = out / "results.jsonl"
    done = read_results(stream)
    todo = [(k, p, scene_of(sweep, p)) for k, p in points(sweep) if k not in done]
    total = len(done) + len(todo)
    bar = _Progress(total, len(done), sys.stderr.isatty() if progress is None else progress)
    t0 = time.perf_counter()
    workers = workers or os.cpu_count() or 1
    chunk = chunk or max(1, min(32, len(todo) // (4 * workers) or 1))
    chunks = [todo[i:i + chunk] for i in range(0, len(todo), chunk)]
    with open(stream, "a") as fh:
        def write(results):
            for key, params, res in results:
                rec = {"key": key, "params": params, **res}
                fh.write(json.dumps(rec) + "\n")
                done[key] = rec
            fh.flush()
            os.fsync(fh.fileno())
            bar.update(len(results))

        if executor == "serial" or not chunks:
            for c in chunks:
                write(_evaluate_chunk(sweep["kind"], c))
        elif executor == "process":
            from concurrent.futures import ProcessPoolExecutor, as_completed
            with ProcessPoolExecutor(max_workers=workers) as pool:
                futs = [pool.submit(_evaluate_chunk, sweep["kind"], c) for c in chunks]
                for f in as_completed(futs):
                    write(f.result())
        else:
            try:
                from dask.distributed import Client, LocalCluster, as_completed
            except ImportError:
                raise ValueError("--executor dask needs dask.distributed: "
                                 "pip install 'elastica-bvp[dask]'") from None
            cluster = None
            if scheduler:
                client = Client(scheduler)
            else:
                cluster = LocalCluster(n_workers=workers, threads_per_worker=1,
                                       processes=True, dashboard_address=None)
                client = Client(cluster)
            try:
                futs = client.map(_evaluate_chunk, [sweep["kind"]] * len(chunks), chunks,
                                  pure=False)
                for f in as_completed(futs):
                    write(f.result())
            finally:
                client.close()
                if cluster is not None:
                    cluster.close()
    bar.close()
    return finish(sweep, out, done, time.perf_counter() - t0, len(todo), executor, workers)


def finish(sweep, out, done, seconds, computed, executor, workers) -> dict:
    """Collect the streamed results into results.csv, map.png and summary.json."""
    order = [k for k, _ in points(sweep)]
    recs = [done[k] for k in order if k in done]
    axes = list(sweep["axes"])
    cols = axes + list(OUTPUTS[sweep["kind"]]) + ["ok", "error", "seconds", "message"]
    tmp = out / ".results.csv.tmp"
    with open(tmp, "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(cols)
        for r in recs:
            w.writerow([r["params"].get(c) if c in axes else r.get(c, "") for c in cols])
    os.replace(tmp, out / "results.csv")
    failed = [r for r in recs if not r.get("ok")]
    summary = {"kind": sweep["kind"], "source": sweep["source"], "points": len(order),
               "done": len(recs), "computed_now": computed, "failed": len(failed),
               "failures": [{"key": r["key"], "error": r.get("error")} for r in failed[:20]],
               "seconds": round(seconds, 3), "executor": executor, "workers": workers}
    if sweep["kind"] == "phase":
        agree = [r for r in recs if r.get("ok") and r.get("phase") == r.get("linear_phase")]
        summary["agree_with_linear_theory"] = len(agree)
    if sweep["kind"] == "run":
        # each run's status says how far its path went (README: statuses); the residual
        # is the evidence for every number in the table
        ran = [r for r in recs if r.get("ok")]
        summary["statuses"] = {str(k): sum(r["status"] == k for r in ran)
                               for k in sorted({r["status"] for r in ran})}
        res = [r["max_residual"] for r in ran if r.get("max_residual") is not None]
        summary["max_residual"] = float(np.max(res)) if res else None
    if sweep["plot"].get("x") and sweep["plot"].get("y"):
        from .plots import sweep_map
        fig = sweep_map(sweep, recs)
        fig.savefig(out / ".map.png.tmp.png", dpi=130)
        os.replace(out / ".map.png.tmp.png", out / "map.png")
    (out / ".summary.tmp").write_text(json.dumps(summary, indent=2) + "\n")
    os.replace(out / ".summary.tmp", out / "summary.json")
    return summary
