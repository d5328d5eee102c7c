#!/usr/bin/env bash
# Refreshes the committed results snapshot docs/results/ from a finished main job's ${VP_OUT:-out}/
# (the main job itself never writes tracked files): the Table II rows, the bench cells and paired
# tests, the figures, and SOURCE.md naming the commit, date, machine and command that made them
# (out/manifest.txt, written by scripts/run-main.sh). Review the diff, then commit it.
# Usage: scripts/refresh-results.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out="${VP_OUT:-out}"
dest=docs/results
for f in manifest.txt bench/cells.csv bench/paired.csv bench/head_to_head.md; do
  [ -f "$out/$f" ] || { echo "refresh-results: $out/$f missing (run scripts/run-main.sh first)" >&2; exit 2; }
done
if grep -q '^episodes: ' "$out/manifest.txt" && ! grep -q '^episodes: 100$' "$out/manifest.txt"; then
  echo "refresh-results: $out/ is a quick run ($(grep '^episodes: ' "$out/manifest.txt")); the snapshot holds full runs only" >&2
  exit 2
fi
mkdir -p "$dest/figures"
cp "$out/bench/cells.csv" "$out/bench/paired.csv" "$dest/"
cp "$out/bench/head_to_head.md" "$dest/head_to_head.md"
rm -f "$dest"/figures/*.png
cp "$out"/bench/figures/*.png "$dest/figures/"
{
  echo "# Where these results come from"
  echo
  echo "Written by \`scripts/refresh-results.sh\` from the main job's output; every file beside this one"
  echo "is a copy of what that run wrote (\`out/bench/\`)."
  echo
  echo '```'
  cat "$out/manifest.txt"
  echo '```'
} >"$dest/SOURCE.md"
echo "refresh-results: $dest/ from $out/ ($(grep '^commit: ' "$out/manifest.txt"))"
