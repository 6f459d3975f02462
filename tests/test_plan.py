"""plan(scene) and `elastica-bvp plan`: what a run would simulate, said before it
solves anything. That the plan names the model and effects each example's run
reports is checked on every example (test_cli_scene.py, test_examples_run_coarse)."""
import json
import pathlib
import subprocess
import sys

import pytest

from elastica_bvp import run
from elastica_bvp.plan import plan

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("phi,mu,phase,first_mode", [
    (110.0, 0.2, "unfolding", "slip_out"),    # mu < C_xy/C_xx = 0.36 at 110 deg
    (110.0, 0.4, "pinning", "stuck"),
    (170.0, 0.2, "folding", "slip_in"),       # past Phi_c = 141.5 deg
])
def test_the_plans_linear_preview_is_what_the_exact_run_does_first(phi, mu, phase, first_mode):
    """The preview is the linear theory's phase; the exact elastica, pushed a little
    (dy = 0.005), must start the same way: the ends slipping out, sticking, or
    slipping in."""
    scene = {"arch": {"phi_deg": phi}, "ends": {"mu": mu}, "load": {"path": [0.0, 0.005]}}
    p = plan(scene)
    assert p["linear_phase"] == phase
    r = run(scene)
    assert r.status == 0, r.message
    assert r.points["state"][-1] == first_mode


@pytest.mark.parametrize("scene,model", [
    ({"arch": {"phi_deg": 110}, "ends": {"mu": 0.4}, "load": {"offset": 0.077}},
     "full_arch (off-centre load)"),
    ({"arch": {"phi_deg": 110}, "ends": {"left": {"support": "pinned"},
                                         "right": {"support": "friction", "mu": 0.4}}},
     "full_arch (different ends)"),
    ({"arch": {"phi_deg": 110}, "ends": {"support": "pinned"}, "solver": {"model": "full"}},
     "full_arch (asked for)"),
])
def test_a_scene_the_linear_theory_does_not_cover_gets_no_preview(scene, model):
    """The linear phase is the symmetric friction arch's: off-centre, different ends
    or hinges have none, and run on the full arch."""
    p = plan(scene)
    assert p["model"] == model and p["linear_phase"] is None


def test_a_plan_solves_nothing(monkeypatch):
    """Neither the continuation's driver nor the chain's dynamics is started."""
    from elastica_bvp.chain.dynamics import ChainRun
    from elastica_bvp.protocol import Driver

    def refuse(*a, **k):
        raise AssertionError("plan solved something")
    monkeypatch.setattr(Driver, "run", refuse)
    monkeypatch.setattr(ChainRun, "run", refuse)
    p = plan({"arch": {"phi_deg": 150}, "ends": {"mu": 0.3}, "load": {"offset": 0.2},
              "solver": {"dead_end": "chain"}})
    assert p["solver"]["dead_end"] == "chain"
    assert any("solver.dead_end = 'chain'" in e for e in p["included"])
    c = plan({"arch": {"phi_deg": 80}, "ends": {"support": "pinned"},
              "solver": {"model": "chain"}})
    assert c["model"].startswith("chain (41 nodes")
    assert "self-avoidance: phi <= 90 deg, the halves cannot meet" in c["excluded"]


def cli(*args, cwd=ROOT):
    return subprocess.run([sys.executable, "-m", "elastica_bvp.cli", *args],
                          capture_output=True, text=True, cwd=cwd)


def test_the_plan_command_prints_and_writes_nothing(tmp_path):
    scene = ROOT / "examples" / "fig4a_mu04_pinned_snap.toml"
    p = cli("plan", str(scene), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert "would run on half_arch (symmetric scene" in p.stdout
    assert "linear theory (small indentation): pinning" in p.stdout
    assert "  includes:" in p.stdout and "  leaves out:" in p.stdout
    assert list(tmp_path.iterdir()) == []
    j = cli("plan", "--json", str(scene), cwd=tmp_path)
    assert j.returncode == 0 and json.loads(j.stdout) == json.loads(
        json.dumps(plan(str(scene))))


@pytest.mark.parametrize("text,key", [
    ("[arch]\nphi_deg = 200\n", "arch.phi_deg"),
    ("[arch]\nphi_deg = 110\n[ends]\nmu = 0.4\n[load]\nindenter = 'loose'\n", "load.indenter"),
    ("[arch]\nphi_deg = 110\n[solver]\nspeed = 2\n", "solver.speed"),
])
def test_the_plan_of_a_bad_scene_exits_2_naming_the_key(tmp_path, text, key):
    f = tmp_path / "bad.toml"
    f.write_text(text)
    p = cli("plan", str(f), cwd=tmp_path)
    assert p.returncode == 2 and p.stdout == ""
    assert len(p.stderr.strip().splitlines()) == 1 and key in p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["bad.toml"]


def test_a_sweeps_plan_counts_the_models_and_the_effects_only_some_points_have():
    """A grid across Phi = 90 deg and from a centred to an off-centre load: the
    centred points run on the half arch, the others on the full arch; only the
    arches deeper than a semicircle get the self-contact check (their halves can
    meet). Friction with each point's own mu is one effect, said with '...'."""
    from elastica_bvp.plan import plan_sweep
    p = plan_sweep({"kind": "run", "base": {"ends": {"mu": 0.4}},
                    "grid": {"arch.phi_deg": [80.0, 100.0, 120.0], "load.offset": [0.0, 0.1],
                             "ends.mu": [0.3, 0.5]}})
    assert p["points"] == 12 and p["axes"] == {"arch.phi_deg": 3, "load.offset": 2,
                                               "ends.mu": 2}
    assert p["models"] == {"half_arch (symmetric scene: centred load, identical ends)": 6,
                           "full_arch (off-centre load)": 6}
    shallow = ("self-contact check: the arc is shallower than a semicircle (phi <= 90 deg), "
               "its two halves cannot meet")
    assert p["excluded"][shallow] == 4
    assert p["included"]["contact checks (substrate, self), located to tol, where the arch "
                         "would touch the substrate or itself"] == 8
    assert p["included"]["Amontons-Coulomb friction at both ends (mu = ...): stick/slip "
                         "events"] == 6
    # the numbers the points share are kept
    assert any("f_y = 0" in e for e in p["included"])


def test_the_plan_command_takes_a_sweep_file(tmp_path):
    sweep = ROOT / "examples" / "sweeps" / "offcentre_snaps.toml"
    p = cli("plan", str(sweep), cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert p.stdout.startswith(f"{sweep}: 42 points (load.offset 7 x ends.mu 6), kind run")
    assert "36 x full_arch (off-centre load)" in p.stdout
    assert list(tmp_path.iterdir()) == []
    f = tmp_path / "bad.toml"
    f.write_text('kind = "run"\n[base]\narch.phi_deg = 110\n[grid]\n"ends.mu" = [0.4, -1]\n')
    bad = cli("plan", str(f), cwd=tmp_path)
    assert bad.returncode == 2 and bad.stdout == ""
    assert "grid point" in bad.stderr and "ends.mu" in bad.stderr
    assert len(bad.stderr.strip().splitlines()) == 1
