#!/usr/bin/env bash
# Builds the firmware, runs it on QEMU's micro:bit (Cortex-M0) with exact instruction
# counting, and exits 0 only if both images it sends (fixed point and soft-float f32) equal
# the host's renders of scenes/micro.toml byte for byte. Prints the figures:
#   flash=BYTES ram=BYTES instructions_per_pixel=N (fixed point; the f32 line follows).
# Then the same on a Cortex-M3 (QEMU mps2-an385) and a Cortex-M4F (mps2-an386, f32 in its
# FPU), which must match byte for byte too.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
root="$(cd "$here/../.." && pwd)"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT

echo "== host: the scene pack and the reference renders"
# $STRAHL names a strahl binary to use (CI passes the one its tests built); else it is built.
if [[ -n "${STRAHL:-}" ]]; then
  strahl="$STRAHL"
else
  (cd "$root" && cargo build --release -q -p strahl-host --bin strahl)
  strahl="$root/target/release/strahl"
fi
"$strahl" pack "$root/scenes/micro.toml" -o "$work/micro.strahl" 2>/dev/null
if ! cmp -s "$work/micro.strahl" "$here/micro.strahl"; then
  echo "examples/firmware/micro.strahl is stale: run"
  echo "  strahl pack scenes/micro.toml -o examples/firmware/micro.strahl"
  exit 1
fi
for p in fixed f32; do
  "$strahl" render "$root/scenes/micro.toml" --precision "$p" -o "$work/host-$p.rgba" --quiet
done

board() { # target machine label
  local target="$1" machine="$2" label="$3"
  local dir="$work/$machine"
  mkdir -p "$dir"
  echo "== $label: firmware for $target on QEMU $machine, -icount shift=0 (one instruction per virtual ns)"
  (cd "$here" && cargo build --release -q --target "$target") || return 1
  local elf="$here/target/$target/release/strahl-firmware"
  (cd "$dir" && timeout 600 qemu-system-arm -M "$machine" -nographic -monitor none \
    -semihosting-config enable=on,target=native -icount shift=0 -kernel "$elf") \
    >"$dir/out.txt" 2>&1 || { cat "$dir/out.txt"; echo "the firmware failed or timed out"; return 1; }
  cat "$dir/out.txt"
  python3 - "$elf" "$dir" "$machine" <<'PY' || return 1
import re, subprocess, sys
elf, work, machine = sys.argv[1], sys.argv[2], sys.argv[3]
out = open(f"{work}/out.txt").read()
sections = {}
for line in subprocess.run(["readelf", "-S", "-W", elf], capture_output=True, text=True).stdout.splitlines():
    m = re.match(r"\s*\[\s*\d+\]\s+(\S+)\s+\S+\s+([0-9a-f]+)\s+[0-9a-f]+\s+([0-9a-f]+)", line)
    if m:
        sections[m.group(1)] = (int(m.group(2), 16), int(m.group(3), 16))
size = lambda n: sections.get(n, (0, 0))[1]
flash = sum(size(n) for n in (".vector_table", ".text", ".rodata", ".data"))
static_ram = sum(size(n) for n in (".data", ".bss", ".uninit"))
cal = re.search(r"calibration instructions=(\d+) ticks=(\d+)", out)
per_tick = int(cal.group(1)) / int(cal.group(2))
figures = {}
for p in ("fixed", "f32"):
    m = re.search(rf"render {p} pixels=(\d+) ticks=(\d+) stack=(\d+)", out)
    pixels, ticks, stack = map(int, m.groups())
    depths = [int(b) for b in re.findall(rf"stack {p} depth=\d+ bytes=(\d+)", out)]
    per_level = [b - a for a, b in zip(depths, depths[1:])]
    figures[p] = (round(ticks * per_tick / pixels), stack, depths, per_level)
ram = static_ram + max(f[1] for f in figures.values())
print(f"calibration: {per_tick:g} instructions per SysTick tick")
for p, (ipp, stack, depths, per_level) in figures.items():
    print(f"{p}: stack {stack} bytes at the scene's depth; by depth {depths}; "
          f"per recursion level {per_level}")
print(f"flash={flash} ram={ram} instructions_per_pixel={figures['fixed'][0]}")
ratio = figures['f32'][0] / figures['fixed'][0]
fewer = f"fixed point needs {ratio:.2f}x fewer" if ratio >= 1 else f"f32 needs {1 / ratio:.2f}x fewer"
print(f"f32: instructions_per_pixel={figures['f32'][0]} ({fewer})")
if machine == "microbit":
    ok = flash <= 256 * 1024 and ram <= 16 * 1024
    print("fits the micro:bit (256 KB flash, 16 KB RAM):", "yes" if ok else "NO")
    sys.exit(0 if ok else 1)
PY
  local p
  for p in fixed f32; do
    if cmp -s "$dir/micro-$p.rgba" "$work/host-$p.rgba"; then
      echo "$label $p: the firmware's image equals the host's render byte for byte"
    else
      echo "$label $p: the firmware's image differs from the host's render"
      return 1
    fi
  done
}

# The two boards at once, each QEMU on a core of its own (-icount makes the counts exact
# whatever else runs); their builds take turns on the target folder's lock.
status=0
board thumbv6m-none-eabi microbit "Cortex-M0 (micro:bit)" >"$work/m0.log" 2>&1 &
m0=$!
# The Cortex-M3 beside it: hardware 32x32->64 multiply and divide help fixed point.
board thumbv7m-none-eabi mps2-an385 "Cortex-M3 (MPS2 AN385)" >"$work/m3.log" 2>&1 &
m3=$!
# The Cortex-M4F: f32 in its single-precision FPU (square roots still in software: core has
# no stable one without std).
board thumbv7em-none-eabihf mps2-an386 "Cortex-M4F (MPS2 AN386)" >"$work/m4.log" 2>&1 &
m4=$!
wait "$m0" || status=1
wait "$m3" || status=1
wait "$m4" || status=1
cat "$work/m0.log" "$work/m3.log" "$work/m4.log"
exit $status
