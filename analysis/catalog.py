"""The facts the C++ owns, read instead of re-declared: the algorithms with their traits, the samplers with their
independence, the pixel groups of region means, the check's and the agreement test's defaults, the runs.csv schema.

An experiment's manifest carries them ("catalog", written by the driver), so a folder is read with the facts of
the renderer that made it. A folder made before manifests carried them is read with the built renderer's facts:
the pathlab module's catalog() where it is importable, else `pathlab catalog --json` of $PATHLAB_EXE (the CLI
sets it when it hands over to a script), else of build/release/bin/pathlab.
"""
import json
import os
import subprocess

_REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
_current = None


def current():
    """`pathlab catalog --json` of the built binary (cached); ValueError in one line when there is none."""
    global _current
    if _current is None:
        try:
            import pathlab  # the module, where it is built (the CLI puts it on the path)
            _current = pathlab.catalog()
            return _current
        except ImportError:
            pass
        exe = os.environ.get("PATHLAB_EXE") or os.path.join(_REPO, "build", "release", "bin", "pathlab")
        try:
            out = subprocess.run([exe, "catalog", "--json"], check=True, capture_output=True, text=True).stdout
            _current = json.loads(out)
        except (OSError, subprocess.CalledProcessError, ValueError) as e:
            raise ValueError(f"{exe}: expected a built pathlab that prints `catalog --json` (./pathlab build), "
                             f"got {e}") from None
    return _current


class Catalog:
    """One set of facts: a manifest's "catalog", else the built binary's."""

    def __init__(self, manifest=None):
        facts = (manifest or {}).get("catalog")
        self.facts = facts if isinstance(facts, dict) else current()

    def pixel_independent_samplers(self):
        """The samplers whose pixels are independent of each other (disjoint pixel groups are independent)."""
        return sorted(s["name"] for s in self.facts.get("samplers", []) if s.get("independent_pixels"))

    def algorithm(self, name):
        """The algorithm's traits {name, unbiased, samples_lights, light_tracing, required}, or None."""
        return next((a for a in self.facts.get("algorithms", []) if a.get("name") == name), None)

    def light_tracing(self, name):
        a = self.algorithm(name)
        return bool(a and a.get("light_tracing"))

    def check_defaults(self):
        return self.facts["check_defaults"]

    def agreement_defaults(self):
        return self.facts["agreement_defaults"]


def text_columns_of_schema():
    """The text columns of runs.csv as the built binary's schema names them."""
    return {c["name"] for c in current().get("columns", []) if c.get("kind") == "text"}
