#!/usr/bin/env python3
"""Compares two bench outputs cell by cell: which cells of B differ from A's, and in which
columns, timing columns (wall time, throughput) and the schema version aside.

    scripts/diff-cells.py OLD/bench NEW/bench       # exit 0: identical, 1: cells differ

A cell is (controller, safety, axis, value); paired.csv rows are compared too.
"""
import csv
import os
import sys

TIMING = {"wall_time_s", "env_steps_per_s", "schema_version"}


def rows(path, key):
    with open(path, newline="") as f:
        return {tuple(r[k] for k in key): r for r in csv.DictReader(f)}


def compare(a_dir, b_dir, name, key):
    a = rows(os.path.join(a_dir, name), key)
    b = rows(os.path.join(b_dir, name), key)
    differ = 0
    for k in sorted(set(a) | set(b)):
        if k not in a or k not in b:
            print(f"{name}: {'/'.join(k)}: only in {'B' if k not in a else 'A'}")
            differ += 1
            continue
        cols = [c for c in a[k] if c not in TIMING and a[k][c] != b[k].get(c)]
        if cols:
            differ += 1
            print(f"{name}: {'/'.join(k)}: {', '.join(cols)}")
    print(f"{name}: {differ} of {len(a)} rows differ")
    return differ


def main():
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    a, b = sys.argv[1:]
    d = compare(a, b, "cells.csv", ["controller", "safety", "axis", "value"])
    d += compare(a, b, "paired.csv", ["axis", "value", "controller_a", "safety_a", "controller_b", "safety_b"])
    return 1 if d else 0


if __name__ == "__main__":
    sys.exit(main())
