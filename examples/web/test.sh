#!/usr/bin/env bash
# Builds the wasm kernel (f32 with and without wasm SIMD, and fixed point), renders the
# showcase in headless Chromium with each module, and exits 0 only if every canvas equals the
# host's render byte for byte. Prints each module's size and kernel time beside the host's
# one-thread time. Options come from the environment: WIDTH, HEIGHT, SAMPLES (per axis),
# REPEAT (renders per module, median times), CHROMIUM.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
WIDTH="${WIDTH:-320}"
HEIGHT="${HEIGHT:-240}"
SAMPLES="${SAMPLES:-2}"
REPEAT="${REPEAT:-3}"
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

echo "== wasm modules (f32, f32 with wasm SIMD, fixed point)"
for m in f32 f32-simd fixed; do
  p="${m%-simd}"
  flags=()
  target="$here/wasm/target"
  if [[ "$m" == *-simd ]]; then
    # RUSTFLAGS replaces the crate's .cargo/config.toml flags, so the stack size is repeated.
    flags=(env RUSTFLAGS="-C target-feature=+simd128 -C link-arg=-zstack-size=4194304")
    target="$here/wasm/target/simd"
  fi
  (cd "$here/wasm" && "${flags[@]}" cargo build --release -q --no-default-features \
    --features "$p" --target-dir "$target")
  # Binaryen's size pass (semantics kept: no fast-math flags) takes the modules under the
  # budget; the features named are those rustc's wasm32 target already emits.
  wasm-opt -Oz --enable-bulk-memory --enable-sign-ext --enable-mutable-globals \
    --enable-nontrapping-float-to-int --enable-simd \
    "$target/wasm32-unknown-unknown/release/strahl_wasm.wasm" -o "$build/strahl-$m.wasm"
  size=$(stat -c %s "$build/strahl-$m.wasm")
  echo "strahl-$m.wasm: $size bytes"
  # The embedding target: each module within 64 KiB.
  if (( size > 65536 )); then
    echo "strahl-$m.wasm is $size bytes, over 64 KiB (65536)" >&2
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
  # One thread, for a native time beside the page's (render time only, as in the page; the
  # median of REPEAT renders).
  for i in $(seq "$REPEAT"); do
    "$strahl" render -o "$work/host-$p.rgba" --precision "$p" --width "$WIDTH" --height "$HEIGHT" \
      --spp $((SAMPLES * SAMPLES)) --threads 1 --quiet --stats-json "$work/host-$p-$i.json"
  done
  python3 - "$work/host-$p.json" "$work"/host-"$p"-*.json <<'PY'
import json, statistics, sys
s = statistics.median(json.load(open(f))['render_seconds'] for f in sys.argv[2:])
json.dump({'render_seconds': s}, open(sys.argv[1], 'w'))
print('host %s, 1 thread: %.1f ms' % (sys.argv[1].split('host-')[-1][:-5], 1000 * s))
PY
done

echo "== page in headless Chromium"
python3 "$here/serve.py" "$here" "$work" "$work/port" &
server_pid=$!
for _ in $(seq 100); do [[ -s "$work/port" ]] && break; sleep 0.1; done
port="$(cat "$work/port")"
status=0
for m in f32-simd f32 fixed; do
  p="${m%-simd}"
  simd=$([[ "$m" == *-simd ]] && echo 1 || echo 0)
  url="http://127.0.0.1:$port/index.html?test=1&precision=$p&simd=$simd&width=$WIDTH&height=$HEIGHT&samples=$SAMPLES&repeat=$REPEAT"
  "$CHROMIUM" --headless --no-sandbox --disable-gpu --disable-background-networking \
    --disable-quic --no-first-run --disable-component-update --disable-sync \
    --user-data-dir="$work/profile-$m" "$url" >"$work/chromium-$m.log" 2>&1 &
  chrome_pid=$!
  for _ in $(seq 1200); do [[ -f "$work/$m.json" ]] && break; sleep 0.1; done
  kill "$chrome_pid" 2>/dev/null || true
  wait "$chrome_pid" 2>/dev/null || true
  chrome_pid=""
  if [[ ! -f "$work/$m.json" ]]; then
    echo "$m: the page sent no result within 120 s; Chromium said:"
    tail -20 "$work/chromium-$m.log"
    status=1
    continue
  fi
  meta="$(cat "$work/$m.json")"
  ratio="$(python3 -c "import json,sys; page=json.load(open(sys.argv[1]))['kernel_ms']; host=1000*json.load(open(sys.argv[2]))['render_seconds']; print('%.2fx the host' % (page/host))" "$work/$m.json" "$work/host-$p.json")"
  if cmp -s "$work/$m.rgba" "$work/host-$p.rgba"; then
    echo "$m: ${WIDTH}x${HEIGHT}, $((SAMPLES * SAMPLES)) spp: canvas equals the host's render byte for byte ($meta; $ratio, median of $REPEAT)"
  else
    echo "$m: canvas differs from the host's render ($meta)"
    cmp "$work/$m.rgba" "$work/host-$p.rgba" | head -3 || true
    status=1
  fi
done
exit $status
