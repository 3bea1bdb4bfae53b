#!/usr/bin/env python3
"""The calibration C of `npm run bench` (issue 18): CHOLMOD factors and solves one system.

    python3 scripts/bench-cholmod.py MATRIX.mtx RHS.mtx [--runs N]

MATRIX.mtx: a symmetric positive definite matrix (Matrix Market, symmetric or general); RHS.mtx its
right-hand-side columns (#n x k). Both come from `cargo run --release --features bench --example
export_system -- DIR`. scikit-sparse (0.4.16) runs CHOLMOD's supernodal Cholesky with its default
ordering on one thread: OpenBLAS and OpenMP are limited to one before numpy loads. Each run factors
(analysis and numeric factorization, as faer's LLT in section 1) and then solves every column; the
medians of N runs (default 5) go to stdout as one JSON line:
{unknowns, nnz, factor_ms, solve_ms, total_ms, relative_residual, runs, ...}.
scripts/bench-cholmod.mjs sets up the environment (a venv with scikit-sparse) and calls this.
"""

import os

# Before numpy and CHOLMOD load their thread pools.
for _name in ("OMP_THREAD_LIMIT", "OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_name] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402
from importlib.metadata import version  # noqa: E402

import numpy as np  # noqa: E402
import scipy.io  # noqa: E402
import scipy.sparse  # noqa: E402
from sksparse.cholmod import cholesky  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description="CHOLMOD (scikit-sparse) on one SPD system, one thread")
    parser.add_argument("matrix")
    parser.add_argument("rhs")
    parser.add_argument("--runs", type=int, default=5)
    args = parser.parse_args()
    if args.runs < 1:
        parser.error("--runs needs a positive whole number")

    a = scipy.sparse.csc_matrix(scipy.io.mmread(args.matrix))
    a.sum_duplicates()
    a.sort_indices()
    rhs = scipy.io.mmread(args.rhs)
    b = np.ascontiguousarray(rhs.toarray() if scipy.sparse.issparse(rhs) else rhs, dtype=np.float64)
    if a.shape[0] != a.shape[1] or b.shape[0] != a.shape[0]:
        raise SystemExit(f"bench-cholmod: matrix {a.shape} and rhs {b.shape} do not fit")

    factors, solves = [], []
    x = None
    for _ in range(args.runs):
        t0 = time.perf_counter()
        factor = cholesky(a, mode="supernodal")
        t1 = time.perf_counter()
        x = factor(b)
        t2 = time.perf_counter()
        factors.append((t1 - t0) * 1e3)
        solves.append((t2 - t1) * 1e3)

    x = x.toarray() if scipy.sparse.issparse(x) else np.asarray(x)
    residual = np.linalg.norm(b - a @ x, axis=0)
    norm = np.linalg.norm(b, axis=0)
    relative = float(max(r / n if n > 0 else 0.0 for r, n in zip(residual, norm)))
    factor_ms, solve_ms = statistics.median(factors), statistics.median(solves)
    print(json.dumps({
        "unknowns": a.shape[0],
        "nnz": int(a.nnz),
        "columns": b.shape[1],
        "factor_ms": factor_ms,
        "solve_ms": solve_ms,
        "total_ms": factor_ms + solve_ms,
        "relative_residual": relative,
        "runs": args.runs,
        "factor_nnz": int(factor.L().nnz),
        "scikit_sparse": version("scikit-sparse"),
    }))


if __name__ == "__main__":
    main()
