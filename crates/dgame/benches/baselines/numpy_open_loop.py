"""The open-loop Nash recursion of dgame's `Solver::solve` in NumPy, for the `feedback` bench's
same-run comparison: the regulation game of a dgame game file (no drift, no references), solved one
independent sub-game at a time over the blocks the bench passes (the split dgame uses), single-
threaded BLAS. Per block, from P_i[N] = S_i, at every stage k = N-1..0:

    sum_j (delta_ij R_ii + B_i^T P_i[k+1] B_j) H_j = B_i^T P_i[k+1] A   (one stacked solve),
    P_i[k] = Q_i + A^T P_i[k+1] (A - sum_j B_j H_j).

Prints `numpy_first_gain <max |H[0]|>` (the bench checks it against dgame's) and
`numpy_median_s <seconds>` (median of 7 batches of 20 solves).

usage: python3 numpy_open_loop.py GAME.json BLOCKS
BLOCKS (JSON text): [{"states": [...], "inputs": [[player 1's local inputs], ...]}, ...]
"""
import json
import os
import sys
import time

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import numpy as np  # noqa: E402


def sub_games(game, blocks):
    a = np.array(game["A"], dtype=float)
    bs = [np.array(b, dtype=float) for b in game["B"]]
    qs = [np.array(q, dtype=float) for q in game["Q"]]
    ss = [np.array(s, dtype=float) for s in game["S"]]
    rs = [np.array(game["R"][i][i], dtype=float) for i in range(len(bs))]
    out = []
    for blk in blocks:
        st = blk["states"]
        ix = np.ix_(st, st)
        b = [bs[i][np.ix_(st, blk["inputs"][i])] for i in range(len(bs))]
        r = [rs[i][np.ix_(blk["inputs"][i], blk["inputs"][i])] for i in range(len(bs))]
        out.append((a[ix], b, [q[ix] for q in qs], [s[ix] for s in ss], r))
    return out


def solve(parts, horizon):
    """The recursion on every sub-game; returns each block's first-stage stacked gain."""
    first = []
    for a, b, q, s, r in parts:
        players = len(b)
        dims = [bi.shape[1] for bi in b]
        offs = np.concatenate([[0], np.cumsum(dims)])
        bfull = np.hstack(b)
        mt = int(offs[-1])
        p = [si.copy() for si in s]
        h = None
        for _ in range(horizon):
            m = np.empty((mt, mt))
            rhs = np.empty((mt, a.shape[0]))
            for i in range(players):
                btp = b[i].T @ p[i]
                rows = slice(offs[i], offs[i + 1])
                m[rows, :] = btp @ bfull
                m[rows, rows] += r[i]
                rhs[rows, :] = btp @ a
            h = np.linalg.solve(m, rhs)
            phi = a - bfull @ h
            p = [q[i] + a.T @ (p[i] @ phi) for i in range(players)]
        first.append(h)
    return first


def main() -> None:
    with open(sys.argv[1], encoding="utf-8") as f:
        game = json.load(f)
    blocks = json.loads(sys.argv[2])
    parts = sub_games(game, blocks)
    horizon = int(game["horizon"])
    h0 = solve(parts, horizon)
    print("numpy_first_gain", repr(float(max(np.abs(h).max() for h in h0))))
    times = []
    for _ in range(7):
        t = time.perf_counter()
        for _ in range(20):
            solve(parts, horizon)
        times.append((time.perf_counter() - t) / 20)
    print("numpy_median_s", repr(float(np.median(times))))


if __name__ == "__main__":
    main()
