#!/usr/bin/python3
"""Fits the fix-confidence model on the benchmark's cached rows (exact truth).

Reads every row of bench/work/rows (glvl-bench writes them) whose records carry FixEvidence,
labels each fix right (error <= 5 m; brighton against truth_centre.csv) or wrong, and fits a
logistic regression of P(right) on the evidence features (features() below, the same as
ConfidenceFeatures() in libglvl/localization/integrity.cc). Prints the weights as the C++ table
of ConfidenceModel::Default(), the fit's calibration per confidence bin, the false-fix rate and
availability as the threshold moves, and the same out of sample: each scene scored by a model
fitted on the others (leave one scene out).

    bench/fit_confidence.py                       # every cached row
    bench/fit_confidence.py --rows DIR --only xfeat-lightglue   # the default preset's rows

The label is 5 m rather than the benchmark's max(5 m, 3 sigma) so that the model does not
depend on the sigma model it is reported with.
"""
import argparse
import glob
import math
import os
import sys

import numpy as np
import yaml

FEATURES = [
    "log_inliers",          # log(inliers)
    "nfa",                  # -log10 NFA / inliers: significance per inlier, bounded
    "inlier_ratio",
    "inlier_spread",
    "anisotropy_excess",    # anisotropy - 1
    "runner_up",            # runner_up_inliers / inliers
    "screen_runner_up",     # screen_runner_up_inliers / max(screen_inliers, 1), 0 unscreened
]


def features(record):
    inliers = max(record["inliers"], 1)
    nfa = min(record["log10_nfa"], 0.0)
    screen = record["screen_inliers"]
    return [
        math.log(inliers),
        -nfa / inliers,
        record["inlier_ratio"],
        record["inlier_spread"],
        record["anisotropy"] - 1.0,
        record["runner_up_inliers"] / inliers,
        record["screen_runner_up_inliers"] / max(screen, 1) if screen > 0 else 0.0,
    ]


def load(rows_dir, only):
    data = []
    for path in sorted(glob.glob(os.path.join(rows_dir, "*.yaml"))):
        with open(path) as f:
            row = yaml.safe_load(f)
        if "scene" not in row:
            continue  # the run's information, not a row
        if only and not any(o in row["scene"] + ":" + row["method"] for o in only):
            continue
        records = row.get("records", {})
        if "log10_nfa" not in records:
            continue  # cached before evidence was recorded
        n = len(records["frame"])
        for i in range(n):
            record = {key: values[i] for key, values in records.items()}
            # Every fit: the reported fixes and, in rows that record integrity, the fits the
            # confidence check rejected (scored as fit_error_m).
            error = record["error_m"] if record["success"] else record.get("fit_error_m", -1)
            if error < 0:
                continue
            if row["scene"] == "brighton" and record.get("error_alt_m", -1) >= 0:
                error = record["error_alt_m"]  # truth_centre.csv: the ground point, not the camera
            right = error <= 5.0
            false_fix = error > max(5.0, 3.0 * record["sigma_m"])  # the benchmark's measure
            data.append((row["scene"], row["method"], features(record), right, error, false_fix))
    return data


def fit_logistic(x, y, l2=1e-2, iterations=50):
    """Newton-Raphson (IRLS) with a small ridge on every weight but the intercept."""
    x1 = np.hstack([np.ones((len(x), 1)), x])
    w = np.zeros(x1.shape[1])
    ridge = l2 * np.eye(x1.shape[1])
    ridge[0, 0] = 0
    for _ in range(iterations):
        p = 1 / (1 + np.exp(-x1 @ w))
        gradient = x1.T @ (y - p) - ridge @ w
        hessian = x1.T @ (x1 * (p * (1 - p))[:, None]) + ridge
        step = np.linalg.solve(hessian, gradient)
        w += step
        if np.max(np.abs(step)) < 1e-9:
            break
    return w


def fit(x, y):
    """The logistic model on raw features: (intercept, weights)."""
    mean, scale = x.mean(axis=0), x.std(axis=0) + 1e-12
    w = fit_logistic((x - mean) / scale, y)
    a = w[1:] / scale
    return w[0] - np.sum(w[1:] * mean / scale), a


def report_thresholds(confidence, y, title):
    print(f"\n{title}: threshold, availability (kept / fixes), wrong kept")
    for t in [0.0, 0.3, 0.5, 0.7, 0.8, 0.9, 0.95, 0.99]:
        keep = confidence >= t
        print(f"  {t:.2f}  {keep.mean() * 100:5.1f}%  {int(((1 - y) * keep).sum())}")


def main():
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    parser.add_argument("--rows", default=os.path.join(root, "bench", "work", "rows"))
    parser.add_argument("--only", default="", help="comma-separated scene:method substrings")
    args = parser.parse_args()
    only = [o for o in args.only.split(",") if o]
    data = load(args.rows, only)
    if not data:
        sys.exit(f"no rows with FixEvidence in {args.rows}: run glvl-bench first")
    x = np.array([d[2] for d in data])
    y = np.array([1.0 if d[3] else 0.0 for d in data])
    print(f"{len(data)} fixes, {int(y.sum())} right, {int(len(y) - y.sum())} wrong")
    b, a = fit(x, y)
    print("intercept", f"{b:.4f}")
    for name, weight in zip(FEATURES, a):
        print(f"  {name:18s} {weight:+.4f}")
    print("\nC++ (ConfidenceModel::Default() in libglvl/localization/integrity.cc):")
    print(f"  {{{b:.4f}, {{" + ", ".join(f"{v:.4f}" for v in a) + "}}")
    confidence = 1 / (1 + np.exp(-(b + x @ a)))
    print("\ncalibration (in sample): bin, fixes, mean confidence, share right")
    for lo in np.arange(0, 1, 0.1):
        sel = (confidence >= lo) & (confidence < lo + 0.1 + (1e-9 if lo >= 0.9 else 0))
        if sel.any():
            print(f"  [{lo:.1f}, {lo + 0.1:.1f})  {sel.sum():5d}  {confidence[sel].mean():.3f}"
                  f"  {y[sel].mean():.3f}")
    report_thresholds(confidence, y, "in sample")
    # Leave one scene out: each scene's fixes scored by the model fitted on the other scenes.
    scenes = np.array([d[0] for d in data])
    held_out = np.zeros(len(y))
    for scene in sorted(set(scenes)):
        test = scenes == scene
        if (1 - y[~test]).sum() == 0:
            held_out[test] = confidence[test]  # no wrong fix left to fit on
            continue
        b_s, a_s = fit(x[~test], y[~test])
        held_out[test] = 1 / (1 + np.exp(-(b_s + x[test] @ a_s)))
    report_thresholds(held_out, y, "leave one scene out")
    for scene in sorted(set(scenes)):
        test = scenes == scene
        keep = held_out[test] >= 0.9
        false_kept = sum(1 for d, k in zip(np.array(data, dtype=object)[test], keep)
                         if k and d[5])
        print(f"  {scene:16s} at 0.9: kept {keep.sum()}/{test.sum()}, wrong (> 5 m) kept "
              f"{int(((1 - y[test]) * keep).sum())}, false (> max(5 m, 3 sigma)) kept "
              f"{false_kept}")
    print("\nwrong fixes: scene, method, confidence, error_m")
    for d, c in zip(data, confidence):  # in sample
        if not d[3]:
            print(f"  {d[0]:16s} {d[1]:28s} {c:.3f} {d[4]:8.1f}")


if __name__ == "__main__":
    main()
