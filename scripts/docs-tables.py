#!/usr/bin/env python3
"""The parameter tables of docs/ are generated: each block

    <!-- BEGIN GENERATED: vertiport params --markdown TABLE -->
    ...
    <!-- END GENERATED -->

holds what `vertiport params --markdown TABLE` prints. `--write` refreshes every block from the
binary; `--check` (the test docs_param_tables) exits 1 naming each stale block.

    scripts/docs-tables.py --bin build/apps/vertiport --write
"""
import argparse
import pathlib
import re
import subprocess
import sys

BLOCK = re.compile(
    r"(<!-- BEGIN GENERATED: vertiport params --markdown (?P<table>[a-z_]+) -->\n)(?P<body>.*?)(<!-- END GENERATED -->)",
    re.S)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default="build/apps/vertiport", help="the vertiport binary")
    ap.add_argument("--root", default=pathlib.Path(__file__).resolve().parent.parent, type=pathlib.Path)
    mode = ap.add_mutually_exclusive_group(required=True)
    mode.add_argument("--check", action="store_true")
    mode.add_argument("--write", action="store_true")
    args = ap.parse_args()

    cache = {}

    def table(name):
        if name not in cache:
            out = subprocess.run([args.bin, "params", "--markdown", name], capture_output=True, text=True)
            if out.returncode != 0:
                sys.exit(f"{args.bin} params --markdown {name}: exit {out.returncode}: {out.stderr.strip()}")
            cache[name] = out.stdout
        return cache[name]

    stale, blocks = [], 0
    for path in sorted([args.root / "README.md", *(args.root / "docs").rglob("*.md")]):
        if not path.is_file():
            continue
        text = path.read_text()

        def refresh(m):
            nonlocal blocks
            blocks += 1
            want = table(m.group("table"))
            if m.group("body") != want:
                stale.append(f"{path.relative_to(args.root)}: table {m.group('table')}")
            return m.group(1) + want + m.group(4)

        new = BLOCK.sub(refresh, text)
        if args.write and new != text:
            path.write_text(new)
    if args.check and stale:
        print("stale parameter tables (run scripts/docs-tables.py --write):\n  " + "\n  ".join(stale))
        return 1
    print(f"{blocks} generated tables, {len(stale)} {'rewritten' if args.write else 'stale'}")
    return 0 if blocks > 0 else 1


if __name__ == "__main__":
    sys.exit(main())
