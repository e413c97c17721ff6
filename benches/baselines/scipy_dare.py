"""SciPy's solve_discrete_are on the DARE that `cargo bench --bench paper_lqr` writes (the paper's
centralized LQR, 26 states, 8 inputs): its median time over 7 batches of 50 solves, single-threaded
BLAS. Run by that bench in the same command; prints one line, `scipy_dare_median_s <seconds>`.

usage: python3 scipy_dare.py PROBLEM.json   (keys "A", "B", "Q", "R": arrays of rows)
"""
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402
from scipy.linalg import solve_discrete_are  # noqa: E402


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        p = json.load(f)
    a, b, q, r = (np.array(p[k], dtype=float) for k in ("A", "B", "Q", "R"))
    x = solve_discrete_are(a, b, q, r)
    # The same solution as rollnash's (checked by the bench against its own P).
    print("scipy_dare_p00", repr(float(x[0, 0])))
    times = []
    for _ in range(7):
        t = time.perf_counter()
        for _ in range(50):
            solve_discrete_are(a, b, q, r)
        times.append((time.perf_counter() - t) / 50)
    print("scipy_dare_median_s", repr(float(np.median(times))))


if __name__ == "__main__":
    main()
