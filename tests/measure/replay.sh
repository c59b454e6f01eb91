#!/usr/bin/env bash
# Measures what a 10-minute episode costs the server and how fast its replay opens:
#   - starts `pirate serve` (release build) with the fixture scenarios, in a scratch data dir;
#   - runs naive-drive on `long-bend` (wedged in the bend until the 12,000-step limit: 10
#     minutes of simulated time) at $SPEED x real time (16 by default; SPEED=1 takes the 10
#     minutes), sampling the server's resident memory (VmRSS) every 2 s until the episode ends;
#   - then fetches what the replay page fetches to open it (info, scene, the 2000-row series
#     and the first 200-frame chunk, at once), and a chunk from the middle, timing each;
#   - and, with node and Chromium (tests/browser's npm packages), opens the replay in the page
#     (tests/measure/open-replay.mjs) and prints how long it took to show its first frame.
# Usage: [SPEED=1] tests/measure/replay.sh   (from the repository root; needs curl and python3)
set -euo pipefail
target=${CARGO_TARGET_DIR:-target}
pirate="$target/release/pirate"
[ -x "$pirate" ] || { echo "build first: cargo build --release -p pirate-server"; exit 2; }
scratch=$(mktemp -d)
port=${PORT:-18089}
base="http://127.0.0.1:$port"
"$pirate" serve --addr "127.0.0.1:$port" --db "$scratch/study.sqlite" \
  --recordings "$scratch/recordings" --scenarios tests/fixtures/scenarios >"$scratch/server.log" 2>&1 &
server=$!
trap 'kill $server 2>/dev/null; rm -rf "$scratch"' EXIT
for _ in $(seq 100); do curl -sf "$base/api/health" >/dev/null && break; sleep 0.2; done
rss() { awk '/VmRSS/ {print $2}' "/proc/$server/status"; }
echo "server RSS before the session: $(rss) kB"
id=$(curl -sf -X POST "$base/api/sessions" -H 'Content-Type: application/json' \
  -d "{\"scenario\": \"long-bend\", \"controller\": \"naive-drive\", \"speed\": ${SPEED:-16}}" |
  python3 -c 'import json,sys; print(json.load(sys.stdin)["id"])')
start=$(date +%s.%N)
peak=0
while :; do
  info=$(curl -sf "$base/api/sessions/$id")
  steps=$(echo "$info" | python3 -c 'import json,sys; print(json.load(sys.stdin)["steps"])')
  status=$(echo "$info" | python3 -c 'import json,sys; print(json.load(sys.stdin)["status"])')
  now=$(rss); [ "$now" -gt "$peak" ] && peak=$now
  printf 'steps %5d  RSS %6d kB\n' "$steps" "$now"
  [ "$status" = ended ] && break
  sleep 2
done
wall=$(python3 -c "import time; print(f'{time.time() - $start:.1f}')")
replay="$id-e1"
echo "episode: $steps steps in $wall s wall; server RSS peak $peak kB, after $(rss) kB"
du -sh "$scratch/recordings/$replay"/* | sed 's/^/  /'
fetch() { curl -s -o /dev/null -w '%{time_total} s %{size_download} bytes' "$base$1"; }
t0=$(date +%s.%N)
fetches=()
for path in "/api/replays/$replay" "/api/replays/$replay/scene" \
  "/api/replays/$replay/series?points=2000" "/api/replays/$replay/frames?from=0&count=200"; do
  (echo "  $path: $(fetch "$path")") &
  fetches+=($!)
done
wait "${fetches[@]}"
t1=$(date +%s.%N)
echo "replay open (the four requests at once): $(python3 -c "print(f'{$t1 - $t0:.3f}')") s"
echo "  a chunk in the middle: $(fetch "/api/replays/$replay/frames?from=6000&count=200")"
if command -v node >/dev/null && [ -d tests/browser/node_modules/playwright-core ]; then
  PIRATE_CHROMIUM=${PIRATE_CHROMIUM:-$(command -v chromium || echo /usr/bin/chromium)} \
    node tests/measure/open-replay.mjs "$base" "$replay"
fi
