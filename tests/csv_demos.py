"""Test helper: CSV demonstrations of a known stable linear system (imported by the DS CLI tests)."""

from pathlib import Path

import numpy as np

#: The demos follow ``x <- x + 0.05 A x`` (Euler, dt 0.05 s): a stable spiral into the origin.
A_TRUE = np.array([[-1.0, 1.5], [-1.5, -1.0]])


def write_csv_demos(folder: Path, n: int = 3) -> Path:
    """Write ``n`` 2-D demos (120 samples, columns t, x, y) into a new ``folder``; return it."""
    folder.mkdir()
    for i in range(n):
        x = np.array([3.0 * np.cos(i), 3.0 * np.sin(i + 0.3)])
        rows = []
        for k in range(120):
            rows.append((0.05 * k, *x))
            x = x + 0.05 * (A_TRUE @ x)
        np.savetxt(folder / f"demo_{i}.csv", np.array(rows), delimiter=",", header="t,x,y", comments="")
    return folder
