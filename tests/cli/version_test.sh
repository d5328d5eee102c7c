#!/usr/bin/env bash
# `vertiport --version`: exit 0 and one line "vertiport <project version> (<commit>[-dirty])",
# the commit a short git hash or "unknown" outside a git checkout; CITATION.cff states the same
# project version.
# Usage: version_test.sh <vertiport binary> <project version> <CITATION.cff>
set -uo pipefail
bin="$1" version="$2" citation="$3"
cited="$(sed -n 's/^version: *"\{0,1\}\([^"]*\)"\{0,1\} *$/\1/p' "$citation")"
[ "$cited" = "$version" ] || { echo "FAIL: $citation: version '$cited', CMakeLists.txt says '$version'"; exit 1; }
out="$("$bin" --version 2>&1)"
code=$?
[ "$code" -eq 0 ] || { echo "FAIL: exit $code: $out"; exit 1; }
[ "$(printf '%s\n' "$out" | wc -l)" -eq 1 ] || { echo "FAIL: not one line: $out"; exit 1; }
version_re="${version//./\\.}"
if [[ "$out" =~ ^vertiport\ ${version_re}\ \(([0-9a-f]{7,40}(-dirty)?|unknown)\)$ ]]; then
  echo "ok: $out"
else
  echo "FAIL: '$out' is not 'vertiport $version (<commit>[-dirty])'"
  exit 1
fi
