import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
# derivations/ is a folder of scripts, not an installed package
sys.path.insert(0, str(ROOT / "derivations"))

# Hypothesis draws the same examples on every run by default (derandomize), so
# that the suite, and CI with it, cannot pass on one run and fail on the next
# for a new draw. To explore fresh draws, run
#     HYPOTHESIS_PROFILE=explore python -m pytest tests/test_hard_cases.py
# and pin what it finds with @example.
import os

from hypothesis import settings

settings.register_profile("repeatable", derandomize=True)
settings.register_profile("explore", derandomize=False)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "repeatable"))
