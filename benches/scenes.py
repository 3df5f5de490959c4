#!/usr/bin/env python3
"""Render time of every scene in scenes/ at its default size on 1 and 2 threads (median of
--runs), and, in the same run, POV-Ray's trace time for the scenes it has (whitted, bunny).

Usage: python3 benches/scenes.py [--runs 5] [--precision f32] [--no-povray]
Needs `cargo build --release` first; POV-Ray from `apt-get install povray` for the peer rows.
"""
import argparse, json, os, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
STRAHL = os.path.join(ROOT, 'target', 'release', 'strahl')
PEERS = os.path.join(ROOT, '..', 'shared', 'peers')
SCENES = ['whitted', 'primitives', 'castle', 'reflections', 'checkerboard', 'glass', 'bunny',
          'textures', 'lights', 'showcase']


def strahl_seconds(scene, threads, precision, runs, tmp, extra=()):
    times = []
    for _ in range(runs):
        stats = os.path.join(tmp, 'stats.json')
        cmd = [STRAHL, 'render', os.path.join(ROOT, 'scenes', scene + '.toml'), '-o',
               os.path.join(tmp, scene + '.png'), '--threads', str(threads), '--precision', precision,
               '--quiet', '--stats-json', stats, *extra]
        subprocess.run(cmd, check=True)
        with open(stats) as f:
            s = json.load(f)
        times.append(s['render_seconds'])
    return statistics.median(times), s


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('--runs', type=int, default=5)
    ap.add_argument('--precision', default='f32')
    ap.add_argument('--no-povray', action='store_true')
    a = ap.parse_args()
    if not os.path.exists(STRAHL):
        sys.exit('build first: cargo build --release')
    with tempfile.TemporaryDirectory() as tmp:
        print(f"{'scene':13s} {'size':>9s} {'spp':>3s} {'1 thread s':>10s} {'2 threads s':>11s} {'speed-up':>8s} {'Mrays/s (1t)':>12s}")
        for scene in SCENES:
            t1, s = strahl_seconds(scene, 1, a.precision, a.runs, tmp)
            t2, _ = strahl_seconds(scene, 2, a.precision, a.runs, tmp)
            rays = sum(s['rays'].values())
            print(f"{scene:13s} {s['width']:>4d}x{s['height']:<4d} {s['spp']:>3d} {t1:10.4f} {t2:11.4f} {t1 / t2:8.2f} {rays / t1 / 1e6:12.2f}", flush=True)
        if a.no_povray:
            return
        print()
        print('POV-Ray, same run (640x480, 1 and 2 threads; trace time excludes its ~0.7 s start-up):')
        subprocess.run([sys.executable, os.path.join(PEERS, 'tools', 'bench_povray.py'), '--runs', str(a.runs),
                        '--out', os.path.join(tmp, 'pov'), 'whitted', 'bunny'], check=True)


if __name__ == '__main__':
    main()
