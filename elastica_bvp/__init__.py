"""elastica-bvp: exact elastica continuation of arches in frictional contact.

Dimensionless units throughout (Yoshida & Wada 2024): half length L = 1,
bending modulus B = 1; forces are P L^2/B, displacements Delta/L. The API
takes angles in radians (``linear``) or degrees (scene ``arch.phi_deg``).

>>> import elastica_bvp as eb
>>> round(float(eb.linear.MU_C), 4)
0.4244
"""
from . import linear
from .plan import plan
from .phases import predict_snap, small_indentation_phase
from .result import Result, write_outputs
from .runner import build_model, run
from .scene import Scene, load_scene
from .sweep import load_sweep, run_sweep

__all__ = ["linear", "load_scene", "run", "build_model", "Scene", "Result", "write_outputs",
           "predict_snap", "small_indentation_phase", "load_sweep", "run_sweep", "plan"]
__version__ = "0.1.0"
