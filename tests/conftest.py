import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
# derivations/ is a folder of scripts, not an installed package
sys.path.insert(0, str(ROOT / "derivations"))
