#!/usr/bin/env bash
# CTest wrapper of the browser tests (viewer_test.mjs). Exits 77, which CTest reports as
# SKIPPED (SKIP_RETURN_CODE), with the reason when node, the npm packages, the viewer bundle or
# Debian's chromium are missing: a machine without them still builds and tests the C++ part.
# Usage: run_viewer_test.sh VERTIPORT_BINARY NODE_MODULES_DIR VIEWER_JS SOURCE_DIR
set -euo pipefail
bin="$1" node_modules="$2" viewer="$3" source="$4"
chromium="${VP_CHROMIUM:-/usr/bin/chromium}"
skip() {
  echo "SKIPPED: $*"
  exit 77
}
command -v node >/dev/null || skip "node not found (scripts/install-deps.sh installs nodejs and npm)"
[ -f "$node_modules/puppeteer-core/package.json" ] || skip "puppeteer-core not in $node_modules (npm not found when the build ran?)"
[ -f "$viewer" ] || skip "viewer bundle $viewer not built"
[ -x "$chromium" ] || skip "$chromium not found (Debian package chromium, scripts/install-deps.sh)"
VP_BIN="$bin" VP_NODE_MODULES="$node_modules" VP_SOURCE_DIR="$source" VP_CHROMIUM="$chromium" \
  exec node "$(dirname "$0")/viewer_test.mjs"
