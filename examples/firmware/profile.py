#!/usr/bin/env python3
"""Instructions per function of the firmware under QEMU (the micro:bit's Cortex-M0 by default).

QEMU logs each translation block once as it translates it (`-d in_asm`: its instructions)
and each time it runs it (`-d exec`, with `nochain` so that chained blocks are logged too);
a function's count is the sum over its blocks of instructions times runs, exact like
`-icount`. The whole firmware run is counted (both precisions and the stack runs, about
1.5 G instructions: a few minutes).

Usage: examples/firmware/profile.py [ELF] [--machine M] [--top N]
  (ELF defaults to the thumbv6m release build `run.sh` makes; for the Cortex-M4F pass the
  thumbv7em-none-eabihf build and --machine mps2-an386)
"""
import argparse, collections, os, subprocess, sys

here = os.path.dirname(os.path.abspath(__file__))
ap = argparse.ArgumentParser()
ap.add_argument("elf", nargs="?",
                default=os.path.join(here, "target/thumbv6m-none-eabi/release/strahl-firmware"))
ap.add_argument("--machine", default="microbit")
ap.add_argument("--top", type=int, default=30)
args = ap.parse_args()
args.elf = os.path.abspath(args.elf)

qemu = subprocess.Popen(
    ["timeout", "1800", "qemu-system-arm", "-M", args.machine, "-nographic", "-monitor", "none",
     "-semihosting-config", "enable=on,target=native", "-icount", "shift=0",
     "-kernel", args.elf, "-d", "in_asm,exec,nochain", "-D", "/dev/stderr"],
    cwd=subprocess.run(["mktemp", "-d"], capture_output=True, text=True).stdout.strip(),
    stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, errors="replace")
length, symbol, runs = {}, {}, collections.Counter()
block, count, name = None, 0, "?"
for line in qemu.stderr:
    if line.startswith("Trace "):
        runs[int(line.split("[", 1)[1].split("/")[1], 16)] += 1
    elif line.startswith("IN:"):
        name, block, count = line[3:].strip() or "?", None, 0
    elif line.startswith("0x") and ":" in line:
        pc = int(line.split(":")[0], 16)
        if block is None:
            block = pc
            symbol[pc] = name
        count += 1
        length[block] = count
qemu.wait()
per = collections.Counter()
for pc, n in runs.items():
    per[symbol.get(pc, "?")] += n * length.get(pc, 0)
total = sum(per.values())
top = per.most_common(args.top)
try:  # binutils' c++filt reads Rust's legacy mangling; without it the names stay mangled
    names = subprocess.run(["c++filt"], input="\n".join(s for s, _ in top),
                           capture_output=True, text=True).stdout.splitlines()
except FileNotFoundError:
    names = []
if len(names) != len(top):
    names = [s for s, _ in top]
print(f"{total} instructions")
for (s, n), d in zip(top, names):
    print(f"{n:>12} {100 * n / max(total, 1):5.1f} %  {d[:110]}")
sys.exit(0 if total else 1)
