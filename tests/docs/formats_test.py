#!/usr/bin/env python3
"""The format docs against the loaders, both ways. Every key the scene loader (renderer/scene_loader.cpp) and the
experiment loader (experiments/experiment_config.cpp, with check_config.cpp for its "check" and "agreement") read through a JsonReader is documented, as `key`, in
docs/scenes.md and docs/experiments.md respectively; and every key a row of the doc's key table names (its first
column: `key`, or `a`, `b`; "shape `quad`" rows name a shape type, whose keys the row's value gives) is one that
loader reads. The table itself is the reader's own (scene_keys(), experiment_keys()): Keys.DocsTablesAreTheReaders
keeps it equal to `pathlab keys`. The keys read are the string literals passed as the first argument of a
JsonReader call (has, string, object, array, number, integer, ...), and those a loader tests with contains() before
a JsonReader sees the document (the scene's "extends"). Usage: formats_test.py SOURCE_DIR."""
import os
import re
import sys

METHODS = ("has|string|object|array|object_array|number|integer|color|unit_color|choice|raw|vec3|in_range|boolean|"
           "positive|key_path|fail")
CALL = re.compile(r"\b\w+\.(?:" + METHODS + r")\(\s*\"([A-Za-z_][A-Za-z0-9_]*)\"")
# Keys read from the JSON before a JsonReader sees it (the scene's "extends", resolved first).
RESOLVED = re.compile(r"\.contains\(\s*\"([A-Za-z_][A-Za-z0-9_]*)\"\)")
# Keys every JsonReader accepts without reading them: free text.
FREE_TEXT = {"comment"}


def keys_of(paths):
    text = "".join(open(p).read() for p in paths)
    return sorted(set(CALL.findall(text)) | set(RESOLVED.findall(text)))


def table_keys(text, name):
    """The keys the first column of the doc's key table names (shape-type rows left out)."""
    block = re.search(r"<!-- keys " + name + r": begin -->\n(.*?)<!-- keys " + name + r": end -->", text, re.S)
    if not block:
        return None
    keys = []
    for line in block.group(1).splitlines()[2:]:
        first = line.strip().strip("|").split(" | ")[0].strip()
        if not first.startswith("shape "):
            keys += re.findall(r"`([A-Za-z_][A-Za-z0-9_]*)`", first)
    return keys


def main(root):
    failures = 0
    for sources, doc, name in ((("renderer/scene_loader.cpp",), "docs/scenes.md", "scene"),
                               (("experiments/experiment_config.cpp", "experiments/check_config.cpp"),
                                "docs/experiments.md", "experiment")):
        text = open(os.path.join(root, doc)).read()
        keys = keys_of([os.path.join(root, s) for s in sources])
        src = " and ".join(sources)
        missing = [k for k in keys if f"`{k}`" not in text and f'"{k}"' not in text]
        print(f"{doc}: {len(keys) - len(missing)} of {len(keys)} keys of {src} documented"
              + (f"; missing: {', '.join(missing)}" if missing else ""))
        rows = table_keys(text, name)
        if rows is None:
            print(f"{doc}: expected the key table between <!-- keys {name}: begin --> and <!-- keys {name}: end -->")
            failures += 1
            continue
        unread = [k for k in rows if k not in keys and k not in FREE_TEXT]
        print(f"{doc}: {len(rows) - len(unread)} of {len(rows)} keys of its table read by {src}"
              + (f"; not read: {', '.join(unread)}" if unread else ""))
        failures += len(missing) + len(unread)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
