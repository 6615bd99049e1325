"""The region means an experiment with an "agreement" key records (region_means.csv), read for pathlab
agreement: a finished folder's, its bytes verified against the manifest, only where its pixel groups are
independent (analysis/agreement.py says why that matters)."""
import os

from .catalog import Catalog
from .results import fail, load_json, read_rows, verify_files


# The columns of region_means.csv that are not numbers.
REGION_MEAN_TEXT = ("scene", "algorithm", "label", "sampler", "region", "fingerprint", "seed")


def read_manifest(folder):
    """(manifest, its config) of a finished experiment with region means; one line and exit 2 otherwise."""
    path = os.path.join(folder, "region_means.csv")
    manifest_path = os.path.join(folder, "manifest.json")
    if not os.path.isfile(path) or not os.path.isfile(manifest_path):
        fail(f"pathlab agreement: {folder}: expected region_means.csv and manifest.json "
             "(the output of an experiment with an \"agreement\" key)")
    try:
        manifest = load_json(manifest_path)
    except ValueError as e:
        fail(f"pathlab agreement: {e}")
    if not isinstance(manifest, dict):
        fail(f"pathlab agreement: {manifest_path}: expected an object (an experiment's manifest)")
    if not manifest.get("complete", False):
        fail(f"pathlab agreement: {manifest_path}: /complete: expected a finished experiment "
             f"({len(manifest.get('missing_jobs', []))} runs missing)")
    return manifest, manifest.get("config", {})


def test_settings(folder, manifest, config):
    """(catalog, alpha, tolerance) in force: the manifest's settings over the renderer's defaults."""
    try:
        catalog = Catalog(manifest)
        settings = manifest.get("agreement_settings") or config.get("agreement", {})
        defaults = catalog.agreement_defaults()
        alpha = float(settings.get("alpha", defaults["alpha"]))
        tolerance = float(settings.get("tolerance", defaults.get("tolerance", 0.0)))
    except (ValueError, KeyError, TypeError, AttributeError) as e:
        fail(f"pathlab agreement: {os.path.join(folder, 'manifest.json')}: /catalog: expected the renderer's facts,"
             f" got {e}")
    return catalog, alpha, tolerance


def read_region_means(folder, manifest):
    """(rows of region_means.csv, the number of pixel groups), its bytes verified against the manifest."""
    path = os.path.join(folder, "region_means.csv")
    try:
        verify_files(folder, manifest)
        rows, header = read_rows(path, numeric=lambda column: column not in REGION_MEAN_TEXT,
                                 required=("scene", "region", "label", "algorithm", "sampler"))
    except ValueError as e:
        fail(f"pathlab agreement: {e}")
    # The pixel groups per region are the file's columns group0, group1, ... (the driver writes as many as it
    # partitions pixels into).
    groups = 0
    while f"group{groups}" in header:
        groups += 1
    if groups < 2:
        fail(f"pathlab agreement: {path}: expected the columns group0, group1, ... of at least two pixel groups")
    return rows, groups


def require_independent_groups(folder, catalog, config, rows):
    """Exit 2 unless the pixel groups are independent: samplers with independent pixels, and no splatting."""
    path = os.path.join(folder, "region_means.csv")
    independent = catalog.pixel_independent_samplers()
    for r in rows:
        if r["sampler"] not in independent:
            fail(f"pathlab agreement: {path}: sampler {r['sampler']}: expected one whose pixels are independent "
                 f"({', '.join(independent)}); groups of its pixels are not independent")
    tracing = sorted({r["algorithm"] for r in rows if catalog.light_tracing(r["algorithm"])})
    if config.get("pixel_filter", "box") != "point" and tracing:
        fail(f"pathlab agreement: {os.path.join(folder, 'manifest.json')}: /config/pixel_filter: expected \"point\" with "
             f"{', '.join(tracing)} (light tracing splats into other pixels, so pixel groups would not be "
             "independent)")


def collect(rows, groups):
    """{scene: {region: {label: {(trial, group): mean}}}}, the labels' algorithms, and the region means."""
    data, algorithm, means = {}, {}, {}
    for r in rows:
        per = data.setdefault(r["scene"], {}).setdefault(r["region"], {}).setdefault(r["label"], {})
        for g in range(groups):
            per[(r["spp"], r["trial"], g)] = float(r[f"group{g}"])
        algorithm[r["label"]] = r["algorithm"]
        means.setdefault((r["scene"], r["region"], r["label"]), []).append(float(r["mean"]))
    return data, algorithm, means
