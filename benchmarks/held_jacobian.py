"""What a held contact's Jacobian costs: the chain rule through its shots
(elastica/jets.py, the default) against central differences of its observables
(the sessions 19-20 way: 2 n + 1 evaluations of every piece, n unknowns).

Three scenes with a hold: Fig. 2b(ii) on its symmetric branch (170 deg, mu = 0.2,
the right tip held on the left tail from dy = 0.215 to 0.3),
examples/tip_lands_on_arm.toml (the right tip held on the left arm) and
examples/spring_tip_on_arm.toml (a spring end's lifted tip held on the left
arm, pushed and released). Each runs
both ways, best of three; the table gives the wall time, the solver's own time
and shot count, and how far the two runs' P lie apart (the same path: a
Jacobian changes Newton's iterates, not the points they converge to at tol).
Writes benchmarks/held_jacobian.md and a row to RESULTS.md.

    python benchmarks/held_jacobian.py
"""
import pathlib
import time
import tomllib

import numpy as np
from results_log import MACHINE, append_row

from elastica_bvp import run
from elastica_bvp.elastica.tip_on_tail import FullArchTipOnTail

HERE = pathlib.Path(__file__).resolve().parent
FD_STEP = 1e-6      # relative to each unknown's scale, as the central differences had it

FOLDING = {"arch": {"phi_deg": 170}, "ends": {"support": "friction", "mu": 0.2},
           "load": {"path": [0.0, 0.3]}, "solver": {"tol": 1e-8, "follow": "symmetric"}}
with open(HERE.parent / "examples" / "tip_lands_on_arm.toml", "rb") as f:
    ARM = tomllib.load(f)
with open(HERE.parent / "examples" / "spring_tip_on_arm.toml", "rb") as f:
    SPRING_ARM = tomllib.load(f)


def _central(self, u, rtol, method=None):
    """The held models' _evaluate by central differences of _values."""
    obs = self._values(u, rtol, method)
    if method == "verify":
        return obs, {k: np.full(len(u), np.nan) for k in obs}
    g = {k: np.zeros(len(u)) for k in obs}
    for i in range(len(u)):
        h = FD_STEP * self.scale[i]
        up, dn = np.array(u, dtype=float), np.array(u, dtype=float)
        up[i] += h
        dn[i] -= h
        a, b = self._values(up, rtol, method), self._values(dn, rtol, method)
        for k in obs:
            g[k][i] = (a[k] - b[k]) / (2 * h)
    return obs, g


def best(scene, n=3):
    times, r = [], None
    for _ in range(n):
        t0 = time.perf_counter()
        r = run(scene)
        times.append(time.perf_counter() - t0)
    return min(times), r


def measure(scene):
    out = {}
    chain_rule = FullArchTipOnTail._evaluate
    for label, evaluate in (("chain rule", chain_rule), ("central differences", _central)):
        FullArchTipOnTail._evaluate = evaluate      # the tip on an arm inherits it
        try:
            t, r = best(scene)
        finally:
            FullArchTipOnTail._evaluate = chain_rule
        held = sum(isinstance(p, FullArchTipOnTail) for p, _ in r._states)
        c = r.solver["shot_counts"]
        out[label] = (t, c["closed"] + c["integrate"], len(r.points), held,
                      np.array([row["P"] for row in r.points.rows]))
    return out


def main():
    lines = ["| scene | Jacobian | best of 3 [s] | shots | points (held) | max abs. P difference |",
             "| --- | --- | --- | --- | --- | --- |"]
    cells = []
    for name, scene in (("170deg mu=0.2, tip on tail", FOLDING),
                        ("162.3deg, tip on arm (example)", ARM),
                        ("164.4deg, spring tip on arm (example)", SPRING_ARM)):
        got = measure(scene)
        P0 = got["chain rule"][-1]
        for label, (t, shots, pts, held, P) in got.items():
            dP = float(np.max(np.abs(P - P0))) if len(P) == len(P0) else float("nan")
            lines.append(f"| {name} | {label} | {t:.2f} | {shots} | {pts} ({held}) | "
                         f"{dP:.1e} |")
            print(lines[-1], flush=True)
        ratio = got["central differences"][0] / got["chain rule"][0]
        cells.append(f"{name}: {got['chain rule'][0]:.2f} s vs {got['central differences'][0]:.2f}"
                     f" s (x{ratio:.1f})")
    text = "\n".join(lines) + f"\n\nMachine: {MACHINE}\n"
    (HERE / "held_jacobian.md").write_text(text)
    print(text)
    append_row("held contacts' Jacobian: chain rule vs central differences", "1 process",
               "; ".join(cells), "", "same P at tol")


if __name__ == "__main__":
    main()
