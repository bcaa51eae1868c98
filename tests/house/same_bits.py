#!/usr/bin/env python3
"""Issue 24's refactor check: two `bbm verify` output folders hold the same bits.

    same_bits.py OLD_DIR NEW_DIR

Every JSON file (results.json, calibration.json) must be equal once the timings are taken out:
paths relative to the folder, keys that time the run (TIMING_KEYS) and the cache's own bookkeeping (whether a level came
from the FEM cache, which differs between a cold and a warm run of the same code). Every VTK
file (.vtu, .vtp, .vtm, .pvd) and every CSV of numbers must be byte-identical. Markdown
reports carry timings and are not compared. Prints one line per difference and exits 1 if
there is any; DEVELOPERS.md ("Same bits") says which commit the refactor was compared against.
"""
import json
import pathlib
import re
import sys

# Keys whose value is a time measured on the machine (seconds of wall clock), or says where a
# result came from rather than what it is.
TIMING_KEYS = {"wall_s", "wall_time", "setup_wall_s", "integrate_wall_s", "omega_min_wall_s",
               "spectrum_wall_s", "integration_s", "spectrum_s", "from_cache", "cached",
               "fem_cache", "levels_from_cache", "solved_levels", "cache"}
BYTE_SUFFIXES = {".vtu", ".vtp", ".vtm", ".pvd"}


def relative(text, folder):
    text = text.replace(str(folder.resolve()), "<out>").replace(str(folder), "<out>")
    return re.sub(r'"[^"]*/(cases/[^"]*)"', r'"\1"', text)


def strip(value):
    if isinstance(value, dict):
        return {k: strip(v) for k, v in value.items() if k not in TIMING_KEYS and not k.endswith("wall_s")}
    if isinstance(value, list):
        return [strip(v) for v in value]
    return value


def first_difference(a, b, where="$"):
    if type(a) is not type(b):
        return f"{where}: {a!r} against {b!r}"
    if isinstance(a, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{where}.{k}: present in only one"
            d = first_difference(a[k], b[k], f"{where}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{where}: {len(a)} items against {len(b)}"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_difference(x, y, f"{where}[{i}]")
            if d:
                return d
        return None
    return None if a == b else f"{where}: {a!r} against {b!r}"


def main():
    if len(sys.argv) != 3:
        print(__doc__.strip().splitlines()[2].strip())
        return 2
    old, new = pathlib.Path(sys.argv[1]), pathlib.Path(sys.argv[2])
    differences, compared = [], 0
    old_files = sorted(p.relative_to(old) for p in old.rglob("*") if p.is_file() and ".bbm" not in str(p))
    for rel in old_files:
        a, b = old / rel, new / rel
        if rel.suffix not in BYTE_SUFFIXES and rel.suffix not in (".csv", ".json"):
            continue
        if not b.is_file():
            differences.append(f"{rel}: missing from {new}")
            continue
        compared += 1
        if rel.suffix == ".json":
            # Paths name the folder they were written to and the checkout the scenes came from:
            # compared relative to those.
            ja = json.loads(relative(a.read_text(), old))
            jb = json.loads(relative(b.read_text(), new))
            d = first_difference(strip(ja), strip(jb))
            if d:
                differences.append(f"{rel}: {d}")
        elif rel.suffix == ".csv" and "wall" in a.read_text().splitlines()[0]:
            continue  # a table of timings (results.csv carries wall times)
        elif a.read_bytes() != b.read_bytes():
            differences.append(f"{rel}: the bytes differ")
    for d in differences:
        print(d)
    print(f"same_bits: {compared} files compared, {len(differences)} difference(s)")
    return 1 if differences or compared == 0 else 0


if __name__ == "__main__":
    sys.exit(main())
