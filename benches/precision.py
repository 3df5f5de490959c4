#!/usr/bin/env python3
"""f32 and Q12.20 fixed point against f64, per scene: every scene in scenes/ and every scene
of benches/procedural.py (written to target/procedural first if missing; an animation's
first frame), rendered at 640x480, 1 sample per pixel, and compared with `strahl compare` (PSNR, and the share of
pixels off by more than 8/255).

Needs: cargo build --release.
Usage: python3 benches/precision.py [--strahl target/release/strahl] [--size 640x480]
"""
import argparse
import glob
import os
import re
import subprocess
import sys


def compare(strahl, a, b):
    out = subprocess.run([strahl, 'compare', a, b], check=True, capture_output=True, text=True).stdout
    m = re.search(r'psnr ([\d.]+|inf) dB, max (\d+)/255, [\d.]+% > 1/255, ([\d.]+)% > 8/255', out)
    if not m:
        sys.exit(f'cannot read {out!r}')
    return m.group(1), m.group(3)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--strahl', default='target/release/strahl')
    ap.add_argument('--size', default='640x480')
    ap.add_argument('--out', default='target/precision')
    a = ap.parse_args()
    w, h = a.size.split('x')
    os.makedirs(a.out, exist_ok=True)
    if not glob.glob('target/procedural/*.toml'):
        subprocess.run([sys.executable, 'benches/procedural.py'], check=True, capture_output=True)
    scenes = sorted(glob.glob('scenes/*.toml')) + sorted(glob.glob('target/procedural/*.toml'))
    print(f'| scene | f32: PSNR (dB) | f32: > 8/255 | fixed: PSNR (dB) | fixed: > 8/255 |')
    print('|---|---|---|---|---|')
    for path in scenes:
        name = os.path.splitext(os.path.basename(path))[0]
        if name.endswith('_ns'):
            continue
        # An animation is measured on its first frame, which goes to NAME_0001.png.
        animated = re.search(r'^\[animation\]', open(path).read(), re.M) is not None
        frame = ['--frame', '1'] if animated else []
        images = {}
        for p in ('f64', 'f32', 'fixed'):
            out = os.path.join(a.out, f'{name}-{p}.png')
            subprocess.run([a.strahl, 'render', path, '--precision', p, '--width', w, '--height', h,
                            '--spp', '1', '-o', out, '--quiet'] + frame, check=True, capture_output=True)
            images[p] = out[:-len('.png')] + '_0001.png' if animated else out
        f32 = compare(a.strahl, images['f64'], images['f32'])
        fixed = compare(a.strahl, images['f64'], images['fixed'])
        print(f'| {name} | {f32[0]} | {f32[1]} % | {fixed[0]} | {fixed[1]} % |', flush=True)


if __name__ == '__main__':
    main()
