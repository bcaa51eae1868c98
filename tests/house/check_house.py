#!/usr/bin/env python3
"""The house rules of issue 24, checked on the source tree (DEVELOPERS.md, "Where things go").

1. No source file (C++, Python, shell) over 600 lines.
2. No library function over 80 lines unless the comment just above it says why, with the words
   "long on purpose" (tests are exempt: a GoogleTest body reads as one scenario).
   Function lengths come from pmccabe (Debian's pmccabe), which does not read C++17's nested
   namespace definitions, so `namespace a::b {` is given to it as `namespace a_b {` (same lines).
3. Includes run one way: compare/ (the comparison) includes none of compare/studies/,
   compare/report/ or compare/cli/; compare/report/ none of studies/ or cli/; compare/studies/
   not cli/; and nothing outside compare/cli/ includes compare/cli/ (tests excepted: they call
   the commands as library functions).
4. Within compare/, only compare/cli/ writes to the terminal (std::cout, std::cerr, printf).

Prints one line per breach, naming the file and line, and exits 1 if there is any.
Usage: check_house.py [SOURCE_DIR]
"""
import pathlib
import re
import subprocess
import sys

MAX_FILE_LINES = 600
MAX_FUNCTION_LINES = 80
REASON = "long on purpose"
LIBRARY_DIRS = ["cases", "dem", "fem_reference", "compare"]
ALL_DIRS = LIBRARY_DIRS + ["tests"]
SUFFIXES = {".cc", ".h", ".py", ".sh"}
# (folder, folders it may not include): the direction of issue 24, item 1.
FORBIDDEN = [
    ("compare", ["compare/studies/", "compare/report/", "compare/cli/"]),
    ("compare/report", ["compare/studies/", "compare/cli/"]),
    ("compare/studies", ["compare/cli/"]),
    ("cases", ["dem/", "fem_reference/", "compare/"]),
    ("dem", ["fem_reference/", "compare/"]),
    ("fem_reference", ["dem/", "compare/"]),
]
NESTED_NAMESPACE = re.compile(r"^(\s*namespace\s+)([A-Za-z_][A-Za-z_0-9]*(?:::[A-Za-z_][A-Za-z_0-9]*)+)(\s*\{)")
INCLUDE = re.compile(r'^\s*#\s*include\s+"([^"]+)"')
TERMINAL = re.compile(r"std::cout|std::cerr|\bprintf\s*\(|\bputs\s*\(")


def sources(root, dirs):
    for d in dirs:
        for p in sorted((root / d).rglob("*")):
            if p.is_file() and p.suffix in SUFFIXES and "/build" not in str(p.relative_to(root)):
                yield p


def folder_of(rel):
    parts = pathlib.PurePosixPath(rel).parts
    if parts[0] == "compare" and len(parts) > 2:
        return "compare/" + parts[1]
    return parts[0]


def check_file_lengths(root, breaches):
    for p in sources(root, ALL_DIRS):
        n = len(p.read_text(errors="replace").splitlines())
        if n > MAX_FILE_LINES:
            breaches.append(f"{p.relative_to(root)}: {n} lines (the limit is {MAX_FILE_LINES})")


def function_lengths(text):
    """(first line, length, name) of every function pmccabe finds in a C++ file's text."""
    fed = "\n".join(NESTED_NAMESPACE.sub(lambda m: m.group(1) + m.group(2).replace("::", "_") + m.group(3), line)
                    for line in text.splitlines()) + "\n"
    out = subprocess.run(["pmccabe"], input=fed, capture_output=True, text=True, check=True).stdout
    for line in out.splitlines():
        fields = line.split("\t")
        if len(fields) >= 6:
            yield int(fields[3]), int(fields[4]), fields[5].split(": ", 1)[-1]


def check_function_lengths(root, breaches):
    for p in sources(root, LIBRARY_DIRS):
        if p.suffix not in {".cc", ".h"}:
            continue
        text = p.read_text(errors="replace")
        lines = text.splitlines()
        for first, length, name in function_lengths(text):
            if length <= MAX_FUNCTION_LINES:
                continue
            above = "\n".join(lines[max(0, first - 8):first]).lower()
            if REASON not in above:
                breaches.append(f"{p.relative_to(root)}:{first}: {name} is {length} lines (the limit is "
                                f"{MAX_FUNCTION_LINES} without a '{REASON}' comment above it)")


def check_includes(root, breaches):
    for p in sources(root, LIBRARY_DIRS):
        if p.suffix not in {".cc", ".h"}:
            continue
        rel = str(p.relative_to(root))
        folder = folder_of(rel)
        lines = p.read_text(errors="replace").splitlines()
        for i, line in enumerate(lines, 1):
            m = INCLUDE.match(line)
            if not m:
                continue
            target = m.group(1)
            for src, banned in FORBIDDEN:
                if folder == src and any(target.startswith(b) for b in banned):
                    breaches.append(f"{rel}:{i}: includes {target}, which {src}/ may not include")
            if folder not in ("compare", "compare/report", "compare/studies", "compare/cli") \
                    and target.startswith("compare/cli/"):
                breaches.append(f"{rel}:{i}: includes {target}; only compare/cli/ may")
        if folder.startswith("compare") and folder != "compare/cli":
            for i, line in enumerate(lines, 1):
                code = line.split("//", 1)[0]
                if TERMINAL.search(code):
                    breaches.append(f"{rel}:{i}: writes to the terminal; within compare/ only compare/cli/ may")


def main():
    root = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else pathlib.Path(__file__).resolve().parents[2])
    breaches = []
    check_file_lengths(root, breaches)
    check_function_lengths(root, breaches)
    check_includes(root, breaches)
    for b in breaches:
        print(b)
    print(f"check_house: {len(breaches)} breach(es) of the house rules (DEVELOPERS.md, 'Where things go')")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
