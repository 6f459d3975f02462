"""Sweeps (resume after a kill, dask on a LocalCluster), the phase map against the
analytic boundaries, snap prediction, and every paper figure at a coarse setting."""
import json
import math
import pathlib
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from elastica_bvp import linear, run
from elastica_bvp.sweep import load_sweep, run_sweep

ROOT = pathlib.Path(__file__).resolve().parents[1]
FIGS = sorted((ROOT / "examples" / "figures").glob("*.toml"))


def phase_sweep(n_phi, n_mu, phi=(20, 178), mu=(0.0, 1.2)):
    return {"kind": "phase", "tol": 1e-6,
            "base": {"arch": {"phi_deg": 90}, "ends": {"support": "friction", "mu": 0.2}},
            "grid": {"arch.phi_deg": {"start": phi[0], "stop": phi[1], "num": n_phi},
                     "ends.mu": {"start": mu[0], "stop": mu[1], "num": n_mu}},
            "plot": {"x": "arch.phi_deg", "y": "ends.mu", "color": "phase"}}


def records(folder):
    return [json.loads(l) for l in (folder / "results.jsonl").read_text().splitlines()]


def test_exact_phases_agree_with_the_analytic_boundaries(tmp_path):
    s = run_sweep(load_sweep(phase_sweep(12, 10)), tmp_path / "sw", executor="serial",
                  progress=False)
    assert s["failed"] == 0 and s["done"] == 120
    recs = records(tmp_path / "sw")
    checked = 0
    for r in recs:
        phi, mu = math.radians(r["params"]["arch.phi_deg"]), r["params"]["ends.mu"]
        b = float(linear.mu_unfold_pin(phi))         # +: unfolding side; -: folding side
        if abs(mu - abs(b)) < 0.02 or abs(phi - linear.phi_c()) < 0.02:
            continue                                   # too near a boundary to say
        checked += 1
        assert r["phase"] == linear.phase(phi, mu), r
        assert r["residual"] <= 1e-6
    assert checked > 80
    assert (tmp_path / "sw" / "map.png").stat().st_size > 0
    header = (tmp_path / "sw" / "results.csv").read_text().splitlines()[0]
    assert header.startswith("arch.phi_deg,ends.mu,phase")


def test_sweep_resumes_after_being_killed(tmp_path):
    spec = tmp_path / "s.toml"
    spec.write_text('kind = "phase"\ntol = 1e-6\n[base]\narch = { phi_deg = 90 }\n'
                    'ends = { support = "friction", mu = 0.2 }\n[grid]\n'
                    '"arch.phi_deg" = { start = 20, stop = 170, num = 30 }\n'
                    '"ends.mu" = { start = 0.0, stop = 1.0, num = 10 }\n')
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "elastica_bvp.cli", "sweep", str(spec), "--out", str(out),
           "--executor", "serial", "--quiet"]
    proc = subprocess.Popen(cmd, cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    stream = out / "results.jsonl"
    t0 = time.time()
    while time.time() - t0 < 120:
        if stream.exists() and len(stream.read_text().splitlines()) >= 40:
            break
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    before = {r["key"] for r in records(out)}
    assert 40 <= len(before) < 300, "the sweep must be killed part-way for this test"
    assert not (out / "summary.json").exists()
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["done"] == 300 and summary["failed"] == 0
    assert summary["computed_now"] <= 300 - len(before) + 1   # a line cut by the kill is redone
    keys = [r["key"] for r in records(out)]
    assert len(set(keys)) == 300
    # a different sweep into the same folder is refused, with exit status 2
    spec.write_text(spec.read_text().replace("num = 10", "num = 11"))
    p = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 2 and "different sweep" in p.stderr


def test_dask_executor_on_a_local_cluster(tmp_path):
    pytest.importorskip("dask.distributed")
    sw = load_sweep(phase_sweep(3, 3))
    a = run_sweep(sw, tmp_path / "dask", executor="dask", workers=2, progress=False)
    b = run_sweep(sw, tmp_path / "serial", executor="serial", progress=False)
    assert a["executor"] == "dask" and a["done"] == b["done"] == 9 and a["failed"] == 0
    ra = {r["key"]: r for r in records(tmp_path / "dask")}
    for r in records(tmp_path / "serial"):
        assert ra[r["key"]]["phase"] == r["phase"]
        assert ra[r["key"]]["fx_over_fy_stuck"] == pytest.approx(r["fx_over_fy_stuck"], rel=1e-12)


def test_a_run_sweep_reports_each_scene_with_its_evidence(tmp_path):
    """kind = "run": whole runs per grid point, each with its status and residual,
    which end slips first, the snap count and which ends the first snap sets slipping. Checked against what the
    sweep does not compute: the linear theory's phase, and the pinned (hinge-hinge)
    branch, on which the end that snaps first is the one that reaches |f_x/f_y| = mu."""
    tol = 1e-8
    sw = load_sweep({"kind": "run", "tol": tol,
                     "base": {"arch": {"phi_deg": 110},
                              "ends": {"support": "friction", "mu": 0.4},
                              "load": {"path": [0.0, 0.4], "indenter": "held"}},
                     "grid": {"load.offset": [0.0, 0.128], "ends.mu": [0.3, 0.4]},
                     "plot": {"x": "load.offset", "y": "ends.mu",
                              "color": "first_snap_ends"}})
    s = run_sweep(sw, tmp_path / "sw", executor="serial", progress=False)
    assert s["failed"] == 0 and s["statuses"] == {"0": 4} and s["max_residual"] <= tol
    assert all(r["tol"] == tol and r["max_residual"] <= r["tol"] for r in records(tmp_path / "sw"))
    recs = {(r["params"]["load.offset"], r["params"]["ends.mu"]): r
            for r in records(tmp_path / "sw")}
    # mu = 0.3 is below the unfolding boundary (0.36 at 110 deg): the ends slip
    # outward from the start, and nothing snaps, centred or not
    assert linear.phase(math.radians(110), 0.3) == "unfolding"
    for e in (0.0, 0.128):
        assert recs[e, 0.3]["snaps"] == 0 and recs[e, 0.3]["dx_end"] > 0.1
        assert recs[e, 0.3]["first_slip_dy"] == pytest.approx(0.0, abs=tol)
    # centred, mu = 0.4: the half arch; one snap, both ends at once, where the pinned
    # branch reaches the cone
    c = recs[0.0, 0.4]
    assert c["model"].startswith("half_arch") and c["snaps"] == 1
    assert c["first_snap_ends"] == c["first_slip_end"] == "both"
    assert c["first_slip_dy"] == pytest.approx(c["dy_snap"], abs=tol)
    hh = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
              "load": {"path": [0, c["dy_snap"]]}, "solver": {"tol": tol}})
    assert abs(hh.points["fx"][-1] / hh.points["fy"][-1]) == pytest.approx(0.4, rel=100 * tol)
    assert hh.points["P"][-1] == pytest.approx(c["P_before"], rel=100 * tol)
    # e/R = 0.128: two snaps, the far (left) end alone first; on the pinned full arch
    # the left end is the one at |f_x/f_y| = mu there, the right end inside its cone
    o = recs[0.128, 0.4]
    assert o["model"].startswith("full_arch") and o["snaps"] == 2
    assert o["first_snap_ends"] == o["first_slip_end"] == "left"
    assert o["first_slip_dy"] == pytest.approx(o["dy_snap"], abs=tol)   # its slip is the snap
    hh = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
              "load": {"path": [0, o["dy_snap"]], "offset": 0.128, "indenter": "held"},
              "solver": {"tol": tol}})
    last = hh.points.rows[-1]
    assert abs(last["fx_left"] / last["fy_left"]) == pytest.approx(0.4, rel=100 * tol)
    assert abs(last["fx_right"] / last["fy_right"]) < 0.35
    assert last["P"] == pytest.approx(o["P_before"], rel=100 * tol)
    # the second snap, later, with its own drop, lands near the centred landing force
    # (the paper: "to a value comparable to that for e/R = 0")
    assert o["dy_snap_2"] > o["dy_snap"] and o["force_drop_2"] > 0 and o["force_drop"] > 0
    assert o["P_after_2"] == pytest.approx(c["P_after"], rel=0.05)
    assert "dy_snap_2" not in c
    # the table carries each run's message; the map is drawn
    header = (tmp_path / "sw" / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:3] == ["load.offset", "ends.mu", "status"] and header[-1] == "message"
    assert (tmp_path / "sw" / "map.png").stat().st_size > 10_000


def test_snap_prediction_matches_the_hinge_hinge_branch():
    p = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", "snap", "--phi-deg", "110",
                        "--mu", "0.4", "--json"], cwd=ROOT, capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    assert out["snap"] and out["force_drop"] > 0 and out["dx_after"] > 0
    # independent: the hinge-hinge scene reaches |Fx/Fy| = mu exactly there
    hh = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
              "load": {"path": [0, out["dy_snap"]]}, "solver": {"tol": 1e-8}})
    assert abs(hh.points["fx"][-1] / hh.points["fy"][-1]) == pytest.approx(0.4, rel=1e-7)
    assert hh.points["P"][-1] == pytest.approx(out["P_before"], rel=1e-7)
    # no snap for an arch that slips from the start
    q = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", "snap", "--phi-deg", "110",
                        "--mu", "0.2"], cwd=ROOT, capture_output=True, text=True)
    assert q.returncode == 0 and "no snap" in q.stdout


def test_no_snap_where_the_pinned_branch_stays_inside_the_cone():
    """At 110 deg the hinge-hinge branch's |fx/fy| rises to 0.961 as the load point
    comes down to the substrate: an arch with mu above that is pushed flat without a
    snap, and the prediction says so, with that ratio; just below it, it snaps."""
    from elastica_bvp.phases import predict_snap
    tol = 1e-8
    h = (1.0 - math.cos(math.radians(110))) / math.radians(110)
    hh = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
              "load": {"path": [0, h * (1 - 1e-6)]}, "solver": {"tol": tol}})
    rows = [r for r in hh.points.rows if r["fy"] > 0]
    largest = max(abs(r["fx"] / r["fy"]) for r in rows)
    assert hh.status == 0 and 0.95 < largest < 0.97
    out = predict_snap(110, 0.97, tol=tol)
    assert not out["snap"] and out["largest_fx_over_fy"] == pytest.approx(largest, rel=100 * tol)
    assert out["message"].startswith(f"no snap: pushed down to the load point's height "
                                     f"(dy = {h:.4g})")
    assert predict_snap(110, 0.95, tol=tol)["dy_snap"] < h


@pytest.mark.parametrize("args,needle", [
    (["snap", "--phi-deg", "200", "--mu", "0.4"], "--phi-deg"),
    (["snap", "--phi-deg", "100", "--mu", "nan"], "--mu"),
    (["sweep", "missing.toml", "--out", "x"], "cannot read sweep file"),
    (["figure", "missing.toml"], "cannot read figure file"),
])
def test_bad_input_exit_2(args, needle, tmp_path):
    p = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", *args], cwd=tmp_path,
                       capture_output=True, text=True)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and needle in lines[0]


def test_bad_sweep_files(tmp_path):
    base = {"kind": "phase", "base": {"arch": {"phi_deg": 90},
                                      "ends": {"support": "friction", "mu": 0.2}}}
    for grid, msg in (({"arch.phi_deg": []}, "empty"),
                      ({"arch.phi_deg": {"start": 0, "stop": 1}}, "start, stop, num"),
                      ({"arch.phi_deg": [200]}, "arch.phi_deg must be in"),
                      ({"arch.radius": [1]}, "unknown key")):
        with pytest.raises(ValueError, match=msg):
            load_sweep({**base, "grid": grid})
    with pytest.raises(ValueError, match="kind must be"):
        load_sweep({**base, "kind": "magic", "grid": {"ends.mu": [0.1]}})


@pytest.mark.parametrize("change,msg", [
    ({"grid": {"arch.phi_deg": {"start": 0, "stop": 1, "num": 3, "step": 1}}},
     r"grid.arch.phi_deg must be a list or \{start, stop, num\}"),
    ({"grid": {"arch.phi_deg": {"start": "a", "stop": 1, "num": 3}}},
     r"grid.arch.phi_deg.start must be a finite number"),
    ({"grid": {"arch.phi_deg": {"start": 10, "stop": float("inf"), "num": 3}}},
     r"grid.arch.phi_deg.stop must be a finite number"),
    ({"grid": {"arch.phi_deg": {"start": 10, "stop": 20, "num": 0}}},
     r"grid.arch.phi_deg.num must be a positive integer"),
    ({"grid": {"arch.phi_deg": {"start": 10, "stop": 20, "num": 2.5}}},
     r"grid.arch.phi_deg.num must be a positive integer"),
    ({"grid": {"arch.phi_deg": "90"}}, r"grid.arch.phi_deg must be a list"),
    ({"colour": "red"}, r"unknown key 'colour' \(known: "),
    ({"base": 3}, r"base must be a scene table or a scene file name"),
    ({"base": "no_such_scene.toml"}, r"base: cannot read scene no_such_scene.toml"),
    ({"grid": {}}, r"grid must be a table of scene keys -> values"),
    ({"grid": 3}, r"grid must be a table of scene keys -> values"),
    ({"plot": {"size": 3}}, r"plot takes x, y and color"),
    ({"plot": {"x": "ends.mu"}}, r"plot.x = 'ends.mu' is not a grid key \(arch.phi_deg\)"),
    ({"plot": {"color": "P_after"}}, r"plot.color = 'P_after' is not an output of kind 'phase'"),
    ({"base": {"arch": {"phi_deg": 90}, "ends": {"support": "pinned"}}},
     r"kind = 'phase' needs friction ends with ends.mu \(grid point"),
])
def test_a_bad_sweep_is_refused_before_anything_runs(change, msg):
    """Each part of a sweep file checked, one line naming the key: the grid's ranges,
    the top-level keys, the base scene, the plot's axes and colour, and what the
    kind needs of the scenes."""
    sw = {"kind": "phase", "base": {"arch": {"phi_deg": 90},
                                    "ends": {"support": "friction", "mu": 0.2}},
          "grid": {"arch.phi_deg": [80.0, 100.0]}}
    sw.update(change)
    with pytest.raises(ValueError, match=msg) as exc:
        load_sweep(sw)
    assert "\n" not in str(exc.value)


def test_a_sweep_file_that_is_not_toml_or_not_a_table(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("kind = [unclosed\n")
    with pytest.raises(ValueError, match=r"sweep file .*bad.toml is not valid TOML"):
        load_sweep(bad)
    with pytest.raises(ValueError, match="a sweep is a TOML file or a dict"):
        load_sweep(3)


@pytest.mark.parametrize("spec", FIGS, ids=[p.stem for p in FIGS])
def test_every_figure_renders_coarse(spec, tmp_path):
    p = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", "figure", str(spec),
                        "--out", str(tmp_path), "--coarse"], cwd=ROOT, capture_output=True,
                       text=True)
    assert p.returncode == 0, p.stderr
    png = tmp_path / f"{spec.stem}.png"
    assert png.stat().st_size > 10_000


SWEEPS = sorted((ROOT / "examples" / "sweeps").glob("*.toml"))


@pytest.mark.parametrize("spec", SWEEPS, ids=[p.stem for p in SWEEPS])
def test_every_sweep_example_runs_coarse(spec, tmp_path):
    sw = load_sweep(spec)
    sw["axes"] = {k: v[:: max(1, len(v) // 2)][:2] for k, v in sw["axes"].items()}
    s = run_sweep(sw, tmp_path / "sw", executor="serial", progress=False)
    assert s["done"] == s["points"] and s["failed"] == 0
    assert (tmp_path / "sw" / "map.png").stat().st_size > 0


def test_the_drawn_curve_between_steps_is_the_elastica_not_a_chord():
    """The force figure draws each interval between two computed points as a cubic
    Hermite curve with the path's own tangents. Checked against exact points at
    every interval's midpoint (a second run with a waypoint there): within 1e-4 of
    P_max, a thirtieth of a pixel of the figure; the chord is off by ~3e-3 (a
    pixel), so the check has teeth."""
    from elastica_bvp.plots import force_curve
    sc = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
          "load": {"path": [0, 0.3]}, "solver": {"tol": 1e-8}}
    r = run(sc)
    dy, P = r.points["dy"], r.points["P"]
    x, y = force_curve(r)
    assert np.all(np.diff(x) > 0)                  # the pinned branch rises in dy
    mids = 0.5 * (dy[1:] + dy[:-1])
    fine = run(dict(sc, load={"path": [0.0, *mids, 0.3]}))
    exact = []
    for m in mids:
        row = min(fine.points.rows, key=lambda q: abs(q["dy"] - m))
        assert abs(row["dy"] - m) < 1e-9 and row["residual"] <= 1e-8
        exact.append(row["P"])
    drawn = np.abs(np.interp(mids, x, y) - exact) / P.max()
    chord = np.abs(0.5 * (P[1:] + P[:-1]) - exact) / P.max()
    assert drawn.max() <= 1e-4
    assert chord.max() >= 1e-3


def test_the_drawn_curve_passes_through_every_point_and_keeps_kinks():
    """Push past the snap and release (mu = 0.2 at 110 deg: slip out, re-stick on
    reversal, slip in): the drawn curve goes through every computed point, and an
    interval across a change of model (a stick/slip transition: a true kink) is its
    chord, not a curve smoothed over the kink."""
    from elastica_bvp.plots import force_curve
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.2},
             "load": {"path": [0, 0.2, 0]}, "solver": {"tol": 1e-6}})
    assert r.status == 0
    x, y = force_curve(r)
    rows = r.points.rows
    # walk the drawn curve: each computed point in turn, and how many drawn points
    # lie between it and the next (0: the chord)
    at, between = 0, []
    assert (x[0], y[0]) == (rows[0]["dy"], rows[0]["P"])
    for q in rows[1:]:
        hit = at + 1
        while (x[hit], y[hit]) != (q["dy"], q["P"]):
            hit += 1
        between.append(hit - at - 1)
        at = hit
    assert at == len(x) - 1
    kinks = [i for i in range(len(rows) - 1) if r._states[i][0] is not r._states[i + 1][0]]
    assert kinks                                   # the re-stick at reversal, the slip in
    assert all(between[i] == 0 for i in kinks)
    assert sum(b > 0 for b in between) > len(rows) // 2    # most intervals are curves


def test_the_shapes_of_a_push_and_release_are_drawn_in_path_order():
    """On a push to 0.2 and back (110 deg, mu = 0.2) the shapes figure samples the
    path's travel in dy, not dy alone: the rows come in the order they were run,
    each within a step of its even place along the travel (push: dy = place;
    release: dy = 0.4 - place), the last shape (the first one again) left out; each
    label says push or release by the waypoint its row runs to."""
    from elastica_bvp.plots import shape_rows, shapes_figure
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.2},
             "load": {"path": [0, 0.2, 0]}, "solver": {"tol": 1e-6}})
    assert r.status == 0
    dy = r.points["dy"]
    rows = shape_rows(r, 6)
    assert rows == sorted(rows) and rows[0] == 0 and len(set(rows)) == 6
    step = np.abs(np.diff(dy)).max()
    turn = int(np.argmax(dy))
    assert dy[turn] == pytest.approx(0.2, abs=1e-12)
    for k, j in enumerate(rows):
        place = 0.4 * k / 6           # the fourth, 0.2, is the turn itself: on the push
        assert dy[j] == pytest.approx(min(place, 0.4 - place), abs=step)
        assert (j <= turn) == (k <= 3)
    labels = [t.get_text() for t in shapes_figure(r).axes[0].get_legend().get_texts()]
    assert [t.endswith(", push)") for t in labels] == [j <= turn for j in rows]
    assert [t.endswith(", release)") for t in labels] == [j > turn for j in rows]


def test_the_shapes_figure_zooms_on_the_first_self_contact():
    """Where the arms meet, the picture of the whole arch is too small to show it: a
    second panel draws the same shapes in a box of 0.2 L about the first self
    contact's point (the event's ``where``), marked; a run with no self contact
    has the one panel. On examples/spring_tip_on_arm.toml the tip lands on the
    other arm beside its hinge, at the point the event says."""
    import tomllib
    from elastica_bvp.plots import shapes_figure
    with open(ROOT / "examples" / "spring_tip_on_arm.toml", "rb") as f:
        scene = tomllib.load(f)
    scene["load"]["path"] = [0.0, 0.2]          # past the touch (dy = 0.146)
    r = run(scene)
    touch = next(e for e in r.events if e["kind"] == "self_contact")
    x, y = touch["where"]["x"], touch["where"]["y"]
    fig = shapes_figure(r)
    assert len(fig.axes) == 2
    zoom = fig.axes[1]
    (x0, x1), (y0, y1) = zoom.get_xlim(), zoom.get_ylim()
    assert x1 - x0 == pytest.approx(0.2) and y1 - y0 == pytest.approx(0.2)
    assert x0 < x < x1 and y0 < y < y1 and y0 < 0.0       # the substrate in view
    marks = [ln for ln in zoom.lines if ln.get_marker() == "x"]
    assert marks and tuple(marks[0].get_xydata()[0]) == pytest.approx((x, y))
    # the whole arch beside it, with its legend; without a self contact, one panel
    assert fig.axes[0].get_legend() is not None
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0, 0.1]}, "solver": {"tol": 1e-6}})
    assert len(shapes_figure(r).axes) == 1


def test_the_shapes_figure_zooms_on_a_rod_held_on_the_substrate():
    """Where a rod comes down on the substrate beside its clamp (no self contact),
    the second panel zooms on the held contact's point, titled so; the point is
    on the substrate, in the box."""
    from elastica_bvp.plots import shapes_figure
    r = run({"arch": {"phi_deg": 172.0}, "ends": {"support": "clamped"},
             "load": {"path": [0.0, 0.43]}, "solver": {"tol": 1e-6}})
    touch = next(e for e in r.events if e["kind"] == "substrate_contact")
    assert touch["followed"] and touch["where"]["y"] == 0.0
    fig = shapes_figure(r)
    assert len(fig.axes) == 2
    zoom = fig.axes[1]
    (x0, x1), (y0, y1) = zoom.get_xlim(), zoom.get_ylim()
    assert x0 < touch["where"]["x"] < x1 and y0 < 0.0 < y1
    assert zoom.get_title().startswith("a rod held on the substrate")


def test_figures_are_made_without_pyplot():
    """A run's figures and a sweep's map are plain matplotlib Figures: nothing is
    registered with pyplot (a loop of runs used to keep every figure alive), and
    no backend is forced on the user's session (a notebook keeps its own)."""
    import matplotlib
    import matplotlib.pyplot as plt
    from matplotlib.figure import Figure
    from elastica_bvp import plots
    backend = matplotlib.get_backend()
    open_before = plt.get_fignums()
    r = run({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
             "load": {"path": [0.0, 0.4]}})
    figs = [plots.force_figure(r), plots.shapes_figure(r)]
    assert all(isinstance(f, Figure) for f in figs)
    assert plt.get_fignums() == open_before and matplotlib.get_backend() == backend
    # and they draw: the force curve has its snap
    assert any("snap" in t.get_text() for t in figs[0].axes[0].texts)
