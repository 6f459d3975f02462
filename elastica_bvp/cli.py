"""elastica-bvp: command line. Bad input exits 2 with one line on stderr."""
from __future__ import annotations

import argparse
import math
import os
import sys

import numpy as np


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        sys.stderr.write(f"{self.prog}: error: {message}\n")
        sys.exit(2)


def _fail(msg: str) -> int:
    sys.stderr.write(f"elastica-bvp: error: {msg}\n")
    return 2


def _fmt(v):
    return "-" if v is None else (f"{v:.10g}" if isinstance(v, float) else str(v))


def cmd_linear(args) -> int:
    from . import linear
    from .result import to_json
    for opt, val in (("--phi-deg", args.phi_deg), ("--mu", args.mu), ("--k", args.k)):
        if val is not None and not math.isfinite(val) and not (opt == "--k" and val == math.inf):
            return _fail(f"argument {opt}: must be finite, got {val!r}")
    if not 0.0 < args.phi_deg <= 180.0:
        return _fail(f"argument --phi-deg: must be in (0, 180], got {args.phi_deg!r}")
    if args.mu is not None and args.mu < 0:
        return _fail(f"argument --mu: must be >= 0, got {args.mu!r}")
    if args.k is not None and args.k < 0:
        return _fail(f"argument --k: must be >= 0, got {args.k!r}")
    out = linear.summary(np.radians(args.phi_deg), args.mu, args.k)
    if args.json:
        print(to_json(out))
        return 0
    C, Ci = out["C"], out["C_inv"]
    print(f"linear theory at Phi = {out['phi_deg']:g} deg (units L = B = 1)")
    print(f"  C      = [[{C[0][0]:.10g}, {C[0][1]:.10g}], [{C[1][0]:.10g}, {C[1][1]:.10g}]]")
    print(f"  C^-1   = [[{Ci[0][0]:.10g}, {Ci[0][1]:.10g}], [{Ci[1][0]:.10g}, {Ci[1][1]:.10g}]]")
    rows = [("K_pin", out["K_pin"]), ("K_unfold = K_+(mu)", out["K_unfold"]),
            ("K_fold = K_-(mu)", out["K_fold"]), ("K_spring = K_el(k)", out["K_spring"]),
            (f"dx/dy (k = {0 if args.k is None else args.k:g})", out["dx_over_dy"]),
            ("fx/fy pinned = -C_xy/C_xx", out["fx_over_fy_pinned"]),
            ("mu unfolding-pinning = C_xy/C_xx", out["mu_unfold_pin"]),
            ("mu folding-pinning = -C_xy/C_xx", out["mu_fold_pin"]),
            (f"phase at mu = {_fmt(args.mu)}", out["phase"]),
            ("Phi_c [deg]", out["phi_c_deg"]), ("mu_c = 4/(3 pi)", out["mu_c"])]
    w = max(len(r[0]) for r in rows)
    for name, v in rows:
        print(f"  {name:<{w}}  {_fmt(v)}")
    return 0


def _progress_printer():
    if not sys.stderr.isatty():
        return None

    def show(lam, n):
        sys.stderr.write(f"\r  control = {lam:.6g}   points = {n}   ")
        sys.stderr.flush()
    return show


def _fmt_dx(v) -> str:
    """A dx for the summary lines: round-off below the solver's reach prints as 0."""
    return f"{0.0 if abs(v) < 1e-12 else v:.6g}"


def cmd_run(args) -> int:
    from .result import check_out_dir, to_json, write_outputs
    from .elastica.supports import state_name
    from .runner import run
    from .scene import load_scene
    if args.out is None:     # beside the others of its kind, named for the scene
        args.out = os.path.join("out", os.path.splitext(os.path.basename(args.scene))[0])
    try:
        scene = load_scene(args.scene)
        check_out_dir(args.out)
    except ValueError as exc:
        return _fail(str(exc))
    progress = None if args.quiet else _progress_printer()
    result = run(scene, progress=progress)
    if progress:
        sys.stderr.write("\n")
    try:
        out = write_outputs(result, args.out, figures=not args.no_figures)
    except ValueError as exc:
        return _fail(str(exc))
    if args.json:
        print(to_json({"summary": result.summary(), "events": result.events}))
    else:
        s = result.summary()
        print(f"{scene.source}: {s['message']} (status {s['status']})")
        if scene.model == "chain":
            settled = [r["residual"] for r in result.points.rows if r.get("settled")]
            print(f"  model: {s['model']}; {s['points']} points in {s['wall_time_s']:.3g} s; "
                  f"out-of-balance force at the waypoints <= {max(settled, default=float('nan')):.2e} "
                  f"(settle {scene.chain['settle']:g})")
        else:
            c = result.solver["shot_counts"]
            print(f"  model: {s['model']}; {s['points']} points in {s['wall_time_s']:.3g} s; "
                  f"max residual {s['max_residual']:.2e} (tol {scene.tol:g}); shots: "
                  f"{c['closed']} closed form, {c['integrate']} integrated, "
                  f"{c['verify']} re-checks")
            if "chain_points" in s:
                bal = s["chain_settled_out_of_balance"]
                print(f"  of these, {s['chain_points']} chain points after the dead end; "
                      "their out-of-balance force at the waypoints <= "
                      + ("(none settled)" if bal is None else f"{bal:.2e}")
                      + f" (settle {scene.chain['settle']:g})")
        for e in result.events:
            # a jump whose route statics does not fix (friction_rules.py) says so
            route = ("" if e.get("path_obeys_friction", True) else
                     " (no mode pair obeys friction on the way: the route is the fallback's, "
                     "the landing admissible)")
            # after a hand-off (solver.dead_end = "chain") the chain's events say so
            tag = " [chain]" if e.get("model") == "chain" and scene.model != "chain" else ""
            if e["kind"] == "snap":
                head = (f"  snap at dy = {e['dy_snap']:.8g}: P {e['P_before']:.8g} -> "
                        f"{e['P_after']:.8g}, ")
                if "dx_left_before" in e:    # the full arch: both ends
                    body = (f"dx_left {_fmt_dx(e['dx_left_before'])} -> "
                            f"{_fmt_dx(e['dx_left_after'])}, dx_right "
                            f"{_fmt_dx(e['dx_right_before'])} -> "
                            f"{_fmt_dx(e['dx_right_after'])}; slipping: "
                            f"{', '.join(e['ends_slipping']) or 'none'}")
                else:
                    body = f"dx {_fmt_dx(e['dx_before'])} -> {_fmt_dx(e['dx_after'])}"
                print(head + body + route + tag)
            elif e["kind"] == "handoff":
                print(f"  handoff to the chain (N = {e['nodes']}) at dy = {e['dy']:.8g}: P = "
                      f"{e['P']:.8g} exact, {e['P_chain']:.8g} on the chain "
                      + ("in balance" if e["relaxed"] else
                         f"(no balance near: out of balance by {e['balance']:.2e})"))
            elif e["kind"] == "handback":
                # each end as the points table names its state, with a hinge's geometry
                geometry = e.get("geometry", {})
                modes = ", ".join(f"{k} {state_name(v, getattr(scene, k)['support'])}"
                                  + (f" {geometry[k]}" if geometry.get(k, "hinge") != "hinge"
                                     else "")
                                  for k, v in e["modes"].items())
                print(f"  handback to the exact elastica at dy = {e['dy']:.8g}: P = "
                      f"{e['P']:.8g} exact, {e['P_chain']:.8g} on the chain ({modes}; "
                      f"residual {e['residual']:.2e}; nodes within "
                      f"{e['shape_distance']:.2g} of the exact shape)")
            elif e["kind"] == "handback_declined":
                print(f"  handback declined at dy = {e['dy']:.8g}: {e['reason']} [chain]")
            else:
                end = f" ({e['end']})" if e.get("end") and e["end"] != "both" else ""
                to = ""
                if e["kind"] == "method_switch":       # to what, and in how many pieces
                    to = f" to {e['to']}" + (f" ({e['pieces']} pieces per end)"
                                             if "pieces" in e else "")
                # where a fold is (a contact's), and the events met on a snap's search,
                # which lie off the path (its unstable branch)
                note = "".join(f" ({x})" for x in (
                    f"at the {e['at']}" if e.get("at") else "",
                    "no friction mode set obeys the law past it"
                    if e.get("obeys_friction") is False else "",
                    "on the snap's search" if e.get("during") == "snap" else "",
                    # its own evidence: the bracket the corrector could not close
                    _bracket_note(e["located_within"]) if "located_within" in e else "")
                    if x)
                print(f"  {e['kind']}{end}{to} at dy = {e['dy']:.8g}, P = {e['P']:.8g}"
                      f"{note}{tag}")
        # what is there, read back: the list cannot drift from the writer
        print(f"  wrote {out}/: " + " ".join(sorted(p.name for p in out.iterdir())))
    return 0 if result.success else 1


def _bracket_note(within) -> str:
    """An event located only to a bracket (README: located_within), said on its line."""
    secant = (f", dy = {within['secant']['dy']:.8g} on the secant" if "secant" in within
              else "")
    return ("located only to dy in [{:.8g}, {:.8g}]{}: the corrector fails nearer its "
            "root".format(*within["dy"], secant))


def cmd_plan(args) -> int:
    import pathlib
    import tomllib

    from .plan import describe, describe_sweep, plan, plan_sweep
    from .result import to_json
    try:
        raw = tomllib.loads(pathlib.Path(args.file).read_text())
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError):
        raw = None          # the scene reader says what is wrong with it
    sweep = isinstance(raw, dict) and "grid" in raw
    try:
        p = plan_sweep(args.file) if sweep else plan(args.file)
    except ValueError as exc:
        return _fail(str(exc))
    print(to_json(p) if args.json else (describe_sweep if sweep else describe)(p))
    return 0


def cmd_snap(args) -> int:
    from .phases import predict_snap
    from .result import to_json
    for opt, val in (("--phi-deg", args.phi_deg), ("--mu", args.mu), ("--tol", args.tol)):
        if not math.isfinite(val):
            return _fail(f"argument {opt}: must be finite, got {val!r}")
    if not 0.0 < args.phi_deg < 180.0:
        return _fail(f"argument --phi-deg: must be in (0, 180), got {args.phi_deg!r}")
    if args.mu < 0:
        return _fail(f"argument --mu: must be >= 0, got {args.mu!r}")
    if not 1e-12 <= args.tol <= 1e-3:
        return _fail(f"argument --tol: must be in [1e-12, 1e-3], got {args.tol!r}")
    out = predict_snap(args.phi_deg, args.mu, tol=args.tol)
    if args.json:
        print(to_json(out))
    elif out["snap"]:
        print(f"Phi = {args.phi_deg:g} deg, mu = {args.mu:g}: the pinned arch snaps at "
              f"dy = {out['dy_snap']:.8g}")
        print(f"  P {out['P_before']:.8g} -> {out['P_after']:.8g} (drop {out['force_drop']:.6g}), "
              f"dx after = {out['dx_after']:.6g}; max residual {out['residual']:.2e} "
              f"(tol {args.tol:g})")
    else:
        print(f"Phi = {args.phi_deg:g} deg, mu = {args.mu:g}: {out['message']}")
    return 0 if out["status"] is not None and out["status"] >= 0 else 1


def cmd_sweep(args) -> int:
    from .sweep import load_sweep, run_sweep
    try:
        sweep = load_sweep(args.sweep)
        if args.workers is not None and args.workers < 1:
            raise ValueError(f"--workers must be >= 1, got {args.workers}")
        if args.scheduler and args.executor != "dask":
            raise ValueError("--scheduler goes with --executor dask")
        summary = run_sweep(sweep, args.out, executor=args.executor, workers=args.workers,
                            scheduler=args.scheduler,
                            progress=False if args.quiet else None)
    except ValueError as exc:
        return _fail(str(exc))
    print(f"{sweep['source']}: {summary['done']}/{summary['points']} points "
          f"({summary['computed_now']} computed now, {summary['failed']} failed) in "
          f"{summary['seconds']:.3g} s on {summary['workers']} {summary['executor']} workers")
    if "agree_with_linear_theory" in summary:
        print(f"  exact-solver phase = linear-theory phase at "
              f"{summary['agree_with_linear_theory']}/{summary['done']} points")
    if summary.get("statuses"):
        print(f"  statuses {summary['statuses']} (status 0: the whole path); max residual "
              f"{summary['max_residual']:.2e}")
    print(f"  wrote {args.out}/: results.jsonl results.csv summary.json"
          + (" map.png" if sweep["plot"].get("x") else ""))
    return 0 if summary["failed"] == 0 else 1


def cmd_figure(args) -> int:
    from .figures import render
    try:
        paths = render(args.spec, args.out, fmt=args.format, coarse=args.coarse)
    except ValueError as exc:
        return _fail(str(exc))
    for p in paths:
        print(f"wrote {p}")
    return 0


def main(argv=None) -> int:
    ap = _Parser(prog="elastica-bvp", description="Exact elastica continuation of arches "
                 "in frictional contact (units L = B = 1, angles in degrees).")
    sub = ap.add_subparsers(dest="cmd", required=True, parser_class=_Parser,
                            metavar="{linear,run,plan,snap,sweep,figure}")
    lp = sub.add_parser("linear", help="linear theory: compliance, stiffnesses, phase")
    lp.add_argument("--phi-deg", type=float, required=True, help="half-opening angle, (0, 180]")
    lp.add_argument("--mu", type=float, help="friction coefficient, >= 0")
    lp.add_argument("--k", type=float, help="spring stiffness k L^3/B, >= 0")
    lp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    lp.set_defaults(fn=cmd_linear)
    rp = sub.add_parser("run", help="follow a scene's loading path")
    rp.add_argument("scene", help="scene TOML file")
    rp.add_argument("--out", help="output folder, written atomically (default: "
                    "out/<scene file's name>)")
    rp.add_argument("--json", action="store_true", help="print summary and events as JSON")
    rp.add_argument("--quiet", action="store_true", help="no progress line")
    rp.add_argument("--no-figures", action="store_true", help="skip force.png and shapes.png")
    rp.set_defaults(fn=cmd_run)
    pp = sub.add_parser("plan", help="what a run of a scene (or a sweep) would simulate, "
                        "without solving")
    pp.add_argument("file", help="scene or sweep TOML file")
    pp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    pp.set_defaults(fn=cmd_plan)
    sp = sub.add_parser("snap", help="predict where a pinned arch snaps and what it lands on")
    sp.add_argument("--phi-deg", type=float, required=True, help="half-opening angle, (0, 180)")
    sp.add_argument("--mu", type=float, required=True, help="friction coefficient, >= 0")
    sp.add_argument("--tol", type=float, default=1e-8, help="solver tolerance (1e-8)")
    sp.add_argument("--json", action="store_true", help="one JSON object on stdout")
    sp.set_defaults(fn=cmd_snap)
    wp = sub.add_parser("sweep", help="a grid of scenes, streamed to a folder, resumable")
    wp.add_argument("sweep", help="sweep TOML file")
    wp.add_argument("--out", required=True, help="output folder (resumed if it holds this sweep)")
    wp.add_argument("--executor", choices=("process", "serial", "dask"), default="process",
                    help="where the points run: worker processes (default), this process, "
                         "or dask.distributed")
    wp.add_argument("--workers", type=int, help="worker count (default: all cores)")
    wp.add_argument("--scheduler", help="dask scheduler address (default: a LocalCluster)")
    wp.add_argument("--quiet", action="store_true", help="no progress bar")
    wp.set_defaults(fn=cmd_sweep)
    fp = sub.add_parser("figure", help="render a figure of the paper from its spec file")
    fp.add_argument("spec", help="figure file, e.g. examples/figures/fig4a.toml")
    fp.add_argument("--out", default=None, help="output file or folder (default: out/)")
    fp.add_argument("--format", choices=("png", "pdf", "svg"), default="png")
    fp.add_argument("--coarse", action="store_true", help="fast, coarse settings (tests)")
    fp.set_defaults(fn=cmd_figure)
    args = ap.parse_args(argv)
    try:
        return args.fn(args)
    except BrokenPipeError:
        # stdout's reader went away (`| head`): a run's outputs are on disk already,
        # since it prints after writing. Point stdout at /dev/null so that the
        # flush at exit does not fail again (Python's documented idiom).
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    sys.exit(main())
