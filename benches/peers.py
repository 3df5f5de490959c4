#!/usr/bin/env python3
"""Strahl against its peers, every figure from this one run on this machine.

The peers are not part of this repository: they are a folder (PEERS below; set the
environment variable STRAHL_PEERS to another) holding an Embree harness, embree_bench.c,
whose camera `strahl raybench` copies; a Makefile that builds it and generates the
terrain and icosphere meshes; tools/bench_povray.py, which times POV-Ray 3.7; and the
POV-Ray versions of the scenes.

1. Embree (PEERS/embree_bench.c) against `strahl raybench` on bunny, terrain_100k,
   terrain_1m, ico_noisy_1m, a 500k-triangle UV sphere and 200k large overlapping
   triangles: build time, Mrays/s single and coherent, hit counts, bytes per triangle of
   mesh and BVH, and each whole process's peak resident memory.
2. POV-Ray (PEERS/tools/bench_povray.py) against `strahl render` on whitted, bunny
   and terrain_1m at 640x480 (1 and 2 threads), and whitted at 2560x1920.
3. A scaling table from 1k to 1M triangles (gen_mesh.py terrain): build time against n log n,
   time per ray against log n.
4. What each skip saves: specialised against --general, in seconds and in instructions
   (valgrind --tool=callgrind), same scene, same run.
5. The procedural scenes of benches/procedural.py against POV-Ray at 512x512 (1 and 2
   threads), each ratio and their geometric mean.

Needs: cargo build --release; apt-get install povray libembree-dev valgrind time;
make -C $PEERS && make -C $PEERS data.
Usage: python3 benches/peers.py [--quick] [--skip-callgrind] [--only embree,povray,scaling,skips,procedural]
       [--strahl BINARY]
"""
import argparse, json, math, os, re, statistics, subprocess, sys, tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PEERS = os.environ.get('STRAHL_PEERS') or os.path.normpath(os.path.join(ROOT, '..', 'shared', 'peers'))
OUT = '/tmp/peers-out'
STRAHL = os.path.join(ROOT, 'target', 'release', 'strahl')
EMBREE = os.path.join(OUT, 'embree_bench')


def run(cmd, **kw):
    p = subprocess.run(cmd, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{p.stdout}\n{p.stderr}")
    return p.stdout + p.stderr


def run_peak(cmd):
    """run(cmd), and the process's peak resident memory in MB, as GNU time reports it (a
    child's own rusage would count the Python process it was forked from)."""
    with tempfile.NamedTemporaryFile('r', suffix='.time') as t:
        out = run(['/usr/bin/time', '-f', '%M', '-o', t.name, *cmd])
        return out, int(t.read().split()[-1]) / 1024


def overlapping_mesh(path, n=200000, seed=7):
    """n large triangles strewn through a cube, each on vertices of its own and most
    overlapping many others (what spatial splits are for): written once, deterministically."""
    if os.path.exists(path):
        return
    import random
    rng = random.Random(seed)
    with open(path + '.tmp', 'w') as f:
        for _ in range(n):
            c = [rng.uniform(-1, 1) for _ in range(3)]
            for _ in range(3):
                f.write('v %.6f %.6f %.6f\n' % tuple(x + rng.uniform(-0.4, 0.4) for x in c))
        for i in range(n):
            f.write(f'f {3 * i + 1} {3 * i + 2} {3 * i + 3}\n')
    os.replace(path + '.tmp', path)


def embree(mesh, passes):
    out, peak = run_peak([EMBREE, mesh, '-passes', str(passes), '-builds', '3'])
    r = {'peak_mb': peak}
    m = re.search(r'build .*?median ([\d.]+) s', out)
    r['build'] = float(m.group(1))
    for name in ['intersect1', 'intersect8', 'intersect16']:
        m = re.search(name + r'\s+1 thread: median [\d.]+ s = ([\d.]+) Mrays/s.*?hits (\d+)', out)
        r[name] = float(m.group(1))
        r['hits'] = int(m.group(2))
    return r


def strahl_raybench(mesh, passes):
    out, peak = run_peak([STRAHL, 'raybench', mesh, '--passes', str(passes), '--builds', '3', '--json'])
    return dict(json.loads(out.strip().splitlines()[-1]), peak_mb=peak)


def strahl_render(scene, threads, size=None, runs=3, extra=()):
    times = []
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(runs):
            cmd = [STRAHL, 'render', scene, '-o', os.path.join(tmp, 'o.png'), '--threads', str(threads), '--quiet',
                   '--stats-json', os.path.join(tmp, 's.json'), *extra]
            if size:
                cmd += ['--width', str(size[0]), '--height', str(size[1])]
            run(cmd)
            with open(os.path.join(tmp, 's.json')) as f:
                times.append(json.load(f)['render_seconds'])
    return statistics.median(times)


def povray(scene, threads, size, runs):
    out = run([sys.executable, os.path.join(PEERS, 'tools', 'bench_povray.py'), '--runs', str(runs), '--threads', str(threads),
               '--size', f'{size[0]}x{size[1]}', '--out', OUT, scene])
    line = [l for l in out.splitlines() if l.startswith(scene)][-1].split()
    return float(line[4])  # trace_med_s


def callgrind(cmd):
    with tempfile.TemporaryDirectory() as tmp:
        out = run(['valgrind', '--tool=callgrind', f'--callgrind-out-file={tmp}/cg.out', *cmd])
        return int(re.search(r'refs:\s+([\d,]+)', out).group(1).replace(',', ''))


def main():
    global STRAHL
    ap = argparse.ArgumentParser()
    ap.add_argument('--quick', action='store_true', help='fewer passes and runs')
    ap.add_argument('--skip-callgrind', action='store_true')
    ap.add_argument('--only', default='embree,povray,scaling,skips,procedural',
                    help='the sections to run, comma-separated')
    ap.add_argument('--strahl', default=STRAHL, help='the strahl binary to measure')
    ap.add_argument('--scenes', default=','.join(PROCEDURAL), help='procedural scenes to time')
    a = ap.parse_args()
    STRAHL = a.strahl
    only = set(a.only.split(','))
    passes = 3 if a.quick else 9
    runs = 1 if a.quick else 3
    print(f"machine: {open('/proc/cpuinfo').read().split('model name')[1].split(':')[1].splitlines()[0].strip()}, "
          f"{os.cpu_count()} cores")

    for name in ('procedural', 'embree', 'povray', 'scaling', 'skips'):
        if name in only:
            SECTIONS[name](a, passes, runs)


def embree_section(a, passes, runs):
    print(f'\n## Embree 3 against strahl raybench (1024x1024 primary rays, 1 thread; {runs} alternating runs of each, '
          'medians; ratios are medians of the ratios within each pair)')
    print('| mesh | triangles | Embree build s | Strahl build s | build ratio | Embree i1 | Strahl single | ratio | Embree i8 | Strahl coherent | ratio | hits Embree | hits Strahl | hit diff % | bytes/tri | Embree peak MB | Strahl peak MB | peak ratio |')
    print('|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|')
    med = statistics.median
    uv = f'{OUT}/uvsphere_500k.obj'
    if not os.path.exists(uv):
        run([sys.executable, os.path.join(PEERS, 'tools', 'gen_mesh.py'), 'uvsphere', '--tris', '500000', '-o', uv])
    overlapping_mesh(f'{OUT}/overlap_200k.obj')
    for mesh in [os.path.join(PEERS, 'data', 'bunny.obj'), f'{OUT}/terrain_100k.obj', f'{OUT}/terrain_1m.obj',
                 f'{OUT}/ico_noisy_1m.obj', uv, f'{OUT}/overlap_200k.obj']:
        # One run of each in turn, as for POV-Ray below: a slow spell of the shared machine
        # then moves one pair, not the figure.
        pairs = [(embree(mesh, passes), strahl_raybench(mesh, passes)) for _ in range(runs)]
        e = {k: med(p[0][k] for p in pairs) for k in ('build', 'intersect1', 'intersect8', 'hits', 'peak_mb')}
        s = {k: med(p[1][k] for p in pairs) for k in ('triangles', 'build_seconds', 'mrays_per_second',
                                                       'coherent_mrays_per_second', 'hits', 'bytes_per_triangle', 'peak_mb')}
        ratio = lambda f: med(f(pe, ps) for pe, ps in pairs)
        build = ratio(lambda pe, ps: pe['build'] / ps['build_seconds'])
        single = ratio(lambda pe, ps: ps['mrays_per_second'] / pe['intersect1'])
        coherent = ratio(lambda pe, ps: ps['coherent_mrays_per_second'] / pe['intersect8'])
        print(f"| {os.path.basename(mesh)[:-4]} | {s['triangles']} | {e['build']:.4f} | {s['build_seconds']:.4f} | {build:.2f}x faster | "
              f"{e['intersect1']:.2f} | {s['mrays_per_second']:.2f} | {single:.2f} | "
              f"{e['intersect8']:.2f} | {s['coherent_mrays_per_second']:.2f} | {coherent:.2f} | "
              f"{e['hits']} | {s['hits']} | {100 * abs(s['hits'] - e['hits']) / e['hits']:.4f} | {s['bytes_per_triangle']:.1f} | "
              f"{e['peak_mb']:.1f} | {s['peak_mb']:.1f} | {s['peak_mb'] / e['peak_mb']:.2f} |", flush=True)


def povray_section(a, passes, runs):
    print('\n## POV-Ray 3.7 trace time against strahl render (f32; runs alternate, medians)')
    print('| scene | size | threads | POV-Ray trace s | Strahl render s | Strahl speed-up | median of per-pair speed-ups |')
    print('|---|---|---|---|---|---|---|')
    terrain_scene = os.path.join(OUT, 'strahl_terrain_1m.toml')
    with open(terrain_scene, 'w') as f:
        f.write(TERRAIN.replace('MESH', f'{OUT}/terrain_1m.obj'))
    if not os.path.exists(f'{OUT}/terrain_1m_mesh.inc'):
        run(['make', '-C', PEERS, f'{OUT}/terrain_1m_mesh.inc'])
    cases = [('whitted', os.path.join(ROOT, 'scenes', 'whitted.toml'), (640, 480)),
             ('bunny', os.path.join(ROOT, 'scenes', 'bunny.toml'), (640, 480)),
             ('terrain_1m', terrain_scene, (640, 480)),
             ('whitted', os.path.join(ROOT, 'scenes', 'whitted.toml'), (2560, 1920))]
    for name, scene, size in cases:
        for threads in (1, 2):
            # One run of each in turn: the shared machine's drift then hits both alike, and
            # the ratio within each pair is the figure least moved by it.
            ps, ss = [], []
            for _ in range(runs):
                ps.append(povray(name, threads, size, 1))
                ss.append(strahl_render(scene, threads, size, 1))
            p, s = statistics.median(ps), statistics.median(ss)
            pair = statistics.median(a / b for a, b in zip(ps, ss))
            print(f"| {name} | {size[0]}x{size[1]} | {threads} | {p:.3f} | {s:.3f} | {p / s:.2f}x | {pair:.2f}x |", flush=True)


def scaling_section(a, passes, runs):
    print('\n## Scaling (terrain meshes, strahl raybench, 1 thread)')
    print('| triangles | build s | build / (n log2 n) ns | ns per ray (single) | ns per ray / log2 n |')
    print('|---|---|---|---|---|')
    for n in [1000, 10000, 100000, 1000000]:
        mesh = f'{OUT}/terrain_{n}.obj'
        if not os.path.exists(mesh):
            run([sys.executable, os.path.join(PEERS, 'tools', 'gen_mesh.py'), 'terrain', '--tris', str(n), '-o', mesh])
        s = strahl_raybench(mesh, passes)
        tri = s['triangles']
        ns_ray = 1e3 / s['mrays_per_second']
        print(f"| {tri} | {s['build_seconds']:.4f} | {s['build_seconds'] * 1e9 / (tri * math.log2(tri)):.1f} | {ns_ray:.1f} | {ns_ray / math.log2(tri):.2f} |", flush=True)


def skips_section(a, passes, runs):
    print('\n## Skipping what a scene does not need: specialised against --general (f32, 1 thread; runs alternate, medians)')
    print('| scene | features | specialised s | general s | speed-up | median of per-pair speed-ups | specialised instructions | general instructions | ratio |')
    print('|---|---|---|---|---|---|---|---|---|')
    for name in ['plain', 'primitives', 'whitted', 'glass', 'textures', 'bunny']:
        scene = os.path.join(ROOT, 'scenes', f'{name}.toml')
        info = run([STRAHL, 'info', scene])
        feats = re.search(r'features\s+(.*)', info).group(1)
        # The renders take a tenth of a second: more pairs than elsewhere.
        pairs = [(strahl_render(scene, 1, None, 1), strahl_render(scene, 1, None, 1, ('--general',)))
                 for _ in range(runs * 3)]
        ts = statistics.median(p[0] for p in pairs)
        tg = statistics.median(p[1] for p in pairs)
        pair = statistics.median(g / s_ for s_, g in pairs)
        if a.skip_callgrind:
            ci = cg = float('nan')
        else:
            small = ['--width', '160', '--height', '120', '--threads', '1', '--quiet', '-o', '/tmp/peers-out/cg.png']
            ci = callgrind([STRAHL, 'render', scene, *small])
            cg = callgrind([STRAHL, 'render', scene, *small, '--general'])
        print(f"| {name} | {feats} | {ts:.4f} | {tg:.4f} | {tg / ts:.2f}x | {pair:.2f}x | {ci:,} | {cg:,} | {cg / ci:.2f}x |", flush=True)


def procedural_section(a, passes, runs):
    """The scenes of benches/procedural.py at 512x512 against POV-Ray, 1 and 2 threads,
    POV-Ray and Strahl alternating run by run; the geometric mean of the ratios."""
    scenes = a.scenes.split(',')
    out = os.path.join(OUT, 'procedural')
    run([sys.executable, os.path.join(ROOT, 'benches', 'procedural.py'), '-o', out, *scenes])
    print(f'\n## Procedural scenes (benches/procedural.py, 512x512, f32, 1 spp; {runs} alternating runs, medians)')
    print('| scene | threads | POV-Ray trace s | Strahl prepare s | Strahl render s | speed-up | median of per-pair speed-ups |')
    print('|---|---|---|---|---|---|---|')
    ratios = {1: [], 2: []}
    for name in scenes:
        for threads in (1, 2):
            ps, ss, prep = [], [], []
            for _ in range(runs):
                ps.append(povray_file(os.path.join(out, name + '.pov'), threads))
                t, p = strahl_times(os.path.join(out, name + '.toml'), threads)
                ss.append(t)
                prep.append(p)
            p, s_ = statistics.median(ps), statistics.median(ss)
            pair = statistics.median(x / y for x, y in zip(ps, ss))
            ratios[threads].append(pair)
            if threads == 2:
                print(f"| {name} | 2 / 1 | | | | {thread_scaling(os.path.join(out, name + '.toml'), 3 * runs)} | |")
            print(f"| {name} | {threads} | {p:.3f} | {statistics.median(prep):.4f} | {s_:.3f} | {p / s_:.2f}x | {pair:.2f}x |", flush=True)
    for threads in (1, 2):
        g = math.exp(sum(math.log(r) for r in ratios[threads]) / len(ratios[threads]))
        print(f'geometric mean of the per-pair speed-ups, {threads} thread(s): {g:.2f}x')


def povray_file(path, threads):
    """POV-Ray's trace time for one render of a scene file at 512x512."""
    d = os.path.dirname(path)
    name = os.path.basename(path)[:-4]
    out = run(['povray', f'+I{name}.pov', f'+O{name}_wt{threads}.png', '+W512', '+H512', '-A', '-D', '+FN',
               f'+WT{threads}'], cwd=d).replace('\r', '\n')
    return float(re.search(r'Trace Time:.*?\(([\d.]+) seconds\)', out).group(1))


def thread_scaling(scene, pairs):
    """Strahl's two threads against one: one- and two-thread renders alternate, so that both
    of a pair see the machine alike; the median of the pairs' ratios, with their range."""
    r = sorted(strahl_times(scene, 1)[0] / strahl_times(scene, 2)[0] for _ in range(pairs))
    return f'{statistics.median(r):.2f}x (Strahl, two threads against one; {pairs} alternating pairs, {r[0]:.2f}-{r[-1]:.2f}x)'


def strahl_times(scene, threads):
    """Strahl's render and preparation seconds for one render."""
    with tempfile.TemporaryDirectory() as tmp:
        run([STRAHL, 'render', scene, '-o', os.path.join(tmp, 'o.png'), '--threads', str(threads), '--quiet',
             '--stats-json', os.path.join(tmp, 's.json')])
        with open(os.path.join(tmp, 's.json')) as f:
            stats = json.load(f)
    return stats['render_seconds'], stats.get('prepare_seconds', float('nan'))


SECTIONS = {
    'procedural': procedural_section,
    'embree': embree_section,
    'povray': povray_section,
    'scaling': scaling_section,
    'skips': skips_section,
}
PROCEDURAL = ['flake7k', 'flake66k', 'rings', 'gears', 'mountain', 'teapot', 'tetra', 'tree']


TERRAIN = '''# terrain_1m.pov rebuilt for Strahl (z negated; the OBJ is mirrored in z like the bunny).
[image]
width = 640
height = 480
max_depth = 5
background = [0.35, 0.55, 0.85]

[camera]
position = [0.0, 1.6, 2.2]
look_at = [0.0, 0.0, 0.0]
hfov = 55

[ambient]
color = [1.0, 1.0, 1.0]

[[lights]]
type = "point"
position = [-3.0, 5.0, 2.0]

[materials.ground]
model = "lambert"
ambient = [0.055, 0.06, 0.045]
diffuse = [0.44, 0.48, 0.36]

[meshes.terrain]
file = "MESH"

[[objects]]
type = "mesh"
mesh = "terrain"
scale = [1.0, 1.0, -1.0]
material = "ground"
'''

if __name__ == '__main__':
    main()
