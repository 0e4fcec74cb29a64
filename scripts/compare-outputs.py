#!/usr/bin/env python3
"""Compares two folders written by scripts/shipped-outputs.sh, value for value.

Usage: scripts/compare-outputs.py BEFORE AFTER

Every file present in either folder must be present in both. What is compared:
* CSV: the same header and, cell by cell, the same value (numbers parsed and compared exactly,
  so only a change of formatting that keeps the value passes); where columns were added or
  removed, that is a difference, and the columns both have are still compared row by row;
* JSON: the same document, numbers compared exactly; `wall_time_s` (wall-clock time) is left out;
* candump logs: the same frames in the same order, timestamps compared relative to the first
  frame (the first one is the wall clock at start) to the microsecond;
* JUnit XML: the same text once the `time="..."` attributes (wall-clock) are left out;
* console text: the same text once the output folder's path and "in N s" durations are left out;
* anything else (PNG): the same bytes.
Exits 0 when everything matches, 1 with a list of differences otherwise.
"""
import json
import math
import re
import sys
from pathlib import Path


def num(cell):
    try:
        return float(cell)
    except ValueError:
        return cell


def same_value(a, b):
    if isinstance(a, float) and isinstance(b, float):
        return a == b or (math.isnan(a) and math.isnan(b))
    return a == b


def compare_csv(a, b):
    ra = a.read_text().splitlines()
    rb = b.read_text().splitlines()
    if len(ra) != len(rb):
        return f"{len(ra)} rows before, {len(rb)} after"
    ca, cb = ra[0].split(","), rb[0].split(",")
    common = [c for c in ca if c in cb]
    added = [c for c in cb if c not in ca]
    removed = [c for c in ca if c not in cb]
    ia = [ca.index(c) for c in common]
    ib = [cb.index(c) for c in common]
    for i, (la, lb) in enumerate(zip(ra[1:], rb[1:]), start=2):
        xa, xb = la.split(","), lb.split(",")
        if len(xa) != len(ca) or len(xb) != len(cb):
            return f"line {i}: {len(xa)} cells before, {len(xb)} after"
        for name, ja, jb in zip(common, ia, ib):
            if not same_value(num(xa[ja]), num(xb[jb])):
                return f"line {i}, column {name}: {xa[ja]} before, {xb[jb]} after"
    if added or removed or ia != ib:
        return (
            f"columns changed (added {added}, removed {removed}); "
            f"the {len(common)} common columns are equal in every row"
        )
    return None


def strip_wall(doc):
    if isinstance(doc, dict):
        return {k: strip_wall(v) for k, v in doc.items() if k != "wall_time_s"}
    if isinstance(doc, list):
        return [strip_wall(v) for v in doc]
    return doc


def first_json_difference(a, b, path="$"):
    if type(a) is not type(b):
        return f"{path}: {a!r} before, {b!r} after"
    if isinstance(a, dict):
        if a.keys() != b.keys():
            return f"{path}: keys {sorted(a.keys() ^ b.keys())} in one only"
        for k in a:
            d = first_json_difference(a[k], b[k], f"{path}.{k}")
            if d:
                return d
        return None
    if isinstance(a, list):
        if len(a) != len(b):
            return f"{path}: {len(a)} items before, {len(b)} after"
        for i, (x, y) in enumerate(zip(a, b)):
            d = first_json_difference(x, y, f"{path}[{i}]")
            if d:
                return d
        return None
    return None if same_value(a, b) else f"{path}: {a!r} before, {b!r} after"


def compare_json(a, b):
    return first_json_difference(strip_wall(json.loads(a.read_text())), strip_wall(json.loads(b.read_text())))


CANDUMP = re.compile(r"^\((\d+)\.(\d{6})\) (\S+) (\S+)$")


def candump_frames(p):
    frames = []
    for i, line in enumerate(p.read_text().splitlines(), start=1):
        m = CANDUMP.match(line)
        if not m:
            raise ValueError(f"{p}:{i}: not a candump line: {line!r}")
        frames.append((int(m[1]) * 1_000_000 + int(m[2]), m[3], m[4]))
    t0 = frames[0][0] if frames else 0
    return [(t - t0, iface, frame) for t, iface, frame in frames]


def compare_candump(a, b):
    fa, fb = candump_frames(a), candump_frames(b)
    if len(fa) != len(fb):
        return f"{len(fa)} frames before, {len(fb)} after"
    for i, (x, y) in enumerate(zip(fa, fb), start=1):
        if x != y:
            return f"frame {i}: {x} before, {y} after"
    return None


def compare_text(a, b, root_a, root_b):
    def norm(text, root):
        text = text.replace(str(root), "<OUT>")
        text = re.sub(r"\S*/([^/\s]+/files/)", r"<OUT>/\1", text)  # a copy of the folder
        text = re.sub(r" in \d+(\.\d+)? s\b", " in <T> s", text)
        return re.sub(r'time="[0-9.]+"', 'time="<T>"', text)

    ta, tb = norm(a.read_text(), root_a), norm(b.read_text(), root_b)
    if ta == tb:
        return None
    la, lb = ta.splitlines(), tb.splitlines()
    for i, (x, y) in enumerate(zip(la, lb), start=1):
        if x != y:
            return f"line {i}: {x!r} before, {y!r} after"
    return f"{len(la)} lines before, {len(lb)} after"


def compare(a, b, root_a, root_b):
    if a.suffix == ".csv":
        return compare_csv(a, b)
    if a.suffix == ".json":
        return compare_json(a, b)
    if a.suffix == ".log":
        return compare_candump(a, b)
    if a.suffix in (".txt", ".xml"):
        return compare_text(a, b, root_a, root_b)
    return None if a.read_bytes() == b.read_bytes() else "bytes differ"


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    root_a, root_b = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
    files_a = {p.relative_to(root_a) for p in root_a.rglob("*") if p.is_file()}
    files_b = {p.relative_to(root_b) for p in root_b.rglob("*") if p.is_file()}
    problems = [f"{p}: only before" for p in sorted(files_a - files_b)]
    problems += [f"{p}: only after" for p in sorted(files_b - files_a)]
    for rel in sorted(files_a & files_b):
        diff = compare(root_a / rel, root_b / rel, root_a, root_b)
        if diff:
            problems.append(f"{rel}: {diff}")
    for p in problems:
        print(p)
    print(f"compared {len(files_a & files_b)} files: {len(problems)} differences")
    sys.exit(1 if problems else 0)


if __name__ == "__main__":
    main()
