#!/usr/bin/env python3
"""The fuzzers' dictionary, made from the sources so that it always holds today's keys: every key the loaders
read through a JsonReader (scene, experiment, algorithm and sampler parameters), every option of a
JsonReader.choice (its literal list or the names table it is given), every registered algorithm and sampler name, the keys read by hand (the scene loader's
"extends" and "remove", the plan's, shards' and cache sidecars') and the JSON punctuation. Usage: dictionary.py SOURCE_DIR OUT_FILE (libFuzzer's -dict
format: one quoted token per line)."""
import glob
import os
import re
import sys

METHODS = ("has|string|object|array|object_array|number|integer|color|unit_color|choice|raw|vec3|in_range|boolean|"
           "positive|non_negative|key_path|fail|fail_value")
KEY = re.compile(r"\b\w+\.(?:" + METHODS + r")\(\s*\"([A-Za-z_][A-Za-z0-9_]*)\"")
CHOICE = re.compile(r"\bchoice\(\s*\"[A-Za-z_]+\",\s*\"[^\"]*\",\s*\{([^}]*)\}")
# The option lists a choice takes from a names table (kLightSamplingNames, kLightSelectionNames in lights.h).
NAMES = re.compile(r"\bk\w+Names\s*=\s*\{([^}]*)\}")
REGISTERED = re.compile(r"PATHLAB_REGISTER_(?:ALGORITHM|SAMPLER)\(\s*\w+,\s*\"([^\"]+)\"")
BY_HAND = ["extends", "remove",
           # what the driver reads back from plans, shards and cache sidecars
           "jobs", "job", "kind", "fingerprint", "row", "reference", "region_means", "config", "files", "checksum"]
PUNCTUATION = ["{", "}", "[", "]", ":", ",", "true", "false", "null", "1e308", "-1", "0.5"]


def tokens(root):
    sources = [p for d in ("renderer", "experiments") for ext in ("cpp", "h")
               for p in glob.glob(os.path.join(root, d, "**", "*." + ext), recursive=True)]
    keys, values = set(BY_HAND), set()
    for path in sources:
        text = open(path).read()
        keys.update(KEY.findall(text))
        for options in CHOICE.findall(text) + NAMES.findall(text):
            values.update(re.findall(r"\"([^\"]+)\"", options))
        values.update(REGISTERED.findall(text))
    return sorted(keys), sorted(values)


def main(root, out):
    keys, values = tokens(root)
    lines = [f'"\\"{k}\\":"' for k in keys] + [f'"\\"{v}\\""' for v in values] + [f'"{p}"' for p in PUNCTUATION]
    with open(out, "w") as f:
        f.write("\n".join(lines) + "\n")
    print(f"dictionary.py: {len(keys)} keys, {len(values)} values into {out}")
    return 0


if __name__ == "__main__":
    if len(sys.argv) == 2 and sys.argv[1] == "--check":
        # The keys the fuzzers must know, among them those added after the fuzzers were first written.
        keys, values = tokens(os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))
        need = ["extends", "remove", "samplers", "params", "light_sampling", "spp_scale", "agreement", "regions",
                "light_paths", "inner_connections", "connection_rr", "sds_photons", "sds_radius", "light_edges",
                "strategy_images"]
        missing = [k for k in need if k not in keys] + [v for v in ("bdpt", "sobol", "solid_angle", "bvh") if v not in values]
        print(f"dictionary.py --check: {len(keys)} keys, {len(values)} values"
              + (f"; missing: {', '.join(missing)}" if missing else ""))
        sys.exit(1 if missing else 0)
    sys.exit(main(sys.argv[1], sys.argv[2]))
