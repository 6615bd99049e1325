#!/usr/bin/python3
"""Writes the registration history (registrations.jsonl, experiments/registration.h) of committed output folders
rendered before the history existed, from git: one line per committed version of the folder's
preregistration.json, oldest first, each with its record, its time and revision, and the experiment seed of the
manifest committed with it. A re-render that replaced the record on the same seed shows as a second
"registered" line of that seed; the check judges by the first (a registration redone on the same data is post hoc).

  python3 experiments/backfill_registrations.py results/lights results/qmc ...

A folder that already has a history is left alone."""
import json
import os
import subprocess
import sys

MASK = (1 << 64) - 1


def hash_text(text):
    """experiments/hash.cpp's hash_text: two 64-bit FNV-1a lanes, the second folded, as 32 hex digits."""
    a, b = 0xcbf29ce484222325, 0x84222325cbf29ce4
    for c in text.encode("utf-8"):
        a = ((a ^ c) * 0x100000001b3) & MASK
        b = ((b ^ c) * 0x100000001b3) & MASK
        b ^= b >> 29
    return f"{a:016x}{b:016x}"


def registration_hash(record):
    """experiments/registration.cpp's registration_hash."""
    canonical = [[e.get("scene", ""), json.dumps({k: v for k, v in (e.get("expectation") or {}).items()
                                                  if k != "comment"}, separators=(",", ":"), sort_keys=True,
                                                 ensure_ascii=False)]
                 for e in record.get("expectations", []) if isinstance(e, dict)]
    settings = {k: float(v) for k, v in (record.get("settings") or {}).items() if k in ("alpha", "margin", "min_spp")}
    return hash_text(json.dumps({"expectations": canonical, "settings": dict(sorted(settings.items()))},
                                separators=(",", ":"), ensure_ascii=False, sort_keys=True))


def git(*args):
    return subprocess.run(["git", *args], capture_output=True, text=True, check=True).stdout


def backfill(folder):
    out = os.path.join(folder, "registrations.jsonl")
    if os.path.exists(out):
        print(f"{out}: exists, left alone")
        return
    commits = git("log", "--reverse", "--format=%H", "--", os.path.join(folder, "preregistration.json")).split()
    lines = []
    for commit in commits:
        record = json.loads(git("show", f"{commit}:{folder}/preregistration.json"))
        try:
            manifest = json.loads(git("show", f"{commit}:{folder}/manifest.json"))
        except subprocess.CalledProcessError:
            manifest = {}
        seed = int((manifest.get("config") or {}).get("seed", 0) or 0)
        prov = record.get("provenance", {})
        lines.append({"event": "registered", "time_utc": prov.get("time_utc", ""),
                      "git_revision": prov.get("git_revision", ""), "renderer_version": prov.get("renderer_version", ""),
                      "seed": seed, "registration_hash": registration_hash(record),
                      "from": f"git {commit[:12]}", "registration": record})
    with open(out, "w") as f:
        for line in lines:
            f.write(json.dumps(line, separators=(",", ":"), ensure_ascii=False) + "\n")
    print(f"{out}: {len(lines)} registrations from git")


if __name__ == "__main__":
    for folder in sys.argv[1:]:
        backfill(os.path.normpath(folder))
