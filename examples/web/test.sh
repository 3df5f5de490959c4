#!/usr/bin/env bash
# Builds the wasm kernel, renders the showcase in headless Chromium at f32 and fixed point,
# and exits 0 only if the canvas pixels equal the host's render byte for byte.
# Options come from the environment: WIDTH, HEIGHT, SAMPLES (per axis), CHROMIUM.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
WIDTH="${WIDTH:-320}"
HEIGHT="${HEIGHT:-240}"
SAMPLES="${SAMPLES:-2}"
CHROMIUM="${CHROMIUM:-chromium}"
build="$here/build"
mkdir -p "$build"
work="$(mktemp -d)"
cleanup() {
  [[ -n "${chrome_pid:-}" ]] && kill "$chrome_pid" 2>/dev/null || true
  [[ -n "${server_pid:-}" ]] && kill "$server_pid" 2>/dev/null || true
  rm -rf "$work"
}
trap cleanup EXIT

echo "== wasm modules (one per precision)"
for p in f32 fixed; do
  (cd "$here/wasm" && cargo build --release -q --no-default-features --features "$p")
  # Binaryen's size pass (semantics kept: no fast-math flags) takes the modules under the
  # budget; the features named are those rustc's wasm32 target already emits.
  wasm-opt -Oz --enable-bulk-memory --enable-sign-ext --enable-mutable-globals \
    --enable-nontrapping-float-to-int \
    "$here/wasm/target/wasm32-unknown-unknown/release/strahl_wasm.wasm" -o "$build/strahl-$p.wasm"
  size=$(stat -c %s "$build/strahl-$p.wasm")
  echo "strahl-$p.wasm: $size bytes"
  # The embedding target: each module within 64 KiB.
  if (( size > 65536 )); then
    echo "strahl-$p.wasm is $size bytes, over 64 KiB (65536)" >&2
    exit 1
  fi
done

echo "== host: scene pack and reference renders"
# $STRAHL names a strahl binary to use (CI passes the one its tests built); else it is built.
if [[ -n "${STRAHL:-}" ]]; then
  strahl="$STRAHL"
else
  (cd "$root" && cargo build --release -q -p strahl-host --bin strahl)
  strahl="$root/target/release/strahl"
fi
"$strahl" pack -o "$build/showcase.strahl"
for p in f32 fixed; do
  # One thread, for a native time beside the page's (render time only, as in the page).
  "$strahl" render -o "$work/host-$p.rgba" --precision "$p" --width "$WIDTH" --height "$HEIGHT" \
    --spp $((SAMPLES * SAMPLES)) --threads 1 --quiet --stats-json "$work/host-$p.json"
  python3 -c "import json,sys; print('host $p, 1 thread: %.1f ms' % (1000 * json.load(open(sys.argv[1]))['render_seconds']))" "$work/host-$p.json"
done

echo "== page in headless Chromium"
python3 "$here/serve.py" "$here" "$work" "$work/port" &
server_pid=$!
for _ in $(seq 100); do [[ -s "$work/port" ]] && break; sleep 0.1; done
port="$(cat "$work/port")"
status=0
for p in f32 fixed; do
  url="http://127.0.0.1:$port/index.html?test=1&precision=$p&width=$WIDTH&height=$HEIGHT&samples=$SAMPLES"
  "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-quic --no-first-run --disable-component-update --disable-sync \
    --user-data-dir="$work/profile-$p" "$url" >"$work/chromium-$p.log" 2>&1 &
  chrome_pid=$!
  for _ in $(seq 1200); do [[ -f "$work/$p.json" ]] && break; sleep 0.1; done
  kill "$chrome_pid" 2>/dev/null || true
  wait "$chrome_pid" 2>/dev/null || true
  chrome_pid=""
  if [[ ! -f "$work/$p.json" ]]; then
    echo "$p: the page sent no result within 120 s; Chromium said:"
    tail -20 "$work/chromium-$p.log"
    status=1
    continue
  fi
  meta="$(cat "$work/$p.json")"
  if cmp -s "$work/$p.rgba" "$work/host-$p.rgba"; then
    echo "$p: ${WIDTH}x${HEIGHT}, $((SAMPLES * SAMPLES)) spp: canvas equals the host's render byte for byte ($meta)"
  else
    echo "$p: canvas differs from the host's render ($meta)"
    cmp "$work/$p.rgba" "$work/host-$p.rgba" | head -3 || true
    status=1
  fi
done
exit $status
