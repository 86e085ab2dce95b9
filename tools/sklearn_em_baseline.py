#!/usr/bin/python3
"""scikit-learn's GaussianMixture on the data and initial model of bench/em_benchmark.cc (issue 5 baseline).

  build/bench/em_benchmark --export_dir=/tmp/em
  /usr/bin/python3 tools/sklearn_em_baseline.py /tmp/em/em_1000000x4 [--repeats 7]

Prints the median time of one EM iteration (one E-step + one M-step, full covariances, reg_covar = 0,
exactly the body of GaussianMixture.fit's loop), timed on the private _e_step/_m_step pair, and the
per-iteration slope of the public fit() (max_iter 11 minus max_iter 1, over 10), and compares the mean
log-likelihood after 0..10 iterations with the one em_benchmark wrote (our EmStep, no regularization).
Needs Debian's python3-sklearn.
"""
import argparse
import json
import statistics
import sys
import time
import warnings

import numpy as np
from sklearn.mixture import GaussianMixture
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture._gaussian_mixture import _compute_precision_cholesky

# max_iter = 1 and 11 with tol = 0 never converge, by design
warnings.filterwarnings("ignore", category=ConvergenceWarning)


def load(stem):
    with open(stem + "_init.json") as f:
        init = json.load(f)
    with open(stem + "_ll.json") as f:
        ours = json.load(f)
    n, d = ours["n"], ours["d"]
    x = np.fromfile(stem + ".f64", dtype="<f8").reshape(n, d)
    return x, init, ours


def model(init, max_iter):
    k = len(init["priors"])
    covs = np.array(init["covariances"])
    return GaussianMixture(n_components=k, covariance_type="full", reg_covar=0.0, tol=0.0, max_iter=max_iter,
                           init_params="random", weights_init=np.array(init["priors"]),
                           means_init=np.array(init["means"]), precisions_init=np.linalg.inv(covs),
                           random_state=0)


def set_params(gm, init):
    covs = np.array(init["covariances"])
    gm.weights_ = np.array(init["priors"])
    gm.means_ = np.array(init["means"])
    gm.covariances_ = covs
    gm.precisions_cholesky_ = _compute_precision_cholesky(covs, "full")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("stem")
    ap.add_argument("--repeats", type=int, default=7)
    ap.add_argument("--json", help="also write the results to this JSON file (bench/run_all.sh reads it)")
    args = ap.parse_args()
    x, init, ours = load(args.stem)
    n, d = x.shape

    # one iteration = _e_step + _m_step from the exported model; mean log-likelihood after each
    gm = model(init, 1)
    set_params(gm, init)
    lls = [gm.score(x)]
    times = []
    for _ in range(max(10, args.repeats)):
        t0 = time.perf_counter()
        _, log_resp = gm._e_step(x)
        gm._m_step(x, log_resp)
        times.append(time.perf_counter() - t0)
        if len(lls) <= 10:
            lls.append(gm.score(x))
    step = statistics.median(times)

    # public fit(): per-iteration slope, so init and the final E-step cancel
    def fit_time(max_iter):
        m = model(init, max_iter)
        t0 = time.perf_counter()
        m.fit(x)
        return time.perf_counter() - t0
    slope = (fit_time(11) - fit_time(1)) / 10.0

    ll_ours = ours["mean_log_likelihood"]
    diff = max(abs(a - b) for a, b in zip(lls, ll_ours))
    print(f"sklearn GaussianMixture n={n} d={d} K={len(init['priors'])} full covariances")
    print(f"  one EM iteration (_e_step + _m_step): median {step * 1e3:.1f} ms over {len(times)}")
    print(f"  fit() per-iteration slope:           {slope * 1e3:.1f} ms")
    print(f"  mean log-likelihood after 10 iterations: sklearn {lls[10]:.12f}, ours {ll_ours[10]:.12f}")
    print(f"  largest difference over iterations 0..10: {diff:.3e}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"n": n, "d": d, "components": len(init["priors"]), "iteration_median_s": step,
                       "fit_slope_s": slope, "ll_sklearn_10": lls[10], "ll_ours_10": ll_ours[10],
                       "ll_max_difference": diff}, f, indent=1)
    return 0 if diff < 1e-8 else 1


if __name__ == "__main__":
    sys.exit(main())
