"""Benchmark (issue 7): a sweep of random scenes must finish with zero unexplained failures.

A run is explained when it completes (status 0), or stops with a status and an event
that says why (lift-off, contact, stall with its message). Unexplained: an exception,
a NaN anywhere in the points, a point whose residual exceeds tol, a missing message.
Prints a table and appends a row to benchmarks/RESULTS.md.

    python benchmarks/random_scenes.py [--n 200] [--seed 1] [--workers N]
                                       [--focus all|offcentre|pinned|releases|variants|tolerance|models]
                                       [--draw all|offcentre|pinned|releases|variants]
                                       [--timeout 120]

``--focus offcentre`` draws friction ends only (60-175 deg, mu 0.1-0.8), every load
off-centre (|e/R| < 0.3 Phi) under a free or a held indenter: where the stick/slip
rules meet rolling contacts and sidesway. ``--focus pinned`` draws deep hinged
arches on the substrate (110-179 deg; a fifth with one unlike end), centred or
off-centre, under either indenter, pushed up to 0.95 of their height and often
released: where hinges are pressed and the rod beside them lies down.
``--focus releases`` draws deep centred arches (135-179 deg) on hinges or springs,
pushed and released, mostly under force control: where releases come back
through the hinges' (tips') symmetric state and searches return to branch points.
``--focus variants`` draws as ``all`` and runs each scene another way: force
control, the arclength protocol, collocation, or integrated shots (a quarter
each, at random). ``--focus tolerance`` draws as ``all`` (or as ``--draw`` says:
``offcentre``, ``pinned``, ``releases``, ``variants``) and runs each scene at tol
1e-6 and at 1e-9: unexplained too where the two disagree (status, the events
and their order, an event's dy or P by more than 100 times the looser tol, or
where both reach their last waypoint, dy or P there: ``_ends_apart``;
events at one point in any order, a transition undone there not counted, a dead
end's own search not compared, and a landing the looser tol cannot resolve not
counted: ``_unresolved_landings``). ``--focus models`` draws symmetric scenes (as
``all``, ``releases`` or ``variants`` do, a third each, centred) and runs each on
the half arch (the default) and on the full arch (``solver.model = "full"``):
unexplained too where the two disagree (status, events, an event's dy or P by
more than 100 tol, or dy or P at the last waypoint both reach; the full arch's
left and right at one point are the half arch's "both"). A difference the
docs state is counted apart: the full arch's stop where the two tips meet,
which only the half arch holds touching (said in the full arch's message); so
is a refusal of the full arch alone (until session 42 it refused frictionless
ends under a free indenter, which now run on both). A scene that takes longer
than ``--timeout`` seconds counts as unexplained (a run must never loop without
end).
``--dead-end chain`` runs every scene with ``solver.dead_end = "chain"``: the dead
ends (-2, -4, -5) go on through the chain and, where it lands, back on the exact
elastica; the table then also counts the hand-offs and hand-backs. Residuals are
then the exact rows' (``Result.summary``): a chain row's is its out-of-balance force.
"""
import argparse
import collections
import math
import os
import time
import traceback
import multiprocessing

import numpy as np
from results_log import append_row

NUMERIC = ("dy", "P", "fx", "fy", "dx", "residual")


def random_scene(rng):
    phi = float(rng.uniform(5, 175))
    kind = rng.choice(["friction", "pinned", "spring", "frictionless", "clamped"])
    ends = {"support": str(kind)}
    if kind == "friction":
        ends["mu"] = float(rng.uniform(0, 1))
    if kind == "spring":
        ends["k"] = float(10 ** rng.uniform(-1, 2))
    # off-centre loads anywhere on the middle half of the arch (|e/R| < Phi / 2): the
    # larger offsets split snaps and cycle the stick/slip rules (a crash, once)
    offset = float(rng.uniform(-0.5, 0.5)) * math.radians(phi) if rng.random() < 0.2 else 0.0
    h = (math.cos(offset) - math.cos(math.radians(phi))) / math.radians(phi)
    top = float(rng.uniform(0.2, 0.9)) * h
    path = [0.0, top] if rng.random() < 0.7 else [0.0, top, float(rng.uniform(0, 0.5)) * top]
    load = {"path": path}
    if offset:
        load["offset"] = offset
    if rng.random() < 0.2:
        load["indenter"] = "free"
    return {"arch": {"phi_deg": phi}, "ends": ends, "load": load,
            "solver": {"tol": float(rng.choice([1e-6, 1e-8]))}}


def offcentre_scene(rng):
    phi = float(rng.uniform(60, 175))
    offset = float(rng.uniform(-0.3, 0.3)) * math.radians(phi)
    h = (math.cos(offset) - math.cos(math.radians(phi))) / math.radians(phi)
    return {"arch": {"phi_deg": phi},
            "ends": {"support": "friction", "mu": float(rng.uniform(0.1, 0.8))},
            "load": {"path": [0.0, float(rng.uniform(0.3, 0.9)) * h], "offset": offset,
                     "indenter": "free" if rng.random() < 0.5 else "held"},
            "solver": {"tol": float(rng.choice([1e-6, 1e-8]))}}


def pinned_scene(rng):
    phi = float(rng.uniform(110, 179))
    offset = float(rng.uniform(-0.3, 0.3)) * math.radians(phi) if rng.random() < 0.5 else 0.0
    h = (math.cos(offset) - math.cos(math.radians(phi))) / math.radians(phi)
    top = float(rng.uniform(0.3, 0.95)) * h
    path = [0.0, top] if rng.random() < 0.5 else [0.0, top, float(rng.uniform(0, 0.6)) * top]
    ends = {"support": "pinned"}
    if rng.random() < 0.2:
        other = str(rng.choice(["clamped", "friction", "spring"]))
        right = {"support": other, **({"mu": 0.3} if other == "friction" else {}),
                 **({"k": 5.0} if other == "spring" else {})}
        ends = {"left": {"support": "pinned"}, "right": right}
    load = {"path": path, "indenter": "free" if rng.random() < 0.3 else "held"}
    if offset:
        load["offset"] = offset
    return {"arch": {"phi_deg": phi}, "ends": ends, "load": load,
            "solver": {"tol": float(rng.choice([1e-6, 1e-8]))}}


def release_scene(rng):
    """A deep centred arch (135-179 deg) on hinges or on springs, under either
    indenter, pushed and released under displacement control (to 0.3-0.9 of its
    height) or, more often, under force control (to P = 2-80): where a release
    comes back through the state where both hinges touch (both tips come down)
    and where a snap's search returns along a sway to its branch point."""
    phi = float(rng.uniform(135, 179))
    if rng.random() < 0.5:
        ends = {"support": "pinned"}
    else:
        ends = {"support": "spring", "k": float(10 ** rng.uniform(-1, 1.5))}
    load = {"indenter": "free" if rng.random() < 0.5 else "held"}
    if rng.random() < 0.3:
        top = float(rng.uniform(0.3, 0.9)) * (1 - math.cos(math.radians(phi))) / math.radians(phi)
    else:
        load["control"] = "force"
        top = float(rng.uniform(2, 80))
    load["path"] = [0.0, top, float(rng.uniform(0, 0.3)) * top]
    return {"arch": {"phi_deg": phi}, "ends": ends, "load": load,
            "solver": {"tol": float(rng.choice([1e-6, 1e-8]))}}


VARIANTS = ("force control", "arclength protocol", "collocation", "integrated shots")


def variant_scene(rng):
    """A random scene (``random_scene``) run another way than the default: under
    force control (to P = 2-60), the arclength protocol, collocation, or every shot
    integrated. Each option is a path of its own through the solver."""
    sc = random_scene(rng)
    v = VARIANTS[int(rng.integers(len(VARIANTS)))]
    if v == "force control":
        sc["load"]["control"] = "force"
        sc["load"]["path"] = [0.0, float(rng.uniform(2, 60))]
    elif v == "arclength protocol":
        sc["load"]["protocol"] = "arclength"
    elif v == "collocation":
        sc["solver"]["method"] = "collocation"
    else:
        sc["solver"]["shots"] = "integrate"
    return sc


# --focus tolerance: each scene at these two tolerances, and how far apart the two
# runs' events may lie, in units of the looser tol (dy; P relative to max(1, |P|)).
# Events are located to tol in scaled arclength; a snap's landing carries its own
# location error into the events after it. A jumped branch or a lost event moves
# them by 1e-3 and more, or changes the list.
TOLERANCES = (1e-6, 1e-9)
SAME_TO = 100.0
NOT_LOCATED = ("method_switch",)     # at a step's end, not located: no position to compare


DEAD_END = "Only dynamics can say what happens next"


def _before_last_search(events):
    """The events before the last snap search's own (``during = "snap"``, and the
    crossings it rejected) ones."""
    n = len(events)
    while n and (events[n - 1][4] == "snap" or events[n - 1][0] == "landing_rejected"):
        n -= 1
    return events[:n]


def _by_point(events, tol):
    """The events, those at one point (dy and P within SAME_TO tol) in a fixed order:
    coinciding transitions may be located in either order."""
    groups = []
    for e in events:
        if e[0] in NOT_LOCATED:
            continue
        g = groups[-1] if groups else None
        if g and abs(e[2] - g[-1][2]) <= SAME_TO * tol and \
                abs(e[3] - g[-1][3]) <= SAME_TO * tol * max(1.0, abs(e[3])):
            g.append(e)
        else:
            groups.append([e])
    return [e for g in groups for e in sorted(_cancelled(g), key=lambda e: (e[0], e[1]))]


# a contact transition and its reversal; where both meet one end at one point, the
# path's geometry there has not changed (which transition of two that coincide at a
# symmetric state is located first, round-off chooses: the other may then be taken
# and undone in turn)
REVERSAL = {"rolling_contact": "unroll", "end_pressed": "end_released",
            "lying_contact": "lying_released"}
REVERSAL.update({v: k for k, v in REVERSAL.items()})


def _cancelled(group):
    """The events of one point without the pairs of a transition and its reversal
    at one end."""
    out = list(group)
    for i, e in enumerate(out):
        if e is None or e[0] not in REVERSAL:
            continue
        j = next((j for j in range(i + 1, len(out)) if out[j] is not None
                  and out[j][0] == REVERSAL[e[0]] and out[j][1] == e[1]), None)
        if j is not None:
            out[i] = out[j] = None
    return [e for e in out if e is not None]


def _unresolved_landings(events, tol):
    """The events without each snap whose landing the path leaves again by a fold
    within SAME_TO tol of it in dy (the fold and the snap both dropped): a stable
    stretch that short in the control the looser tol does not resolve, and its
    search goes on past it to the next landing. A 156.2 deg hinged arch's fold at
    P = 108 has one 1.2e-6 in dy long at P = 91 (tol 1e-8 and 1e-9); at 1e-6 one
    step spans it, and the snap lands at P = 57, where the two snaps of the
    tighter tols end, 2e-6 apart in P."""
    out = list(events)
    for i in range(len(out) - 1):
        e, f = out[i], out[i + 1]
        if e and f and e[0] == "snap" and not e[4] and f[0] == "fold" \
                and abs(f[2] - e[2]) <= SAME_TO * tol:
            out[i] = out[i + 1] = None
    return [e for e in out if e is not None]


def _disagreement(first, second, tol) -> str:
    """Why two runs of one scene, each (status, events, how it was run), differ:
    their status, their events' kinds and ends, or an event's dy or P by more than
    SAME_TO tol (P relative to max(1, |P|)); '' where they agree."""
    (sa, a, how_a), (sb, b, how_b) = first, second
    if sa != sb:
        return f"status {sa} {how_a}, {sb} {how_b}"
    if [e[:2] for e in a] != [e[:2] for e in b]:
        return f"events {[e[:2] for e in a]} {how_a}, {[e[:2] for e in b]} {how_b}"
    far = [(ea[0], ea[2], eb[2], ea[3], eb[3]) for ea, eb in zip(a, b)
           if abs(ea[2] - eb[2]) > SAME_TO * tol
           or abs(ea[3] - eb[3]) > SAME_TO * tol * max(1.0, abs(eb[3]))]
    return "events apart by more than {:g} tol: {}".format(SAME_TO, far[:2]) if far else ""


def _ends_apart(first, second, tol) -> str:
    """Why two runs that both reached their last waypoint (status 0), each ``one``'s
    output, end apart: dy or P there by more than SAME_TO tol (P relative to
    max(1, |P|); one of them is the waypoint's own control). Events alone leave
    the end unchecked: a run with no event, or none after the last waypoint's
    turn, could end on another branch unseen. Not read where either run went
    through the chain (its P is the dynamics')."""
    if first["status"] != 0 or second["status"] != 0 or first["handoffs"] or second["handoffs"]:
        return ""
    (dy_a, P_a), (dy_b, P_b) = first["end"], second["end"]
    if abs(dy_a - dy_b) > SAME_TO * tol \
            or abs(P_a - P_b) > SAME_TO * tol * max(1.0, abs(P_b)):
        return (f"the last waypoint's point apart: (dy, P) = ({dy_a:.9g}, {P_a:.9g}), "
                f"({dy_b:.9g}, {P_b:.9g})")
    return ""


def one_at_two_tols(scene):
    """``--focus tolerance``: the scene at tol 1e-6 and at 1e-9. Explained when each
    run is (``one``) and they agree: the same status, the same events in the same
    order (up to the order at one point, and without the landings the looser tol
    cannot resolve: ``_unresolved_landings``), each event's dy and P within SAME_TO
    times the looser tol."""
    runs = [one({**scene, "solver": {**scene["solver"], "tol": t}}) for t in TOLERANCES]
    loose, tight = runs
    for o in runs:
        if o["verdict"] != "explained" or o["status"] == "rejected":
            return {**o, "scene": scene}
    tol = TOLERANCES[0]
    a, b = (_unresolved_landings(_by_point(o["events"], tol), tol) for o in runs)
    if loose["status"] == tight["status"] and all(o["dead_end"] for o in runs):
        # both stop where a snap's search has no route on that statics fixes (a dead
        # end for the chain): the search's own path is no answer, only where it began
        a, b = _before_last_search(a), _before_last_search(b)
    why = _disagreement((loose["status"], a, f"at tol {tol:g}"),
                        (tight["status"], b, f"at {TOLERANCES[1]:g}"), tol) \
        or _ends_apart(loose, tight, tol)
    return {**tight, "verdict": "unexplained" if why else "explained", "why": why,
            "seconds": loose["seconds"] + tight["seconds"], "scene": scene}


def symmetric_scene(rng):
    """``--focus models``: a symmetric scene (centred, identical ends), drawn as
    ``random_scene``, ``release_scene`` or ``variant_scene`` draw theirs, the
    offset dropped."""
    sc = [random_scene, release_scene, variant_scene][int(rng.integers(3))](rng)
    sc["load"].pop("offset", None)
    return sc


def _paired(events, tol):
    """Events with a full arch's left and right transition at one point (to SAME_TO
    tol) as one, the half arch's 'both'."""
    out = []
    for k, end, dy, P, during in events:
        if out and out[-1][0] == k and {out[-1][1], end} == {"left", "right"} \
                and abs(out[-1][2] - dy) <= SAME_TO * tol:
            out[-1] = (k, "both", dy, P, during)
            continue
        out.append((k, end, dy, P, during))
    return out


def _off_symmetry(r) -> float:
    """How far a symmetric scene's run strays off the symmetric states before it
    leaves them: the largest |Q| (relative to max(1, |P|)) and |x_p| on its rows
    up to its first followed branch point (all rows where none is). By symmetry
    both are zero there; the half arch has them so by construction, the full
    arch only by its solution. Not read past a hand-off (the chain's rows)."""
    n = len(r.points)
    for e in r.events:
        if e["kind"] == "handoff":
            return 0.0
        if e["kind"] == "branch_point" and e.get("followed") != "symmetric":
            n = next((i + 1 for i, row in enumerate(r.points.rows)
                      if row["dy"] == e["dy"] and row["P"] == e["P"]), n)
            break
    rows = r.points.rows[:n]
    return max([abs(row.get("Q") or 0.0) / max(1.0, abs(row["P"])) for row in rows]
               + [abs(row.get("x_p") or 0.0) for row in rows] + [0.0])


def one_on_both_models(scene):
    """``--focus models``: a symmetric scene on the half arch (solver.model =
    'auto') and on the full arch ('full'). Explained when each run is (``one``)
    and they agree: the same status and events (the full arch's left and right at
    one point paired, ``_paired``), each event's dy and P within SAME_TO tol, and
    the full arch's Q and x_p within SAME_TO tol of zero until it leaves the
    symmetric states (``_off_symmetry``). A refusal of the full arch alone is
    counted as such (its message names why)."""
    tol = scene["solver"]["tol"]
    half, full = (one({**scene, "solver": {**scene["solver"], "model": m}})
                  for m in ("auto", "full"))
    for o in (half, full):
        if o["verdict"] != "explained":
            return {**o, "scene": scene}
    if half["status"] == "rejected":
        return {**half, "scene": scene}
    if full["status"] == "rejected":
        return {**half, "models": "full arch refused", "scene": scene}
    a, b = _paired(half["events"], tol), _paired(full["events"], tol)
    if half["status"] == full["status"] and half["dead_end"] and full["dead_end"]:
        # both stop where a snap's search has no route: as at two tols, only where
        # the search began is compared (its last round before a cycle's repeat is
        # round-off's)
        a, b = _before_last_search(a), _before_last_search(b)
    why = _disagreement((half["status"], a, "on the half arch"),
                        (full["status"], b, "on the full"), tol) or _ends_apart(half, full, tol)
    if not why and full["off_symmetry"] > SAME_TO * tol:
        why = (f"the full arch's Q or x_p {full['off_symmetry']:.2e} off zero before it "
               "leaves the symmetric states")
    if (why and full["status"] == 2 and b and b[-1][0] == "self_contact"
            and len(a) >= len(b) and a[len(b) - 1][0] == "self_contact"
            and abs(a[len(b) - 1][2] - b[-1][2]) <= SAME_TO * tol
            and not _disagreement((2, a[:len(b) - 1], ""), (2, b[:-1], ""), tol)):
        # the tips meeting: the half arch holds them touching on the axis, the full
        # arch has no such model and stops there, saying so (docs/rules.md)
        return {**half, "models": "full arch stops where the tips touch", "scene": scene}
    return {**half, "verdict": "unexplained" if why else "explained", "why": why,
            "models": "agree" if not why else "differ",
            "seconds": half["seconds"] + full["seconds"], "scene": scene}


def one(scene):
    from elastica_bvp import load_scene, run
    t0 = time.perf_counter()
    try:
        load_scene(scene)
    except ValueError as exc:     # refused before any solve, with a message: explained
        return {"verdict": "explained", "why": "", "status": "rejected", "message": str(exc),
                "scene": scene}
    try:
        r = run(scene)
    except Exception:
        return {"verdict": "unexplained", "why": traceback.format_exc(limit=3), "scene": scene}
    why = None
    if not r.message:
        why = "no message"
    for c in NUMERIC:
        if not np.all(np.isfinite(r.points[c])):
            why = f"NaN in {c}"
    worst = r.summary()["max_residual"]       # the exact rows' (chain rows apart)
    if worst > scene["solver"]["tol"]:
        why = f"residual {worst:.2e} > tol"
    kinds = [e["kind"] for e in r.events]
    return {"verdict": "unexplained" if why else "explained", "why": why or "",
            "status": r.status, "message": r.message[:100], "seconds": time.perf_counter() - t0,
            "last_event": kinds[-1] if kinds else "", "handoffs": kinds.count("handoff"),
            "handbacks": kinds.count("handback"),
            "dead_end": DEAD_END in r.message,
            # for the models focus: the full arch's Q and x_p on its symmetric rows
            "off_symmetry": _off_symmetry(r),
            # where the run ended, for the foci that compare two runs (_ends_apart)
            "end": (float(r.points["dy"][-1]), float(r.points["P"][-1]))
            if len(r.points["dy"]) else None,
            "events": [(e["kind"], e.get("end", ""), e["dy"], e["P"], e.get("during", ""))
                       for e in r.events],
            "declined": [e["reason"] for e in r.events if e["kind"] == "handback_declined"],
            # located only to a bracket wider than tol (README: located_within)
            "coarse": [(e["kind"], e["located_within"]["scaled_arclength"])
                       for e in r.events if "located_within" in e],
            "scene": scene}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--n", type=int, default=200)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--workers", type=int, default=os.cpu_count())
    ap.add_argument("--focus", choices=("all", "offcentre", "pinned", "releases", "variants",
                                        "tolerance", "models"),
                    default="all")
    ap.add_argument("--draw", choices=("all", "offcentre", "pinned", "releases", "variants"),
                    default="all",
                    help="the scenes --focus tolerance draws (the other foci draw their own)")
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--dead-end", choices=("stop", "chain"), default="stop")
    args = ap.parse_args()
    rng = np.random.default_rng(args.seed)
    draws = {"all": random_scene, "offcentre": offcentre_scene, "pinned": pinned_scene,
             "releases": release_scene, "variants": variant_scene}
    if args.draw != "all" and args.focus != "tolerance":
        ap.error("--draw is for --focus tolerance (the other foci draw their own scenes)")
    draw = {**draws, "tolerance": draws[args.draw], "models": symmetric_scene}[args.focus]
    job_of = {"tolerance": one_at_two_tols, "models": one_on_both_models}.get(args.focus, one)
    scenes = [draw(rng) for _ in range(args.n)]
    if args.dead_end == "chain":        # drawn first: the same scenes as without it
        for sc in scenes:
            sc["solver"]["dead_end"] = "chain"
    t0 = time.perf_counter()
    pool = multiprocessing.Pool(args.workers)
    jobs = [pool.apply_async(job_of, (sc,)) for sc in scenes]
    out = []
    for sc, job in zip(scenes, jobs):
        try:
            # waited for from when its turn comes: at least --timeout of its run
            out.append(job.get(timeout=args.timeout))
        except multiprocessing.TimeoutError:
            out.append({"verdict": "unexplained", "why": f"over {args.timeout:g} s",
                        "status": "timeout", "seconds": args.timeout, "scene": sc})
    pool.terminate()
    wall = time.perf_counter() - t0
    by_status = collections.Counter(o.get("status", "exception") for o in out)
    bad = [o for o in out if o["verdict"] == "unexplained"]
    print("| status | count | meaning |")
    print("| --- | --- | --- |")
    from elastica_bvp.status import TERMINATION_MESSAGES
    for s, n in sorted(by_status.items(), key=lambda kv: str(kv[0])):
        meaning = {"rejected": "refused by validation", "timeout": "over the time limit"}.get(
            s, TERMINATION_MESSAGES.get(s, "exception"))
        print(f"| {s} | {n} | {meaning} |")
    slowest = max(out, key=lambda o: o.get("seconds", 0.0))
    labels = {"all": "random scenes", "offcentre": "off-centre friction scenes",
              "pinned": "deep pinned scenes", "releases": "deep centred releases",
              "variants": "random scenes, run other ways",
              "models": "symmetric scenes on the half and the full arch"}
    # --focus tolerance: the scenes its --draw names, at two tols
    label = (labels[args.draw] + " at tol 1e-6 and 1e-9" if args.focus == "tolerance"
             else labels[args.focus])
    if args.dead_end == "chain":
        label += " (dead_end = chain)"
        print(f"\nhand-offs to the chain: {sum(o.get('handoffs', 0) for o in out)}, "
              f"hand-backs to the exact elastica: {sum(o.get('handbacks', 0) for o in out)}; "
              f"declined: {dict(collections.Counter(w for o in out for w in o.get('declined', [])))}")
    if args.focus == "models":
        print("\nhalf and full arch:", dict(collections.Counter(o["models"] for o in out
                                                                 if "models" in o)))
    coarse = [c for o in out for c in o.get("coarse", [])]
    if coarse:      # each one said on its event: honest, but not to tol
        kinds = collections.Counter(k for k, _ in coarse)
        print(f"\nevents located only to a bracket wider than tol: {len(coarse)} in "
              f"{sum(bool(o.get('coarse')) for o in out)} scenes ({dict(kinds)}; widths "
              f"{min(w for _, w in coarse):.2g} to {max(w for _, w in coarse):.2g} "
              "in scaled arclength)")
    print(f"\n{args.n} {label} (seed {args.seed}) in {wall:.0f} s on {args.workers} "
          f"processes: {len(bad)} unexplained failures; slowest scene "
          f"{slowest.get('seconds', 0.0):.1f} s")
    print("slowest scene:", slowest["scene"])
    for o in bad:
        print("UNEXPLAINED:", o["why"], o["scene"])
    models = dict(collections.Counter(o["models"] for o in out if "models" in o))
    append_row(f"{label} {args.n} (seed {args.seed})", f"{args.workers} processes",
               f"{wall:.0f} s", f"{args.n / wall:.2f} scenes/s",
               f"unexplained failures: {len(bad)}; statuses {dict(by_status)}"
               + (f"; located only to a bracket: {len(coarse)}" if coarse else "")
               + (f"; models {models}" if models else ""))


if __name__ == "__main__":
    main()
