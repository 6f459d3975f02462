"""CLI and scene files: outputs, JSON keys, bad input (exit 2, one line, nothing written)."""
import csv
import json
import math
import pathlib
import subprocess
import sys

import pytest

from elastica_bvp import linear, load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
# examples that only show what they are for run whole: those are tested where they are
RUN_WHOLE_ELSEWHERE = {"deep_snap_lands_lying": "tests/test_handoff.py",
                       "held_lift_off_fold": "tests/test_lift_off.py",
                       "spring_tip_on_arm": "tests/test_tip_on_arm_ends.py"}
EXAMPLES = sorted(p for p in (ROOT / "examples").glob("*.toml")
                  if p.stem not in RUN_WHOLE_ELSEWHERE)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "elastica_bvp.cli", *args],
                          capture_output=True, text=True, cwd=ROOT)


def test_linear_json_has_the_documented_keys():
    p = cli("linear", "--phi-deg", "110", "--mu", "0.4", "--json")
    assert p.returncode == 0, p.stderr
    out = json.loads(p.stdout)
    for key in ("phi_deg", "C", "C_inv", "K_pin", "K_unfold", "K_fold", "K_spring",
                "dx_over_dy", "mu_unfold_pin", "mu_fold_pin", "phase", "phi_c_deg", "mu_c"):
        assert key in out, key
    assert out["K_spring"] is None and out["phase"] == "pinning"
    assert out["K_pin"] == pytest.approx(float(linear.K_pin(1.9198621771937625)), rel=1e-12)
    p = cli("linear", "--phi-deg", "110", "--k", "10", "--json")
    out = json.loads(p.stdout)
    assert out["K_spring"] == pytest.approx(float(linear.K_el(1.9198621771937625, 10)), rel=1e-12)
    table = cli("linear", "--phi-deg", "110", "--mu", "0.4")
    assert table.returncode == 0 and "K_pin" in table.stdout and "141.549" in table.stdout


@pytest.mark.parametrize("args,opt", [
    (["--phi-deg", "0"], "--phi-deg"), (["--phi-deg", "181"], "--phi-deg"),
    (["--phi-deg", "nan"], "--phi-deg"), (["--phi-deg", "abc"], "--phi-deg"),
    (["--phi-deg", "90", "--mu", "-1"], "--mu"), (["--phi-deg", "90", "--k", "-2"], "--k"),
    (["--phi-deg", "90", "--mu", "inf"], "--mu"), ([], "--phi-deg"),
])
def test_linear_bad_input(args, opt):
    p = cli("linear", *args)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and opt in lines[0] and "Traceback" not in p.stderr


def test_run_writes_complete_outputs(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[arch]\nphi_deg = 110\n[ends]\nsupport = "friction"\nmu = 0.4\n'
                     '[load]\npath = [0.0, 0.4]\n[solver]\ntol = 1e-6\n')
    out = tmp_path / "out"
    p = cli("run", str(scene), "--out", str(out), "--json")
    assert p.returncode == 0, p.stderr
    for f in ("points.csv", "events.json", "summary.json", "force.png", "shapes.png"):
        assert (out / f).stat().st_size > 0, f
    summ = json.loads((out / "summary.json").read_text())
    assert summ["status"] == 0 and summ["model"].startswith("half_arch")
    assert any("friction" in s for s in summ["effects"]["included"])
    header = (out / "points.csv").read_text().splitlines()[0].split(",")
    for col in ("dy", "P", "fx", "fy", "dx", "state", "residual"):
        assert col in header
    printed = json.loads(p.stdout)
    assert [e["kind"] for e in printed["events"]] == ["stick_to_slip", "snap"]
    # the snap's unstable branch is on disk: the slipping branch of equilibria that
    # turns back in dy from the snap point and returns to the snap's dy at its
    # landing (displacement control), every row an equilibrium to tol
    (snap,) = [e for e in printed["events"] if e["kind"] == "snap"]
    with open(out / "unstable.csv") as fh:
        rows = list(csv.DictReader(fh))
    assert len(rows) == summ["unstable_points"] > 2 and summ["unstable_branches"] == 1
    assert {r["branch"] for r in rows} == {"0"}
    assert float(rows[0]["P"]) == pytest.approx(snap["P_before"], rel=1e-12)
    assert float(rows[-1]["P"]) == pytest.approx(snap["P_after"], rel=1e-12)
    for r in (rows[0], rows[-1]):
        assert float(r["dy"]) == pytest.approx(snap["dy_snap"], abs=1e-6)
    assert all(float(r["dy"]) < snap["dy_snap"] for r in rows[1:-1])
    assert {r["state"] for r in rows} == {"slip_out"}
    # each row's stiffness is the branch's own slope: between two rows of one sign
    # the chord has it too (the fold turns it through infinity), and over the first,
    # short step the trapezoid rule gives the change in P
    dy, P, k = ([float(r[c]) for r in rows] for c in ("dy", "P", "stiffness"))
    for i in range(len(rows) - 1):
        if k[i] * k[i + 1] > 0:
            assert (P[i + 1] - P[i]) / (dy[i + 1] - dy[i]) * k[i] > 0
    assert 0.5 * (k[0] + k[1]) * (dy[1] - dy[0]) == pytest.approx(P[1] - P[0], rel=1e-3)
    assert max(float(r["residual"]) for r in rows) == summ["unstable_max_residual"] <= 1e-6
    # rerun into the same folder replaces it whole
    assert cli("run", str(scene), "--out", str(out), "--no-figures").returncode == 0
    assert not (out / "force.png").exists()


def test_a_run_without_a_snap_writes_an_empty_unstable_table(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text('[arch]\nphi_deg = 90\n[ends]\nsupport = "friction"\nmu = 0.2\n'
                     '[load]\npath = [0.0, 0.1]\n')
    out = tmp_path / "out"
    assert cli("run", str(scene), "--out", str(out), "--no-figures").returncode == 0
    lines = (out / "unstable.csv").read_text().splitlines()
    assert len(lines) == 1
    assert lines[0].split(",") == ["branch"] + (out / "points.csv").read_text(
        ).splitlines()[0].split(",")
    assert "unstable_points" not in json.loads((out / "summary.json").read_text())


def test_full_arch_snap_lines_name_both_ends_and_an_unfixed_route(tmp_path):
    """The off-centre example: its snap line gives both ends' dx and which slip,
    and flags the jump whose route statics does not fix, as events.json does."""
    out = tmp_path / "o"
    p = cli("run", str(ROOT / "examples" / "fig5d_off_centre.toml"), "--out", str(out),
            "--no-figures")
    assert p.returncode == 0, p.stderr
    snaps = [e for e in json.loads((out / "events.json").read_text()) if e["kind"] == "snap"]
    lines = [ln for ln in p.stdout.splitlines() if ln.strip().startswith("snap at")]
    assert len(lines) == len(snaps) == 1
    assert "dx_left" in lines[0] and "slipping: left, right" in lines[0]
    assert snaps[0]["path_obeys_friction"] is False
    assert "the route is the fallback's" in lines[0]


@pytest.mark.parametrize("body,key", [
    ("[arch]\nphi_deg = 180\n", "arch.phi_deg"),
    ("[arch]\nphi_deg = 'x'\n", "arch.phi_deg"),
    ("[arch]\nphi_deg = nan\n", "arch.phi_deg"),
    ("[arch]\nphi_deg = 90\nradius = 2\n", "arch.radius"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'glue'\n", "ends.support"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'friction'\nmu = -0.1\n", "ends.mu"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'friction'\n", "ends.mu"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'spring'\nk = -1\n", "ends.k"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\nmu = 0.3\n", "ends.mu"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[load]\npath = [0, 0.7]\n", "load.path[1]"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[load]\npath = [0.1, 0.2]\n", "load.path[0]"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[solver]\ntol = 1e-20\n", "solver.tol"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[solver]\nmethod = 'euler'\n", "solver.method"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[solver]\nmax_force = 0\n", "solver.max_force"),
    ("[arch]\nphi_deg = 90\n[ends]\nsupport = 'pinned'\n[load]\ncontrol = 'force'\n"
     "path = [0, 5]\n[solver]\nmax_force = 3\n", "solver.max_force"),
    ("[arch\nphi_deg = 90\n", "not valid TOML"),
])
def test_bad_scenes_exit_2_and_write_nothing(tmp_path, body, key):
    scene = tmp_path / "bad.toml"
    scene.write_text(body)
    out = tmp_path / "out"
    p = cli("run", str(scene), "--out", str(out))
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and key in lines[0], p.stderr
    assert not out.exists() and list(tmp_path.iterdir()) == [scene]
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_scene(scene)


def test_unreadable_scene(tmp_path):
    p = cli("run", str(tmp_path / "missing.toml"), "--out", str(tmp_path / "o"))
    assert p.returncode == 2 and "cannot read scene file" in p.stderr
    assert not (tmp_path / "o").exists()


def test_without_out_a_run_writes_to_out_named_for_its_scene(tmp_path):
    """--out defaults to out/<the scene file's name>, under the working folder; a
    scene that is refused creates nothing there."""
    scene = tmp_path / "short push.toml"
    scene.write_text('[arch]\nphi_deg = 110\n[ends]\nmu = 0.4\n[load]\npath = [0.0, 0.01]\n')
    work = tmp_path / "work"
    work.mkdir()
    p = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", "run", str(scene),
                        "--no-figures"], capture_output=True, text=True, cwd=work)
    assert p.returncode == 0, p.stderr
    out = work / "out" / "short push"
    assert json.loads((out / "summary.json").read_text())["status"] == 0
    assert f"wrote {pathlib.Path('out') / 'short push'}/" in p.stdout
    bad = tmp_path / "bad.toml"
    bad.write_text("[arch]\nphi_deg = 200\n")
    p = subprocess.run([sys.executable, "-m", "elastica_bvp.cli", "run", str(bad)],
                       capture_output=True, text=True, cwd=work)
    assert p.returncode == 2 and sorted(x.name for x in (work / "out").iterdir()) == [
        "short push"]


def assert_the_plan_said_what_ran(raw, r):
    """``plan`` (nothing solved) names the model and the effects the run reports,
    but for what only the run can know: where the full arch or the chain took over
    (the model name's tail), and whether a dead end came (solver.dead_end = 'chain')."""
    from elastica_bvp.plan import DEAD_END_PLAN, HAND_BACK_PLAN, plan
    p = plan(raw)
    assert r.model.startswith(p["model"]), (r.model, p["model"])
    ran_in = [e for e in r.effects["included"]
              if not e.startswith(("at the dead end, the discrete chain", "the hand-back"))]
    ran_out = [e for e in r.effects["excluded"] if not e.startswith(
        ("on the chain: ", "the chain (solver.dead_end = 'chain'): no dead end met"))]
    assert ran_in == [e for e in p["included"] if e not in (DEAD_END_PLAN, HAND_BACK_PLAN)]
    assert ran_out == p["excluded"]
    assert p["contacts"] == r.effects["contacts"]


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_examples_run_coarse(path):
    import tomllib

    from elastica_bvp import run
    raw = tomllib.loads(path.read_text())
    if raw.get("solver", {}).get("model") == "chain":
        raw["chain"]["nodes"] = 9                   # coarse: the fewest nodes that snap
        r = run(raw)
        assert r.success, r.message
        settled = r.points["settled"] == True       # noqa: E712 (an object column)
        assert settled.any() and max(r.points["residual"][settled]) <= 1e-5
        assert_the_plan_said_what_ran(raw, r)
        return
    raw.setdefault("solver", {})["tol"] = 1e-5      # coarse: the examples must run, fast
    if raw["solver"].get("dead_end") == "chain":
        # just past the hand-off (dy = 0.088): the whole example takes ~25 s
        raw["load"]["path"] = [0.0, 0.095]
    r = run(raw)
    assert r.success, r.message
    # the exact rows against tol (a hand-off's chain rows have their own measure)
    assert r.summary()["max_residual"] <= 1e-5
    if raw["solver"].get("dead_end") == "chain":
        assert r.solver["exact_status"] < 0 and r.points.rows[-1]["settled"]
    assert_the_plan_said_what_ran(raw, r)


def test_max_force_stops_where_P_reaches_it(tmp_path):
    """solver.max_force = 20 on the main job (the snap is at P = 26.3): the run stops
    with status 4 on the pinned branch, at P = 20 located to the tolerance; a second
    run pushed to that dy (no cap) finds P = 20 there. The CLI writes the run whole
    and exits 0 (a stop asked for is a success)."""
    from elastica_bvp import run
    tol = 1e-8
    sc = {"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
          "load": {"path": [0, 0.6]}, "solver": {"tol": tol, "max_force": 20.0}}
    r = run(sc)
    assert r.status == 4 and r.success and "max_force" in r.message
    last, ev = r.points.rows[-1], r.events[-1]
    assert ev["kind"] == "max_force" and ev["P"] == last["P"]
    assert abs(last["P"] - 20.0) <= 100 * tol * 20.0 and last["residual"] <= tol
    assert not [e for e in r.events if e["kind"] == "snap"]
    assert r.solver["max_force"] == 20.0
    again = run(dict(sc, load={"path": [0, last["dy"]]}, solver={"tol": tol}))
    assert again.status == 0
    assert again.points.rows[-1]["P"] == pytest.approx(20.0, abs=100 * tol * 20.0)
    scene = tmp_path / "s.toml"
    scene.write_text('[arch]\nphi_deg = 110\n[ends]\nsupport = "friction"\nmu = 0.4\n'
                     '[load]\npath = [0.0, 0.6]\n[solver]\ntol = 1e-6\nmax_force = 20\n')
    p = cli("run", str(scene), "--out", str(tmp_path / "out"), "--no-figures")
    assert p.returncode == 0, p.stderr
    assert json.loads((tmp_path / "out" / "summary.json").read_text())["status"] == 4


def test_the_switch_to_multiple_shooting_is_printed_with_its_pieces(tmp_path):
    """The deep push example passes an amplification of 1e3 at P ~ 69: the CLI says
    what the full arch switched to and into how many pieces, and summary.json lists
    the method."""
    p = cli("run", "examples/deep_push_max_force.toml", "--out", str(tmp_path / "o"),
            "--no-figures")
    assert p.returncode == 0, p.stderr
    lines = [ln for ln in p.stdout.splitlines() if "method_switch" in ln]
    assert len(lines) == 1 and "to multiple shooting (2 pieces per end) at dy = " in lines[0]
    summary = json.loads((tmp_path / "o" / "summary.json").read_text())
    assert summary["solver"]["methods_used"] == ["multiple shooting", "shooting"]


def test_max_force_bounds_a_push_toward_the_substrate():
    """The deep push that crawled without a cap on single shooting (147.6 deg, free
    indenter, e/R = 0.445, to 0.95 of the indented point's height: the near end lies
    down and P grows steeply, to ~2400). With max_force = 150 it stops there, every
    point within tol. The chain (a second model) stops at its cap too, once it
    moves with the loading."""
    from elastica_bvp import run
    phi, off, tol = 147.6, 0.445, 1e-6
    h = (math.cos(off) - math.cos(math.radians(phi))) / math.radians(phi)
    r = run({"arch": {"phi_deg": phi}, "ends": {"support": "pinned"},
             "load": {"path": [0, 0.95 * h], "offset": off, "indenter": "free"},
             "solver": {"tol": tol, "max_force": 150.0}})
    assert r.status == 4
    assert r.points.rows[-1]["P"] == pytest.approx(150.0, abs=100 * tol * 150.0)
    assert max(r.points["residual"]) <= tol
    assert "lying" in set(r.points["state_left"]) | set(r.points["state_right"])
    c = run({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"},
             "load": {"path": [0, 0.3]}, "solver": {"model": "chain", "max_force": 15.0},
             "chain": {"nodes": 15}})
    assert c.status == 4 and c.events[-1]["kind"] == "max_force"
    assert 15.0 <= c.points.rows[-1]["P"] < 15.5
    assert max(c.points["P"][:-1]) < 15.0


def test_a_fold_at_a_lift_off_and_its_search_s_events_are_marked(tmp_path):
    """Held indenter, 150 deg, e/R = 0.4, mu = 0.15 (test_lift_off): the far end lifts
    off, a fold, and the snap's search on one foot ends where the other end's force
    is gone too (-2). The CLI marks where the fold is and which events lie on the
    search, off the path; the exit status is 1, as for every negative status."""
    scene = tmp_path / "s.toml"
    scene.write_text('[arch]\nphi_deg = 150\n[ends]\nsupport = "friction"\nmu = 0.15\n'
                     '[load]\npath = [0.0, 0.1]\noffset = 0.4\nindenter = "held"\n')
    p = cli("run", str(scene), "--out", str(tmp_path / "out"), "--no-figures")
    assert p.returncode == 1 and "(status -2)" in p.stdout, p.stderr
    lines = [ln.strip() for ln in p.stdout.splitlines()]
    fold = [ln for ln in lines if ln.startswith("fold (left)")]
    assert len(fold) == 1 and fold[0].endswith("(at the lift-off)")
    lifts = [ln for ln in lines if ln.startswith("lift_off")]
    assert [ln.endswith("(on the snap's search)") for ln in lifts] == [False, True]


def test_a_fold_at_an_unroll_says_where_it_is_and_that_no_mode_obeys_friction(tmp_path):
    """examples/free_indenter_unroll_fold.toml (test_full_arch): the far end's rolled
    contact comes back to its tip, a fold past which no friction mode set obeys
    the law. The CLI's fold line says both, and the snap's line that its route is
    the fallback's."""
    p = cli("run", "examples/free_indenter_unroll_fold.toml", "--out", str(tmp_path / "out"),
            "--no-figures")
    assert p.returncode == 0, p.stderr
    lines = [ln.strip() for ln in p.stdout.splitlines()]
    fold = [ln for ln in lines if ln.startswith("fold (left)")]
    assert len(fold) == 1 and fold[0].endswith(
        "(at the contact's unroll) (no friction mode set obeys the law past it)")
    snaps = [ln for ln in lines if ln.startswith("snap at dy")]
    assert len(snaps) == 1 and "no mode pair obeys friction on the way" in snaps[0]


def test_a_reader_that_goes_away_loses_no_output_and_prints_no_traceback(tmp_path):
    """`elastica-bvp run ... | head -1`: the reader closes the pipe before the run
    prints. The outputs are written before anything is printed, so they are all
    on disk; the broken pipe ends the command quietly (exit 1, no traceback)."""
    out = tmp_path / "o"
    proc = subprocess.Popen([sys.executable, "-m", "elastica_bvp.cli", "run",
                             str(ROOT / "examples" / "fig4a_mu04_pinned_snap.toml"), "--out", str(out),
                             "--no-figures", "--quiet"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    proc.stdout.close()              # the reader goes away before the first line
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 1
    assert "Traceback" not in err and "BrokenPipe" not in err, err
    assert {"points.csv", "events.json", "summary.json", "unstable.csv"} <= \
        {p.name for p in out.iterdir()}
