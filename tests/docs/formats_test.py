#!/usr/bin/env python3
"""The format docs against the loaders: every key the scene loader (renderer/scene_loader.cpp) and the experiment
loader (experiments/experiment_config.cpp) read through a JsonReader is documented, as `key`, in docs/scenes.md
and docs/experiments.md respectively. The keys are the string literals passed as the first argument of a
JsonReader call (has, string, object, array, number, integer, ...). Usage: formats_test.py SOURCE_DIR."""
import os
import re
import sys

METHODS = ("has|string|object|array|object_array|number|integer|color|unit_color|choice|raw|vec3|in_range|boolean|"
           "positive|key_path|fail")
CALL = re.compile(r"\b\w+\.(?:" + METHODS + r")\(\s*\"([A-Za-z_][A-Za-z0-9_]*)\"")


def keys_of(path):
    return sorted(set(CALL.findall(open(path).read())))


def main(root):
    failures = 0
    for src, doc in (("renderer/scene_loader.cpp", "docs/scenes.md"), ("experiments/experiment_config.cpp", "docs/experiments.md")):
        text = open(os.path.join(root, doc)).read()
        keys = keys_of(os.path.join(root, src))
        missing = [k for k in keys if f"`{k}`" not in text and f'"{k}"' not in text]
        print(f"{doc}: {len(keys) - len(missing)} of {len(keys)} keys of {src} documented"
              + (f"; missing: {', '.join(missing)}" if missing else ""))
        failures += len(missing)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
