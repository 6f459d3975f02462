"""Bad input, key by key: every key of the scene schema, given a value of the wrong
type (or NaN, inf, an impossible value), is refused with a ValueError whose one-line
message names that key; every section refuses an unknown key. The CLI turns the
same errors into exit status 2 with one line and nothing on disk."""
import math
import subprocess
import sys

import pytest

from elastica_bvp import load_scene
from elastica_bvp.scene import SCHEMA, SECTIONS

BASE = {"arch": {"phi_deg": 110.0}, "ends": {"support": "friction", "mu": 0.4},
        "load": {"path": [0.0, 0.3]}, "contact": {}, "solver": {}, "chain": {}}

# wrong values for each kind of key: a value of another type, and for numbers the
# non-finite ones
WRONG = {
    float: ["0.4", True, [0.4], {"a": 1}, math.nan, math.inf, -math.inf],
    str: [1, 1.5, True, ["friction"], {"a": 1}, "no-such-option"],
    bool: ["yes", 1, 0.0, [True]],
    list: ["0, 0.3", 0.3, {"a": 1}, [0.0], [0.0, "x"], [0.0, math.nan], [0.0, math.inf]],
    int: ["41", 41.0, True, [41], -3, math.nan],
}
FREE_TEXT = ("name", "description")   # any string is fine there


def with_key(key, value):
    sc = {k: dict(v) for k, v in BASE.items()}
    if "." not in key:
        sc[key] = value
        return sc
    sect, name = key.split(".", 1)
    if key == "ends.k":                 # k applies with spring ends only
        sc["ends"] = {"support": "spring"}
    if sect == "chain":                 # chain options apply to the chain model only
        sc["solver"]["model"] = "chain"
    sc[sect][name] = value
    return sc


CASES = [(key, v) for key, (typ, *_rest) in SCHEMA.items() if typ in WRONG
         for v in WRONG[typ] if not (key in FREE_TEXT and isinstance(v, str))]


def test_base_scene_is_valid():
    load_scene(BASE)


@pytest.mark.parametrize("key,value", CASES, ids=[f"{k}={v!r}" for k, v in CASES])
def test_every_key_refuses_a_wrong_value(key, value):
    with pytest.raises(ValueError) as exc:
        load_scene(with_key(key, value))
    msg = str(exc.value)
    assert "\n" not in msg
    # the key itself, or its element for lists (load.path[1])
    assert key in msg or key.split(".")[0] in msg and key.split(".")[-1] in msg, msg


@pytest.mark.parametrize("side", ["left", "right"])
@pytest.mark.parametrize("key,value", [("support", 3), ("support", "glue"), ("mu", "x"),
                                       ("mu", math.nan), ("mu", -1.0), ("k", math.inf)])
def test_per_end_keys_refuse_wrong_values(side, key, value):
    sc = with_key("arch.phi_deg", 110.0)
    sc["ends"] = {"support": "pinned",
                  side: {"support": "spring"} if key == "k" else {"support": "friction", "mu": 0.4}}
    sc["ends"][side][key] = value
    with pytest.raises(ValueError, match=rf"ends\.{side}\.{key}"):
        load_scene(sc)


@pytest.mark.parametrize("sect", sorted(SECTIONS) + ["ends.left"])
def test_every_section_refuses_an_unknown_key(sect):
    sc = with_key("arch.phi_deg", 110.0)
    if sect == "ends.left":
        sc["ends"]["left"] = {"support": "pinned", "colour": "red"}
    else:
        sc[sect]["colour"] = "red"
    with pytest.raises(ValueError, match=rf"unknown key '{sect}\.colour'"):
        load_scene(sc)


@pytest.mark.parametrize("sect", sorted(SECTIONS))
def test_a_section_that_is_not_a_table(sect):
    sc = with_key("arch.phi_deg", 110.0)
    sc[sect] = 3
    with pytest.raises(ValueError, match=rf"\[{sect}\] must be a table"):
        load_scene(sc)


@pytest.mark.parametrize("path,key", [
    ([0.0, 0.3, 0.3], "load.path[2]"),        # repeats: no direction
    ([0.0, -0.1], "load.path[1]"),           # unilateral contact
    ([0.0, 2.0], "load.path[1]"),            # the indenter would reach the substrate
    ([0.2, 0.3], "load.path[0]"),            # does not start from the stress-free arch
])
def test_impossible_paths(path, key):
    sc = with_key("load.path", path)
    with pytest.raises(ValueError, match=key.replace("[", r"\[").replace("]", r"\]")):
        load_scene(sc)


def test_a_scene_that_is_not_a_dict():
    with pytest.raises(ValueError, match="a scene is a TOML file or a dict"):
        load_scene(3)


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "elastica_bvp.cli", *args],
                          capture_output=True, text=True, cwd=cwd)


def test_cli_out_under_a_file_is_refused_before_the_run(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[arch]\nphi_deg = 110\n[ends]\nsupport = 'pinned'\n")
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    p = cli("run", str(scene), "--out", str(blocker / "out"), cwd=tmp_path)
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "--out" in p.stderr and "Traceback" not in p.stderr
    assert sorted(x.name for x in tmp_path.iterdir()) == ["file", "s.toml"]


def test_cli_out_that_is_a_foreign_folder_is_kept(tmp_path):
    scene = tmp_path / "s.toml"
    scene.write_text("[arch]\nphi_deg = 110\n[ends]\nsupport = 'pinned'\n")
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "thesis.tex").write_text("precious")
    p = cli("run", str(scene), "--out", str(mine), cwd=tmp_path)
    assert p.returncode == 2 and "--out" in p.stderr
    assert (mine / "thesis.tex").read_text() == "precious"
    assert [x.name for x in mine.iterdir()] == ["thesis.tex"]


@pytest.mark.parametrize("args,opt", [
    (["snap", "--phi-deg", "nan", "--mu", "0.4"], "--phi-deg"),
    (["snap", "--phi-deg", "110", "--mu", "-1"], "--mu"),
    (["snap", "--phi-deg", "110", "--mu", "0.4", "--tol", "1"], "--tol"),
    (["sweep", "missing.toml", "--out", "o"], "sweep file"),
    (["figure", "missing.toml", "--out", "o"], "missing.toml"),
    (["run"], "scene"),
])
def test_cli_subcommands_bad_input(tmp_path, args, opt):
    p = cli(*args, cwd=tmp_path)
    assert p.returncode == 2, p.stdout + p.stderr
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1 and opt in lines[0] and "Traceback" not in p.stderr, p.stderr
    assert list(tmp_path.iterdir()) == []


def _scene(**sections):
    sc = with_key("arch.phi_deg", 110.0)
    for sect, val in sections.items():
        # the ends replaced whole (the base's own would apply to both), the rest merged
        sc[sect] = val if sect == "ends" else {**sc.get(sect, {}), **val}
    return sc


@pytest.mark.parametrize("sections,needle", [
    ({"ends": {"support": "pinned", "left": 3}}, r"\[ends.left\] must be a table"),
    ({"ends": {"support": "pinned", "left": {"support": "pinned", "mu": 0.3}}},
     r"ends.left.mu applies to support = 'friction' only, not 'pinned'"),
    ({"ends": {"support": "pinned", "right": {"support": "friction", "mu": 0.3, "k": 2.0}}},
     r"ends.right.k applies to support = 'spring' only, not 'friction'"),
    ({"solver": {"model": "chain"}, "chain": {"nodes": 2003}}, r"chain.nodes must be <= 2001"),
    ({"solver": {"model": "chain"}, "chain": {"nodes": 40}}, r"chain.nodes must be odd"),
    ({"solver": {"model": "chain"}, "chain": {"rate": 0.0}}, r"chain.rate must be > 0"),
    ({"solver": {"model": "chain"}, "chain": {"stretch": -1.0}}, r"chain.stretch must be > 0"),
    ({"solver": {"model": "chain"}, "chain": {"damping": -0.1}}, r"chain.damping must be >= 0"),
    ({"arch": {}}, r"arch.phi_deg is required"),
    ({"load": {"offset": 2.0}}, r"load.offset = 2.0 puts the indenter off the arch"),
    ({"load": {"protocol": "arclength", "path": [0.0, 0.1, 0.2]}},
     r"load.path must be \[0, end\] with load.protocol = 'arclength'"),
    ({"load": {"offset": 0.1}, "solver": {"model": "half"}},
     r"solver.model = 'half' needs a symmetric scene"),
])
def test_scenes_that_are_well_typed_but_impossible(sections, needle):
    """Each key has the right type, but the scene cannot be run as asked: refused
    with one line that names the key (or the table) and says why."""
    sc = _scene(**sections)
    if sections.get("arch") == {}:
        sc["arch"] = {}                 # no phi_deg at all
    with pytest.raises(ValueError, match=needle) as exc:
        load_scene(sc)
    assert "\n" not in str(exc.value)


def test_a_write_that_fails_part_way_leaves_the_old_output_untouched(tmp_path, monkeypatch):
    """Outputs go to a temporary sibling folder that replaces --out only once all of
    them are written: a failure in the middle (here the force figure) leaves the
    previous run's folder as it was, and no temporary folder behind."""
    from elastica_bvp import plots, run
    from elastica_bvp.result import write_outputs
    r = run({"arch": {"phi_deg": 110.0}, "ends": {"support": "pinned"},
             "load": {"path": [0.0, 0.05]}})
    out = tmp_path / "out"
    write_outputs(r, out, figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(result):
        raise RuntimeError("the figure failed")
    monkeypatch.setattr(plots, "force_figure", broken)
    with pytest.raises(RuntimeError, match="the figure failed"):
        write_outputs(r, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
    # and a write that completes replaces the folder whole
    monkeypatch.undo()
    write_outputs(r, out)
    assert {"force.png", "shapes.png"} <= {p.name for p in out.iterdir()}
    assert [p.name for p in tmp_path.iterdir()] == ["out"]
