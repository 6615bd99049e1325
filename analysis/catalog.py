"""The facts the C++ owns, read instead of re-declared: the algorithms with their traits, the samplers with their
independence, the pixel groups of region means, the check's and the agreement test's defaults, the runs.csv schema.

An experiment's manifest carries them ("catalog", written by the driver), so a folder is read with the facts of
the renderer that made it. A folder made before manifests carried them (or a fact) is read with the built
renderer's facts: `pathlab catalog --json` of $PATHLAB_EXE (the CLI and the pathlab module set it when they hand
over to analysis/), else of build/release/bin/pathlab. analysis/ never imports the pathlab module, which imports
analysis/: the binary's output is the one interface between them.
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

    def fact(self, key, *path):
        """A fact by its keys (fact("defaults", "sampler")): these facts', else the built renderer's (a folder
        from before its catalog carried that fact)."""
        for facts in (self.facts, None):
            node = facts if facts is not None else current()
            for k in (key,) + path:
                node = node.get(k) if isinstance(node, dict) else None
            if node is not None:
                return node
        raise KeyError("/".join((key,) + path))

    def sampler_names(self):
        """The registered samplers, in the registry's order."""
        return [s["name"] for s in self.facts.get("samplers", []) or current().get("samplers", [])]

    def ladder_order(self, names):
        """Algorithm names in the ladder's order (their rung, AlgorithmTraits::rung: v0 ... v1.1), then those off
        the ladder by name; an algorithm's rung from these facts, else from the built renderer's."""
        def rung(name):
            a = self.algorithm(name)
            if a is None or "rung" not in a:
                a = next((x for x in current().get("algorithms", []) if x.get("name") == name), None) or {}
            return int(a.get("rung", 0))
        return sorted(names, key=lambda n: (rung(n) == 0, rung(n), n))

    def check_defaults(self):
        return self.facts["check_defaults"]

    def check_default(self, key):
        """One of the check's defaults (alpha, margin, min_spp, slope_margin), as fact() finds it."""
        return self.fact("check_defaults", key)

    def agreement_default(self, key):
        """One of the agreement test's defaults (alpha, tolerance, tolerance_max), as fact() finds it."""
        return self.fact("agreement_defaults", key)

    def agreement_defaults(self):
        return self.facts["agreement_defaults"]


def text_columns_of_schema():
    """The text columns of runs.csv as the built binary's schema names them."""
    return {c["name"] for c in current().get("columns", []) if c.get("kind") == "text"}
