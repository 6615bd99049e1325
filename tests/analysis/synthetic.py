"""Synthetic result folders for the tests of the analysis package, and the runner of its modules."""
import csv
import json
import math
import os
import subprocess

ROOT = os.path.normpath(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
PY = "/usr/bin/python3"

SUMMARY_COLS = ["scene", "algorithm", "label", "mode", "budget_s", "point_spp", "trials"] + [
    f"{m}_{s}" for m in ("mse", "rmse", "relmse", "mae", "bias", "mse_corrected", "spp", "wall_s", "rays_pp",
                         "efficiency_time", "efficiency_rays") for s in ("mean", "ci95")]
COST_COLS = ["scene", "algorithm", "label", "runs", "samples", "camera_rays_per_sample", "shadow_rays_per_sample",
             "indirect_rays_per_sample", "rays_per_sample", "rays_per_bounce", "mean_path_length", "mrays_per_s",
             "msamples_per_s"]
RAYS_PER_SAMPLE = {"v0.5": 3.0, "v0.75": 3.0, "v1.0": 4.5, "v1.0m": 6.5, "v1.1": 4.5}


def write_experiment(folder, rmse_at_1spp):
    """A synthetic experiment: RMSE = c / sqrt(spp) per algorithm, CI 2% of the mean."""
    with open(os.path.join(folder, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, SUMMARY_COLS)
        w.writeheader()
        for scene in ("cornell-box", "veach-mis"):
            for alg, c in rmse_at_1spp.items():
                for spp in (1, 2, 4, 8, 16, 32, 64):
                    rmse = c / math.sqrt(spp)
                    row = {k: 0 for k in SUMMARY_COLS}
                    rays = RAYS_PER_SAMPLE[alg] * spp
                    row.update(scene=scene, algorithm=alg, label=alg, mode="equal-spp", point_spp=spp, trials=8,
                               rmse_mean=rmse, rmse_ci95=0.02 * rmse, mse_mean=rmse * rmse, spp_mean=spp,
                               rays_pp_mean=rays, wall_s_mean=1e-3 * rays, efficiency_time_mean=1.0 / (rmse * rmse * 1e-3 * rays),
                               efficiency_rays_mean=1.0 / (rmse * rmse * rays))
                    w.writerow(row)
    with open(os.path.join(folder, "costs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, COST_COLS)
        w.writeheader()
        for alg in rmse_at_1spp:
            row = {k: 1 for k in COST_COLS}
            row.update(scene="cornell-box", algorithm=alg, label=alg)
            w.writerow(row)
    with open(os.path.join(folder, "runs.csv"), "w") as f:
        f.write("experiment\n")


def run(module, *args):
    """`python3 -m analysis.MODULE ARGS` from the repository's root, as the pathlab binary runs it. The synthetic
    folders have no pre-registration: every expectation is post hoc, and these tests judge the statistics, so
    the check is asked to let them decide."""
    extra = ["--include-post-hoc"] if module == "check" else []
    return subprocess.run([PY, "-m", "analysis." + module, *args] + extra, capture_output=True, text=True, cwd=ROOT)


RUN_COLS = ["experiment", "scene", "algorithm", "label", "sampler", "mode", "spp", "trial", "mse", "mse_corrected", "rays_pp"]
# MSE at 1 spp per scene and algorithm: on the box light sampling and MIS within 3% of each other, BRDF
# sampling far behind; on Veach's plates MIS far ahead of both plain strategies.
MSE_AT_1SPP = {"cornell-box": {"v0.5": 0.5, "v0.75": 0.5, "v1.0": 0.0075, "v1.0m": 0.0077, "v1.1": 0.0078},
               "veach-mis": {"v0.5": 9e3, "v0.75": 40.0, "v1.0": 30.0, "v1.0m": 5.5, "v1.1": 5.5}}


def write_runs(folder, trials=3, spps=(1, 2, 4, 8, 16, 32, 64, 128, 256), scale=None, slope=None, seed=7, sigma=0.02,
               reference_noise=None):
    """Synthetic runs at the demo's budget: MSE = c / spp with lognormal trial noise (sd `sigma` of log MSE,
    like paired runs under common random numbers); `scale` multiplies some algorithms' MSE, `slope` sets one
    algorithm's RMSE slope on the box ({algorithm: slope}); `reference_noise` ({scene: v}) adds a reference's
    noise v to the raw MSE (mse_corrected stays the run's own error)."""
    import random
    rng = random.Random(seed)
    scale, slope = scale or {}, slope or {}
    summary = []
    with open(os.path.join(folder, "runs.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, RUN_COLS)
        w.writeheader()
        for scene, consts in MSE_AT_1SPP.items():
            for alg, c in consts.items():
                for spp in spps:
                    k = slope.get(alg) if scene == "cornell-box" else None
                    mse = c * scale.get(alg, 1.0) * (spp ** (2 * k) if k is not None else 1.0 / spp)
                    for t in range(trials):
                        m = mse * math.exp(rng.gauss(0.0, sigma))
                        v = (reference_noise or {}).get(scene, 0.0)
                        w.writerow({"experiment": "synthetic", "scene": scene, "algorithm": alg, "label": alg,
                                    "sampler": "independent", "mode": "equal-spp", "spp": spp, "trial": t,
                                    "mse": m + v, "mse_corrected": m, "rays_pp": RAYS_PER_SAMPLE[alg] * spp})
                    summary.append((scene, alg, spp, mse))
    with open(os.path.join(folder, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, SUMMARY_COLS)
        w.writeheader()
        for scene, alg, spp, mse in summary:
            row = {k: 0 for k in SUMMARY_COLS}
            row.update(scene=scene, algorithm=alg, label=alg, mode="equal-spp", point_spp=spp, trials=trials,
                       rmse_mean=math.sqrt(mse), mse_mean=mse, spp_mean=spp, rays_pp_mean=RAYS_PER_SAMPLE[alg] * spp)
            w.writerow(row)
    with open(os.path.join(folder, "costs.csv"), "w") as f:
        f.write(",".join(COST_COLS) + "\n")


def region_cols(groups=16):
    return (["scene", "algorithm", "label", "sampler", "spp", "trial", "seed", "region", "pixels", "mean",
             "reference_mean"] + [f"group{g}" for g in range(groups)] + ["fingerprint"])


def write_region_means(folder, shift=None, sampler="independent", pixel_filter="point", labels=None, seed=0,
                       exclude=None, groups=16, tolerance=None, twins=None, registered=None):
    """A synthetic agreement experiment: 4 trials, two regions, group means of each (trial, group) drawn
    as base + N(0, 0.01) independently per label, plus shift[(label, region)] where given. twins = {B: (A,
    r)}: label B's group means are A's (before A's shift) times 1 + r (1 + N(0, 0.1)), the same paths rounded
    otherwise. registered: the manifest's preregistration.json (with "agreement": the test registered)."""
    import random
    rng = random.Random(seed)
    labels = labels or {"v0.75": "v0.75", "v1.1": "v1.1", "bdpt": "bdpt"}
    shift = shift or {}
    twins = twins or {}
    drawn = {}
    with open(os.path.join(folder, "region_means.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, region_cols(groups))
        w.writeheader()
        for label, alg in labels.items():
            for trial in range(4):
                for region, base in (("image", 0.5), ("light", 11.0)):
                    if label in twins:
                        a, r = twins[label]
                        noise = drawn[(a, trial, region)]
                        noise = [x * (1 + r * (1 + rng.gauss(0.0, 0.1))) for x in noise]
                    else:
                        noise = [base * (1 + 0.01 * g) + rng.gauss(0.0, 0.01) for g in range(groups)]
                    drawn[(label, trial, region)] = noise
                    means = [x + shift.get((label, region), 0.0) for x in noise]
                    row = dict(scene="cornell-box", algorithm=alg, label=label, sampler=sampler, spp=64, trial=trial,
                               seed=trial, region=region, pixels=160, mean=sum(means) / groups, reference_mean=base,
                               fingerprint=f"{label}-{trial}")
                    row.update({f"group{g}": v for g, v in enumerate(means)})
                    w.writerow(row)
    with open(os.path.join(folder, "manifest.json"), "w") as f:
        agreement = {"alpha": 0.01, **({"tolerance": tolerance} if tolerance is not None else {}),
                     **({"exclude": exclude} if exclude else {})}
        json.dump({"complete": True, "config": {"pixel_filter": pixel_filter, "agreement": agreement},
                   **({"preregistration": registered} if registered is not None else {})}, f)


def write_exr(path, values):
    import numpy as np
    import OpenImageIO as oiio
    h, w = values.shape
    out = oiio.ImageOutput.create(path)
    out.open(path, oiio.ImageSpec(w, h, 3, oiio.FLOAT))
    out.write_image(np.repeat(values[..., None], 3, axis=2).astype(np.float32))
    out.close()
