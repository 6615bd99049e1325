#!/usr/bin/python3
"""pathlab check DIR: the regression check that MIS beats plain sampling.

Exits 0 when every criterion holds and 1 otherwise (one line per failed criterion), after printing a
table that shows why. Criteria (each applies where its scenes and versions are in the experiment):
  1. veach-mis: v1.0m and v1.1 have a lower mean RMSE than both plain strategies (v1.0, light sampling;
     v0.75, BRDF sampling) at every spp >= 4, with non-overlapping 95% confidence intervals.
  2. every scene: the RMSE of v1.0m and v1.1 is at most 10% above that of the best plain strategy, at
     every spp >= 4.
  3. every scene: v1.1's ray efficiency 1 / (MSE x rays per pixel) is at least v1.0m's at every spp >= 4
     (rays rather than seconds, so that machine noise cannot flip the verdict).
  4. cornell-box: every unbiased version's convergence slope (RMSE against spp on log-log axes, fitted
     on the trial-mean MSE for spp >= 4) is within -0.5 +/- 0.1; on other scenes slopes are reported,
     not judged; v0's (biased) is reported only.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from results import convergence_slope, fail, results_from_argv  # noqa: E402

MIS = ("v1.0m", "v1.1")
PLAIN = ("v1.0", "v0.75")
UNBIASED = ("v0.5", "v0.75", "v1.0", "v1.0m", "v1.1")
MIN_SPP = 4


def by_spp(res, scene, algorithm):
    label = res.label_for(scene, algorithm)
    if label is None:
        return None
    return {int(r["point_spp"]): r for r in res.series(scene, label) if r["point_spp"] >= MIN_SPP}


def efficiency(r):
    return 1.0 / (r["mse_mean"] * r["rays_pp_mean"]) if r["mse_mean"] > 0 and r["rays_pp_mean"] > 0 else float("inf")


def main(argv):
    res = results_from_argv(argv, "check")
    if res.equal_time:
        fail(f"{argv[1]}: expected an equal-spp experiment (the check compares RMSE at equal spp)")
    failures = []
    print(f"pathlab check: experiment {res.name}, revision {res.revision}")

    for scene in res.scenes():
        series = {a: by_spp(res, scene, a) for a in UNBIASED + ("v0",)}
        spps = sorted(set().union(*[set(s) for s in series.values() if s]))
        print(f"\n{scene}: RMSE mean +/- 95% CI (spp >= {MIN_SPP})")
        present = [a for a in ("v0",) + UNBIASED if series[a]]
        print("  spp  " + "".join(f"{a:>22}" for a in present))
        for spp in spps:
            cells = []
            for a in present:
                r = series[a].get(spp)
                cells.append(f"{r['rmse_mean']:>12.4g} +/- {r['rmse_ci95']:<7.2g}" if r else f"{'-':>22}")
            print(f"  {spp:<5}" + "".join(cells))

        have_mis = [a for a in MIS if series[a]]
        have_plain = [a for a in PLAIN if series[a]]
        for spp in spps:
            plain_rows = [series[p][spp] for p in have_plain if spp in series[p]]
            if not plain_rows:
                continue
            best = min(r["rmse_mean"] for r in plain_rows)
            for m in have_mis:
                r = series[m].get(spp)
                if r is None:
                    continue
                # Criterion 2: within 10% of the best plain strategy.
                if r["rmse_mean"] > 1.10 * best:
                    failures.append(f"{scene} spp {spp}: {m} RMSE {r['rmse_mean']:.4g} is more than 10% above the best plain strategy's {best:.4g}")
                # Criterion 1: on veach-mis, strictly better than both, CIs apart.
                if scene == "veach-mis":
                    for p in have_plain:
                        q = series[p].get(spp)
                        if q is None:
                            continue
                        if not (r["rmse_mean"] + r["rmse_ci95"] < q["rmse_mean"] - q["rmse_ci95"]):
                            failures.append(f"veach-mis spp {spp}: {m} RMSE {r['rmse_mean']:.4g} +/- {r['rmse_ci95']:.2g} does not beat {p} {q['rmse_mean']:.4g} +/- {q['rmse_ci95']:.2g} with non-overlapping 95% CIs")
            # Criterion 3: v1.1's ray efficiency at least v1.0m's.
            if series["v1.1"] and series["v1.0m"] and spp in series["v1.1"] and spp in series["v1.0m"]:
                e11, e10m = efficiency(series["v1.1"][spp]), efficiency(series["v1.0m"][spp])
                if e11 < e10m:
                    failures.append(f"{scene} spp {spp}: v1.1 ray efficiency {e11:.4g} is below v1.0m's {e10m:.4g}")

        if series["v1.1"] and series["v1.0m"]:
            ratios = [efficiency(series["v1.1"][s]) / efficiency(series["v1.0m"][s]) for s in spps
                      if s in series["v1.1"] and s in series["v1.0m"]]
            if ratios:
                print(f"  ray efficiency v1.1 / v1.0m: min {min(ratios):.3g}, max {max(ratios):.3g}")
        slopes = []
        for a in ("v0",) + UNBIASED:
            label = res.label_for(scene, a)
            if label is None:
                continue
            slope = convergence_slope(res.series(scene, label), MIN_SPP)
            judged = scene == "cornell-box" and a != "v0"
            verdict = ""
            if judged:
                ok = abs(slope + 0.5) <= 0.1
                verdict = " ok" if ok else " FAIL"
                if not ok:
                    failures.append(f"cornell-box: {a} convergence slope {slope:.3f} is outside -0.5 +/- 0.1")
            slopes.append(f"{a} {slope:+.3f}{verdict}")
        print("  slopes: " + ", ".join(slopes) + ("" if scene == "cornell-box" else " (reported, not judged)"))

    print()
    if failures:
        for f in failures:
            print("FAILED: " + f)
        return 1
    print("pathlab check: all criteria hold")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
