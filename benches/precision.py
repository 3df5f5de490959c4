#!/usr/bin/env python3
"""f32 and Q12.20 fixed point against f64, per scene: every scene in scenes/ and every scene
of benches/procedural.py (written to target/procedural first if missing; an animation's
first frame), rendered at 640x480, 1 sample per pixel, and compared with `strahl compare` (PSNR, and the share of
pixels off by more than 8/255).

The last two columns count the pixels fixed point renders more than 32/255 darker than f64
(in any channel), and of those the ones where f64 itself is steady: f64 is rendered again
with the eye moved by 4 fixed-point steps (4 * 2^-20 units) along each axis either way and
with the view turned by 2 steps of a unit direction (2^-19 radians) either way about two
axes, and a pixel whose f64 value moves by more than 32/255 under one of these is decided by
a detail finer than fixed point resolves (a silhouette or a shadow's edge that the ray
grazes). A steady pixel that fixed point renders darker is a fault of its own.

Needs: cargo build --release.
Usage: python3 benches/precision.py [--strahl target/release/strahl] [--size 640x480]
"""
import argparse
import glob
import math
import os
import re
import struct
import subprocess
import sys
import zlib


def compare(strahl, a, b):
    out = subprocess.run([strahl, 'compare', a, b], check=True, capture_output=True, text=True).stdout
    m = re.search(r'psnr ([\d.]+|inf) dB, max (\d+)/255, [\d.]+% > 1/255, ([\d.]+)% > 8/255', out)
    if not m:
        sys.exit(f'cannot read {out!r}')
    return m.group(1), m.group(3)


DARKER = 32
STEP = 2.0 ** -20


def render(strahl, path, precision, w, h, frame, out):
    subprocess.run([strahl, 'render', path, '--precision', precision, '--width', w, '--height', h,
                    '--spp', '1', '-o', out, '--quiet'] + frame, check=True, capture_output=True)
    return out[:-len('.rgba')] + '_0001.rgba' if frame else out


def write_png(rgba, w, h, out):
    """`rgba` (RGBA8 bytes, rows top down) as a PNG at `out`, for `strahl compare`."""
    rows = b''.join(b'\0' + rgba[y * w * 4:(y + 1) * w * 4] for y in range(h))
    chunk = lambda kind, data: (struct.pack('>I', len(data)) + kind + data
                                + struct.pack('>I', zlib.crc32(kind + data)))
    with open(out, 'wb') as f:
        f.write(b'\x89PNG\r\n\x1a\n' + chunk(b'IHDR', struct.pack('>IIBBBBB', w, h, 8, 6, 0, 0, 0))
                + chunk(b'IDAT', zlib.compress(rows)) + chunk(b'IEND', b''))
    return out


def over(reference, image, pixels, darker_only):
    """The pixels among `pixels` where `image` (RGBA8 bytes) differs from `reference` by more
    than DARKER in some channel: only where it is darker, with `darker_only`."""
    return {p for p in pixels if any(
        (reference[4 * p + c] - image[4 * p + c] if darker_only
         else abs(reference[4 * p + c] - image[4 * p + c])) > DARKER for c in range(3))}


def nudged(text, k):
    """The scene text with every camera's eye moved (k < 6) or its view turned (k >= 6)."""
    axis, sign = k // 2 if k < 6 else (k - 6) // 2, 1 if k % 2 == 0 else -1
    # The aim moves by the eye's distance times 2^-19 to turn the view by 2^-19 radians.
    vec = lambda key: [float(x) for x in re.search(key + r'\s*=\s*\[([^\]]*)\]', text).group(1).split(',')]
    reach = math.dist(vec('position'), vec('look_at'))
    out, camera = [], False
    for line in text.splitlines(keepends=True):
        if line.lstrip().startswith('['):
            camera = line.strip().lstrip('[').startswith('camera')
        m = re.match(r'(\s*(position|look_at)\s*=\s*)\[([^\]]*)\](.*)', line, re.S) if camera else None
        if m:
            v = [float(x) for x in m.group(3).split(',')]
            if k < 6:
                v[axis] += sign * 4 * STEP
            elif m.group(2) == 'look_at':
                v[axis] += sign * 2 * STEP * reach
            line = f'{m.group(1)}[{", ".join(repr(x) for x in v)}]{m.group(4)}'
        out.append(line)
    return ''.join(out)


def steady_darker(strahl, path, w, h, frame, out, f64, fixed):
    """Pixels fixed point renders darker than f64 (count) and of them those f64 holds steady."""
    darker = over(f64, fixed, range(len(f64) // 4), True)
    if not darker:
        return 0, 0
    unsteady = set()
    text = open(path).read()
    for k in range(10):
        # Next to the scene, so that its relative paths still resolve.
        nudge = os.path.join(os.path.dirname(path), f'.{os.path.basename(path)}.nudge{k}.toml')
        try:
            with open(nudge, 'w') as f:
                f.write(nudged(text, k))
            image = render(strahl, nudge, 'f64', w, h, frame, os.path.join(out, 'nudge.rgba'))
            unsteady |= over(f64, open(image, 'rb').read(), darker, False)
        finally:
            os.remove(nudge)
    return len(darker), len(darker) - len(unsteady)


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
    print(f'| scene | f32: PSNR (dB) | f32: > 8/255 | fixed: PSNR (dB) | fixed: > 8/255 '
          f'| fixed: > {DARKER}/255 darker | of them, f64 steady |')
    print('|---|---|---|---|---|---|---|')
    for path in scenes:
        name = os.path.splitext(os.path.basename(path))[0]
        if name.endswith('_ns'):
            continue
        # An animation is measured on its first frame, which goes to NAME_0001.png.
        animated = re.search(r'^\[animation\]', open(path).read(), re.M) is not None
        frame = ['--frame', '1'] if animated else []
        # Each precision rendered once, as raw bytes; PNGs of them for `strahl compare`.
        raw, images = {}, {}
        for p in ('f64', 'f32', 'fixed'):
            raw[p] = open(render(a.strahl, path, p, w, h, frame,
                                 os.path.join(a.out, f'{name}-{p}.rgba')), 'rb').read()
            images[p] = write_png(raw[p], int(w), int(h), os.path.join(a.out, f'{name}-{p}.png'))
        f32 = compare(a.strahl, images['f64'], images['f32'])
        fixed = compare(a.strahl, images['f64'], images['fixed'])
        darker, steady = steady_darker(a.strahl, path, w, h, frame, a.out, raw['f64'], raw['fixed'])
        print(f'| {name} | {f32[0]} | {f32[1]} % | {fixed[0]} | {fixed[1]} % | {darker} | {steady} |',
              flush=True)


if __name__ == '__main__':
    main()
