"""CLI and scene files: outputs, JSON keys, bad input (exit 2, one line, nothing written)."""
import json
import pathlib
import subprocess
import sys

import pytest

from elastica_bvp import linear, load_scene

ROOT = pathlib.Path(__file__).resolve().parents[1]
EXAMPLES = sorted((ROOT / "examples").glob("*.toml"))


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
    # rerun into the same folder replaces it whole
    assert cli("run", str(scene), "--out", str(out), "--no-figures").returncode == 0
    assert not (out / "force.png").exists()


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
