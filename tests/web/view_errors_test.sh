#!/usr/bin/env bash
# `vertiport view` without a browser or node: bad input gives one `error:` line and exit 2 with no
# page written, and a page holds the data blocks and the bundle it was given (a stand-in bundle
# here, so this runs on machines without npm).
# Usage: view_errors_test.sh VERTIPORT_BINARY SOURCE_DIR
set -uo pipefail
bin="$1" source="$2"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
passed=0 failed=0
check() {  # check NAME CONDITION_EXIT_CODE DETAIL
  if [ "$2" -eq 0 ]; then passed=$((passed + 1)); echo "ok - $1"; else failed=$((failed + 1)); echo "not ok - $1: $3"; fi
}
expect_error() {  # expect_error NAME PATTERN ARGS...
  local name="$1" pattern="$2"
  shift 2
  local err status
  err="$("$bin" view "$@" 2>&1 >/dev/null)"
  status=$?
  [ "$status" -eq 2 ] && [ "$(printf '%s\n' "$err" | wc -l)" -eq 1 ] && [[ "$err" =~ ^error:\ .*$pattern ]] && [ ! -e "$work/page.html" ]
  check "$name" $? "exit $status, stderr: $err"
}

echo 'document.title = "stand-in";' > "$work/viewer.js"
"$bin" run --scenario "$source/data/scenarios/paper.yaml" --controller straight --episodes 2 --seed 1 \
  --out "$work/run" --record > /dev/null || { echo "not ok - vertiport run failed"; exit 1; }

expect_error "missing bundle" "--viewer" "$work/run" --out "$work/page.html" --viewer "$work/none.js"
expect_error "directory without summary.json" "summary.json: cannot open" "$work/nothing" --out "$work/page.html" --viewer "$work/viewer.js"
expect_error "output directory missing" "--out" "$work/run" --out "$work/no/page.html" --viewer "$work/viewer.js"
expect_error "bad --replays" "--replays" "$work/run" --out "$work/page.html" --viewer "$work/viewer.js" --replays 1,x
expect_error "episode not recorded" "--replays: episode 7" "$work/run" --out "$work/page.html" --viewer "$work/viewer.js" --replays 7
printf 'document.write("</script>");\n' > "$work/bad.js"
expect_error "bundle that would end its script block" "</script" "$work/run" --out "$work/page.html" --viewer "$work/bad.js"
cp -r "$work/run" "$work/broken"
echo '{"t": 0, "uavs": [' >> "$work/broken/trajectories/episode_0001.jsonl"
expect_error "malformed JSONL names file and line" "episode_0001.jsonl: line [0-9]+: malformed JSON" "$work/broken" --out "$work/page.html" --viewer "$work/viewer.js" --replays all
cp -r "$work/run" "$work/badsafety"
sed -i '3s/"uavs":\[{"a":/"uavs":[{"safety":{"path":"ipopt","fallback":1,"a_nominal":[0,0,0]},"a":/' "$work/badsafety/trajectories/episode_0000.jsonl"
expect_error "malformed safety record names file, line and field" "episode_0000.jsonl: line 3: uavs\\[0\\]\\.safety: expected" "$work/badsafety" --out "$work/page.html" --viewer "$work/viewer.js" --replays all

# summary.json versions: 2 (as written), 1 (without the field) are read, a newer one refused.
grep -q '"schema_version": 2' "$work/run/summary.json"
check "run writes summary.json schema_version 2" $? "$(grep schema_version "$work/run/summary.json")"
cp -r "$work/run" "$work/v1" && sed -i '/"schema_version"/d' "$work/v1/summary.json"
out="$("$bin" view "$work/v1" --out "$work/v1.html" --viewer "$work/viewer.js" 2>&1)"
check "a version-1 summary.json is read" $? "$out"
cp -r "$work/run" "$work/v3" && sed -i 's/"schema_version": 2/"schema_version": 3/' "$work/v3/summary.json"
expect_error "a newer summary.json is refused" "v3/summary.json: schema_version: value 3 is not supported \(this build reads 1-2\)$" "$work/v3" --out "$work/page.html" --viewer "$work/viewer.js"

# A page: both episodes embedded, the stand-in bundle inlined, nothing left out.
out="$("$bin" view "$work/run" --out "$work/page.html" --viewer "$work/viewer.js" --replays all)"
grep -q 'id="vp-data"' "$work/page.html" && [ "$(grep -c 'class="vp-episode"' "$work/page.html")" -eq 2 ] &&
  grep -q 'document.title = "stand-in";' "$work/page.html" && [[ "$out" == *"2 episode replays embedded"* ]]
check "page with two embedded episodes and the bundle" $? "$out"
# A budget too small for any episode: the page is still written, the left-out ones are named.
out="$("$bin" view "$work/run" --out "$work/small.html" --viewer "$work/viewer.js" --replays all --max-replay-mb 0.01)"
[[ "$out" == *"0 episode replays embedded"* && "$out" == *"2 recorded episode replays left out"*"0:0 0:1"* ]] &&
  grep -q '"left_out":\["0:0","0:1"\]' "$work/small.html"
check "size budget leaves episodes out and says so" $? "$out"

echo "$passed passed, $failed failed"
[ "$failed" -eq 0 ]
