#!/usr/bin/env python3
"""Train the swing model on CMU subject 08, push the simulated LIP walker, plot what happened.

    PYTHONPATH=build/python /usr/bin/python3 python/examples/train_and_push.py --out push.png

Exit status 0 when the walker recovered, 1 when it fell.
"""
import argparse
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import gaitsynth as gs  # noqa: E402

REPO = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--data", default=os.path.join(REPO, "datasets", "cmu", "08"), help="folder of one .asf + .amc")
    ap.add_argument("--config", default=gs.default_config_path(), help="planner config (protobuf text)")
    ap.add_argument("--force", type=float, nargs=2, default=(150.0, 110.0), metavar=("FX", "FY"),
                    help="push force in N (forward, left); half of Sec. V.A's first push by default")
    ap.add_argument("--out", default="train_and_push.png", help="PNG to write")
    args = ap.parse_args()

    # 1. train: ASF/AMC -> swings -> alignment -> GMM -> GMR -> KMP model (Sec. IV)
    result = gs.train([args.data])
    model = result.model
    print("trained on %d of %d swings in %.2f s: %d GMM components, N = %d reference points"
          % (len(result.demonstrations), result.total_swings, result.seconds, len(model.gmm["priors"]),
             model.num_points))

    # 2. simulate: 500 Hz planner on the LIP, pushed forward-left during the 4th step (left support), Sec. V.A
    config = gs.load_planner_config(args.config)
    push = gs.Push(label="forward-left", force_x=args.force[0], force_y=args.force[1], onset=2.1, duration=0.1)
    # 8 s: recovery is judged over the 6 steps after the push
    scenario = gs.Scenario(name="train_and_push", duration=8.0, pushes=[push])
    run = gs.simulate(scenario, config, model)
    verdict = "fell at %.2f s (%s)" % (run.fall_time, run.fall_reason) if run.fell else (
        "recovered" if run.recovered else "survived, not back on the plan")
    print("push %.0f N forward, %.0f N left at %.1f s: %s" % (push.force_x, push.force_y, push.onset, verdict))
    print(run.step_table(), end="")

    # 3. plot: the model over its demonstrations, the CoM/CoP against time, the footsteps in the plane
    s, st = run.samples, run.steps
    fig, ax = plt.subplots(2, 2, figsize=(12, 8))
    a = ax[0, 0]
    for d in result.demonstrations:
        a.plot(d["phase"], d["position"][:, 2], color="0.7", lw=0.8)
    sd = np.sqrt(model.covariance[:, 2, 2])
    a.fill_between(model.phase, model.mean[:, 2] - 2 * sd, model.mean[:, 2] + 2 * sd, alpha=0.3, label="GMR ±2σ")
    a.plot(model.phase, model.mean[:, 2], lw=2, label="GMR mean")
    a.set(xlabel="phase s", ylabel="swing height z [m]", title="trained swing model (grey: demonstrations)")
    a.legend()

    a = ax[0, 1]
    a.axvspan(push.onset, push.onset + push.duration, color="red", alpha=0.2, label="push")
    a.plot(s["t"], s["c_x"], label="CoM x")
    a.plot(s["t"], s["p_x"], lw=0.8, label="CoP x")
    a.plot(s["t"], s["support_x"], "k--", lw=0.8, label="stance foot x")
    a.set(xlabel="t [s]", ylabel="x [m]", title="sagittal: " + verdict)
    a.legend(fontsize=8)

    a = ax[1, 0]
    a.axvspan(push.onset, push.onset + push.duration, color="red", alpha=0.2)
    a.plot(s["t"], s["c_y"], label="CoM y")
    a.plot(s["t"], s["p_y"], lw=0.8, label="CoP y")
    a.plot(s["t"], s["swing_z"], label="swing foot z")
    a.set(xlabel="t [s]", ylabel="[m]", title="lateral and swing height")
    a.legend(fontsize=8)

    a = ax[1, 1]
    a.plot(s["c_x"], s["c_y"], label="CoM")
    a.plot(st["landing_x"], st["landing_y"], "s", mfc="none", label="footholds")
    a.plot(st["ref_landing_x"], st["ref_landing_y"], "k+", label="reference (eq. 9)")
    a.set(xlabel="x [m]", ylabel="y [m]", title="top view", aspect="equal")
    a.legend(fontsize=8)

    fig.tight_layout()
    fig.savefig(args.out, dpi=100)
    print("wrote", args.out)
    return 1 if run.fell else 0


if __name__ == "__main__":
    sys.exit(main())
