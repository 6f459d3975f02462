"""Scenes: a TOML description of an arch, its ends, its load and the solver.

Everything is validated before any solve; every error is a ``ValueError``
whose one-line message names the key. Units: L = B = 1, angles in degrees.

Example
-------
>>> from elastica_bvp import load_scene
>>> s = load_scene({"arch": {"phi_deg": 110}, "ends": {"support": "friction", "mu": 0.4},
...                 "load": {"path": [0.0, 0.6]}})
>>> s.support, s.mu, s.method, s.tol, s.symmetric
('friction', 0.4, 'auto', 1e-08, True)
>>> load_scene({"arch": {"phi_deg": 200}})
Traceback (most recent call last):
...
ValueError: arch.phi_deg must be in (0, 180) degrees, got 200
"""
from __future__ import annotations

import math
import pathlib
import tomllib
from dataclasses import asdict, dataclass, field

from .elastica.supports import SUPPORTS

CONTROLS = ("displacement", "force")
METHODS = ("auto", "shooting", "collocation")
TOL_RANGE = (1e-12, 1e-3)   # below: beyond double precision; above: not worth a continuation

# key -> (type, default, description); None default = required where it applies
SCHEMA = {
    "name": (str, "", "free text naming the scene"),
    "description": (str, "", "free text"),
    "arch.phi_deg": (float, None, "half-opening angle Phi of the stress-free arc, degrees, in (0, 180)"),
    "ends.support": (str, "friction", "friction | pinned | spring | frictionless | clamped"),
    "ends.mu": (float, None, "static friction coefficient (support = friction), >= 0"),
    "ends.k": (float, None, "horizontal spring stiffness k L^3/B (support = spring), >= 0"),
    "ends.left.*": (dict, None, "[ends.left]: support, mu, k of the left end (override [ends])"),
    "ends.right.*": (dict, None, "[ends.right]: the same for the right end"),
    "load.control": (str, "displacement", "displacement (waypoints of dy/L) | force (of P L^2/B)"),
    "load.path": (list, [0.0, 0.3], "control waypoints, starting at 0"),
    "load.offset": (float, 0.0, "e/R: arc distance of the indenter from the centre over R = L/Phi, "
                    "toward the right end when positive"),
    "load.protocol": (str, "quasistatic", "quasistatic (jump at folds: snaps) | arclength "
                      "(follow the equilibrium curve through its folds; two waypoints)"),
    "load.indenter": (str, "held", "held (its horizontal position is fixed, reaction Q) | "
                      "free (frictionless point contact, Q = 0)"),
    "contact.substrate": (bool, True, "stop where the arch touches the substrate away from "
                          "its ends (false: no substrate below, e.g. classic arch benchmarks)"),
    "contact.self": (bool, True, "stop where the arch touches itself (checked for phi > 90 deg)"),
    "solver.method": (str, "auto", "collocation | shooting | auto"),
    "solver.tol": (float, 1e-8, f"one tolerance for discretisation and corrector, in [{TOL_RANGE[0]:g}, {TOL_RANGE[1]:g}]"),
    "solver.model": (str, "auto", "auto (half arch while the scene is symmetric) | half | full "
                     "| chain (the paper's discrete chain with damped dynamics, [chain])"),
    "solver.shots": (str, "closed", "closed (Jacobi elliptic functions: cost independent of tol; "
                     "DOP853 takes over on the pendulum's separatrix) | integrate (DOP853 for "
                     "every shot)"),
    "solver.follow": (str, "bifurcating", "at a branch point: bifurcating (switch onto the new "
                      "branch) | symmetric (stay, e.g. to reproduce the paper)"),
    "solver.dead_end": (str, "stop", "where quasi-statics has no answer (a snap with no landing "
                        "or no route, no regular path, a contact cycle: status -2, -4, -5; "
                        "a snap's search that meets a contact on a path that breaks friction: "
                        "status 2 with path_obeys_friction false): "
                        "stop | chain (hand the last equilibrium to the discrete chain, "
                        "[chain], and follow the rest of the path with its damped dynamics)"),
    "solver.hand_back": (bool, True, "with solver.dead_end = 'chain': once the chain has landed "
                         "from its jump, the exact elastica takes the path back (false: the "
                         "chain to the end)"),
    "solver.max_force": (float, None, "stop once P L^2/B reaches this (status 4, event "
                         "max_force), > 0; displacement control only. Bounds a push toward "
                         "an asymptote, where P grows steeply as the indented point "
                         "nears the substrate and each step costs more"),
    "chain.nodes": (int, 41, "number of nodes N, odd (a node at the centre), >= 5"),
    "chain.stretch": (float, 1e4, "stretching stiffness EA L^2/B of the inter-node springs, > 0"),
    "chain.dt": (float, 0.0, "time step in L^2 sqrt(rho/B); 0: half the explicit stability limit"),
    "chain.damping": (float, 2.0, "viscous damping gamma (force -gamma rho v per length), >= 0"),
    "chain.rate": (float, 0.02, "loading speed d(dy)/dt between waypoints, > 0"),
    "chain.settle": (float, 1e-5, "out-of-balance force (relative) the chain settles to at each "
                     "waypoint, > 0"),
    "chain.samples": (int, 60, "rows recorded per leg of the path, >= 1"),
}
SECTIONS = {"arch", "ends", "load", "contact", "solver", "chain"}
END_KEYS = ("support", "mu", "k")
INDENTERS = ("held", "free")
PROTOCOLS = ("quasistatic", "arclength")
SHOTS = ("closed", "integrate")
MODELS = ("auto", "half", "full", "chain")
FOLLOWS = ("bifurcating", "symmetric")
DEAD_ENDS = ("stop", "chain")


@dataclass(frozen=True)
class Scene:
    phi_deg: float
    left: dict = field(default_factory=lambda: {"support": "friction", "mu": None, "k": None})
    right: dict = field(default_factory=lambda: {"support": "friction", "mu": None, "k": None})
    control: str = "displacement"
    path: tuple = (0.0, 0.3)
    offset: float = 0.0
    indenter: str = "held"
    protocol: str = "quasistatic"
    substrate: bool = True
    self_contact: bool = True
    method: str = "auto"
    tol: float = 1e-8
    model: str = "auto"
    follow: str = "bifurcating"
    dead_end: str = "stop"
    hand_back: bool = True
    max_force: float | None = None
    shots: str = "closed"
    chain: dict = field(default_factory=dict)
    name: str = ""
    description: str = ""
    source: str = field(default="<dict>", compare=False)

    @property
    def phi(self) -> float:
        return math.radians(self.phi_deg)

    @property
    def height(self) -> float:
        """Height of the indented point above the substrate."""
        s_e = self.s_e
        return (math.cos(self.phi * s_e) - math.cos(self.phi)) / self.phi

    @property
    def s_e(self) -> float:
        """Arc coordinate of the indenter, e/L = offset / Phi (s in [-1, 1])."""
        return self.offset / self.phi

    @property
    def symmetric(self) -> bool:
        """Centred load and identical ends: the half arch can represent it."""
        return self.offset == 0.0 and self.left == self.right

    # the common end's properties (the right end's when the ends differ)
    @property
    def support(self) -> str:
        return self.right["support"]

    @property
    def mu(self):
        return self.right["mu"]

    @property
    def k(self):
        return self.right["k"]

    def as_dict(self) -> dict:
        d = asdict(self)
        d["path"] = list(self.path)
        return d


def _number(key, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise ValueError(f"{key} must be a number, got {type(v).__name__} {v!r}")
    v = float(v)
    if not math.isfinite(v):
        raise ValueError(f"{key} must be finite, got {v!r}")
    return v


def _choice(key, v, options):
    if not isinstance(v, str):
        raise ValueError(f"{key} must be a string, one of {' | '.join(options)}; got {v!r}")
    if v not in options:
        raise ValueError(f"{key} must be one of {' | '.join(options)}, got {v!r}")
    return v


def _flatten(raw: dict) -> dict:
    flat = {}
    for top, val in raw.items():
        if top in SECTIONS:
            if not isinstance(val, dict):
                raise ValueError(f"[{top}] must be a table, got {type(val).__name__}")
            for k, v in val.items():
                if top == "ends" and k in ("left", "right"):
                    if not isinstance(v, dict):
                        raise ValueError(f"[ends.{k}] must be a table, got {type(v).__name__}")
                    for kk, vv in v.items():
                        if kk not in END_KEYS:
                            raise ValueError(f"unknown key 'ends.{k}.{kk}' (known: "
                                             + ", ".join(f"ends.{k}.{e}" for e in END_KEYS) + ")")
                        flat[f"ends.{k}.{kk}"] = vv
                else:
                    flat[f"{top}.{k}"] = v
        else:
            flat[top] = val
    for key in flat:
        if key not in SCHEMA and not key.startswith(("ends.left.", "ends.right.")):
            sect = key.split(".")[0]
            known = sorted(k for k in SCHEMA if k.startswith(sect + ".")) or sorted(SCHEMA)
            raise ValueError(f"unknown key {key!r} (known: {', '.join(known)})")
    return flat


def _end(f: dict, side: str) -> dict:
    """Validate one end: [ends.<side>] keys override the shared [ends] ones."""
    pre = f"ends.{side}."
    own = {k: f[pre + k] for k in END_KEYS if pre + k in f}

    def name(k):
        return pre + k if k in own else f"ends.{k}"

    support = _choice(name("support"), own.get("support", f.get("ends.support", "friction")),
                      SUPPORTS)
    out = {"support": support, "mu": None, "k": None}
    for key, needed in (("mu", "friction"), ("k", "spring")):
        if key in own and support != needed:
            raise ValueError(f"{pre + key} applies to support = {needed!r} only, "
                             f"not {support!r}")
        val = own.get(key, f.get(f"ends.{key}") if support == needed else None)
        if val is None:
            if support == needed:
                raise ValueError(f"{name(key)} is required with support = {needed!r}")
            continue
        v = _number(name(key), val)
        if v < 0:
            raise ValueError(f"{name(key)} must be >= 0, got {v!r}")
        out[key] = v
    return out


def _chain(f: dict, out: dict) -> dict:
    """The [chain] options, with defaults; only for solver.model = 'chain' or
    solver.dead_end = 'chain'."""
    keys = [k for k in SCHEMA if k.startswith("chain.")]
    given = [k for k in keys if k in f]
    whole = out["model"] == "chain"
    if not whole and out["dead_end"] != "chain":
        if given:
            raise ValueError(f"{given[0]} applies to solver.model = 'chain' or "
                             "solver.dead_end = 'chain' only")
        return {}
    uses = "solver.model = 'chain'" if whole else "solver.dead_end = 'chain'"
    checks = [("load.control", "displacement", "the chain's indenter imposes the "
               "displacement, as in the paper"),
              ("load.protocol", "quasistatic", "the chain's dynamics snap by themselves")]
    if whole:
        checks.append(("solver.method", "auto", "the chain has its own time stepping"))
    for key, val, why in checks:
        if out[key.split(".")[1]] != val:
            raise ValueError(f"{key} must be {val!r} with {uses}: {why}")
    opts = {}
    for key in keys:
        typ, default, _ = SCHEMA[key]
        v = f.get(key, default)
        if typ is int:
            if isinstance(v, bool) or not isinstance(v, int):
                raise ValueError(f"{key} must be an integer, got {v!r}")
        else:
            v = _number(key, v)
        opts[key.split(".")[1]] = v
    if opts["nodes"] < 5 or opts["nodes"] % 2 == 0:
        raise ValueError(f"chain.nodes must be odd and >= 5 (a node at the centre), "
                         f"got {opts['nodes']}")
    if opts["nodes"] > 2001:
        raise ValueError(f"chain.nodes must be <= 2001, got {opts['nodes']}")
    for key in ("stretch", "rate", "settle"):
        if not opts[key] > 0:
            raise ValueError(f"chain.{key} must be > 0, got {opts[key]!r}")
    for key in ("dt", "damping"):
        if opts[key] < 0:
            raise ValueError(f"chain.{key} must be >= 0, got {opts[key]!r}")
    if opts["samples"] < 1:
        raise ValueError(f"chain.samples must be >= 1, got {opts['samples']}")
    from .chain.model import Chain
    limit = Chain(math.radians(out["phi_deg"]), opts["nodes"], opts["stretch"]).stable_dt(1.0)
    if opts["dt"] > limit:
        raise ValueError(f"chain.dt = {opts['dt']:g} is above the explicit stability limit "
                         f"{limit:.3g} for chain.nodes = {opts['nodes']} and chain.stretch = "
                         f"{opts['stretch']:g}")
    return opts


def load_scene(src) -> Scene:
    """Read and validate a scene from a TOML file path or a dict."""
    if isinstance(src, Scene):
        return src
    source = "<dict>"
    if isinstance(src, (str, pathlib.Path)):
        source = str(src)
        try:
            text = pathlib.Path(src).read_text()
        except OSError as exc:
            raise ValueError(f"cannot read scene file {source}: {exc.strerror or exc}") from None
        try:
            src = tomllib.loads(text)
        except tomllib.TOMLDecodeError as exc:
            raise ValueError(f"scene file {source} is not valid TOML: {exc}") from None
    if not isinstance(src, dict):
        raise ValueError(f"a scene is a TOML file or a dict, got {type(src).__name__}")
    f = _flatten(src)
    out = {"source": source}
    for key in ("name", "description"):
        if key in f:
            if not isinstance(f[key], str):
                raise ValueError(f"{key} must be a string, got {f[key]!r}")
            out[key] = f[key]

    if "arch.phi_deg" not in f:
        raise ValueError("arch.phi_deg is required: the half-opening angle in degrees, in (0, 180)")
    phi_deg = _number("arch.phi_deg", f["arch.phi_deg"])
    if not 0.0 < phi_deg < 180.0:
        raise ValueError(f"arch.phi_deg must be in (0, 180) degrees, got {f['arch.phi_deg']!r}")
    out["phi_deg"] = phi_deg

    out["left"], out["right"] = _end(f, "left"), _end(f, "right")
    for key, needed in (("mu", "friction"), ("k", "spring")):
        if f"ends.{key}" in f and all(out[e]["support"] != needed for e in ("left", "right")):
            raise ValueError(f"ends.{key} applies to support = {needed!r} only, "
                             f"not {out['right']['support']!r}")

    control = _choice("load.control", f.get("load.control", "displacement"), CONTROLS)
    out["control"] = control
    path = f.get("load.path", [0.0, 0.3])
    if not isinstance(path, list) or len(path) < 2:
        raise ValueError(f"load.path must be a list of at least two waypoints, got {path!r}")
    path = [_number(f"load.path[{i}]", v) for i, v in enumerate(path)]
    if path[0] != 0.0:
        raise ValueError(f"load.path[0] must be 0 (the stress-free arch), got {path[0]!r}")
    phi = math.radians(phi_deg)
    offset = _number("load.offset", f.get("load.offset", 0.0))
    if not abs(offset / phi) < 1.0:
        raise ValueError(f"load.offset = {offset!r} puts the indenter off the arch: "
                         f"|e/R| must be below Phi = {phi:.6g} rad")
    out["offset"] = offset
    out["indenter"] = _choice("load.indenter", f.get("load.indenter", "held"), INDENTERS)
    out["protocol"] = _choice("load.protocol", f.get("load.protocol", "quasistatic"), PROTOCOLS)
    if out["protocol"] == "arclength" and len(path) != 2:
        raise ValueError("load.path must be [0, end] with load.protocol = 'arclength': the "
                         "equilibrium curve is followed, through its folds, until the control "
                         "reaches end")
    h = (math.cos(offset) - math.cos(phi)) / phi     # phi * s_e = offset
    for i, v in enumerate(path):
        if v < 0:
            raise ValueError(f"load.path[{i}] must be >= 0 (contact is unilateral), got {v!r}")
        if control == "displacement" and v >= h and f.get("contact.substrate", True) is not False:
            raise ValueError(f"load.path[{i}] = {v!r} reaches the height of the indented point, "
                             f"{h:.6g}: the indenter would touch the substrate")
        if i and v == path[i - 1]:
            raise ValueError(f"load.path[{i}] repeats the previous waypoint {v!r}")
    out["path"] = tuple(path)

    for key, attr in (("contact.substrate", "substrate"), ("contact.self", "self_contact")):
        v = f.get(key, True)
        if not isinstance(v, bool):
            raise ValueError(f"{key} must be true or false, got {v!r}")
        out[attr] = v
    out["method"] = _choice("solver.method", f.get("solver.method", "auto"), METHODS)
    tol = _number("solver.tol", f.get("solver.tol", 1e-8))
    if not TOL_RANGE[0] <= tol <= TOL_RANGE[1]:
        raise ValueError(f"solver.tol must be in [{TOL_RANGE[0]:g}, {TOL_RANGE[1]:g}], got {tol!r}")
    out["tol"] = tol
    out["model"] = _choice("solver.model", f.get("solver.model", "auto"), MODELS)
    out["follow"] = _choice("solver.follow", f.get("solver.follow", "bifurcating"), FOLLOWS)
    out["shots"] = _choice("solver.shots", f.get("solver.shots", "closed"), SHOTS)
    out["dead_end"] = _choice("solver.dead_end", f.get("solver.dead_end", "stop"), DEAD_ENDS)
    if out["dead_end"] == "chain" and out["model"] == "chain":
        raise ValueError("solver.dead_end = 'chain' hands an exact run to the chain: with "
                         "solver.model = 'chain' the whole run is on the chain already")
    hb = f.get("solver.hand_back", True)
    if not isinstance(hb, bool):
        raise ValueError(f"solver.hand_back must be true or false, got {hb!r}")
    if "solver.hand_back" in f and out["dead_end"] != "chain":
        raise ValueError("solver.hand_back applies to solver.dead_end = 'chain' only")
    out["hand_back"] = hb
    if "solver.max_force" in f:
        cap = _number("solver.max_force", f["solver.max_force"])
        if not cap > 0:
            raise ValueError(f"solver.max_force must be > 0, got {cap!r}")
        if control != "displacement":
            raise ValueError("solver.max_force applies to load.control = 'displacement' only: "
                             "under force control the path's waypoints bound P")
        out["max_force"] = cap
    sym = offset == 0.0 and out["left"] == out["right"]
    if out["model"] == "half" and not sym:
        raise ValueError("solver.model = 'half' needs a symmetric scene (load.offset = 0 and "
                         "identical ends)")
    out["chain"] = _chain(f, out)
    return Scene(**out)
