"""What every benchmark records with its numbers: the machine it ran on, and its row
of benchmarks/RESULTS.md (a log, appended to; the machine is the last column)."""
import os
import pathlib
import platform

RESULTS = pathlib.Path(__file__).resolve().parent / "RESULTS.md"
MACHINE = f"{platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}"


def append_row(*cells: str) -> str:
    """Append ``| cell | ... | machine |`` to RESULTS.md; returns the row."""
    row = "| " + " | ".join([*cells, MACHINE]) + " |"
    with open(RESULTS, "a") as fh:
        fh.write(row + "\n")
    return row
