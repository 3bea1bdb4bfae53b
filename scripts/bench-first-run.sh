#!/usr/bin/env bash
# Times `npm start`'s first run as a new user's machine has it (issue 20): a fresh clone of this
# repository, an empty CARGO_HOME (no crates downloaded, no wasm-bindgen) and an empty npm cache, with
# only rustup's cargo and rustc on PATH (an older ~/.cargo/bin with wasm tools is taken off PATH).
# Prints the seconds until Vite printed its address, then the page's HTTP status; the set-up's own
# lines (each step's time) are in WORK/start.log, the load average every 30 s in WORK/load.log.
#   usage: scripts/bench-first-run.sh [WORK]     (WORK defaults to a new folder under /tmp; it is emptied)
set -euo pipefail
repo=$(cd "$(dirname "$0")/.." && pwd)
work=${1:-$(mktemp -d /tmp/gt-first-run-XXXXXX)}
rm -rf "$work" && mkdir -p "$work"
git clone -q "$repo" "$work/clone"
export CARGO_HOME="$work/cargo-home" npm_config_cache="$work/npm-cache"
mkdir -p "$CARGO_HOME" "$npm_config_cache" "$work/rust-only"
for tool in cargo rustc rustup rustdoc; do
  found=$(command -v "$tool") || { echo "bench-first-run: $tool not on PATH (install Rust with rustup)" >&2; exit 2; }
  ln -s "$found" "$work/rust-only/$tool"
done
old_bin=$(dirname "$(command -v cargo)")
PATH="$CARGO_HOME/bin:$work/rust-only:$(tr : '\n' <<<"$PATH" | grep -vx "$old_bin" | paste -sd:)"
export PATH
if command -v wasm-bindgen >/dev/null; then echo "bench-first-run: wasm-bindgen still on PATH ($(command -v wasm-bindgen)); take it off first" >&2; exit 2; fi
cd "$work/clone"
uptime >"$work/load.log"
(while sleep 30; do uptime >>"$work/load.log"; done) &
loadavg=$!
start=$(date +%s.%N)
npm start >"$work/start.log" 2>&1 &
npm_pid=$!
trap 'kill $loadavg 2>/dev/null; pkill -P $npm_pid 2>/dev/null; kill $npm_pid 2>/dev/null' EXIT
until grep -q 'Local:' "$work/start.log"; do
  kill -0 $npm_pid 2>/dev/null || { echo "bench-first-run: npm start ended before serving; see $work/start.log" >&2; exit 1; }
  sleep 1
done
end=$(date +%s.%N)
echo "npm start served after $(echo "$end - $start" | bc) s (set-up lines: $work/start.log; load: $work/load.log)"
url=$(grep -o 'http://localhost:[0-9]*/[^ ]*' "$work/start.log" | head -1)
sleep 2
echo "page: HTTP $(curl -s -o /dev/null -w '%{http_code}' "$url")"
