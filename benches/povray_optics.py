#!/usr/bin/env python3
"""Strahl against POV-Ray 3.7 on the optics rules a port relies on: total internal reflection
in clear, half-transparent and tinted glass with and without reflection, and fill lights
(POV-Ray's `shadowless`, Strahl's `shadows = false` with `highlights = false`).

Each case is written both as a POV-Ray scene and as a Strahl scene, rendered at 320x240 with
one sample per pixel in f32, and compared with `strahl compare` (PSNR; the largest error sits
on a few silhouette pixels where the two sample a pixel's edge differently).

Needs: cargo build --release; apt-get install povray.
Usage: python3 benches/povray_optics.py [--strahl target/release/strahl] [--out target/optics]
"""
import argparse
import os
import re
import subprocess
import sys

# Total internal reflection: a glass cube turned 30 degrees about z, seen from above and aside,
# in front of three walls lit by ambient light alone (so only the optics differ). Most rays
# that enter its front face meet a side face beyond the critical angle.
# name: (POV-Ray pigment, reflection, Strahl transmission)
GLASS = {
    'clear': ('rgbt <1,1,1,1>', 0.0, '1.0'),
    'clear_reflect_0.08': ('rgbt <1,1,1,1>', 0.08, '1.0'),
    'half': ('rgbt <1,1,1,0.5>', 0.0, '0.5'),
    'half_reflect_0.3': ('rgbt <1,1,1,0.5>', 0.3, '0.5'),
    'tinted': ('rgbf <0.6,0.9,0.7,1.0>', 0.0, '[0.6, 0.9, 0.7]'),
    'tinted_reflect_0.08': ('rgbf <0.6,0.9,0.7,1.0>', 0.08, '[0.6, 0.9, 0.7]'),
}

WALLS = [  # POV-Ray plane, Strahl normal and distance, colour
    ('y, -2', '[0.0, 1.0, 0.0]', -2.0, (0.1, 0.7, 0.2)),
    ('z, 4', '[0.0, 0.0, 1.0]', -4.0, (0.2, 0.3, 0.9)),
    ('x, -4', '[1.0, 0.0, 0.0]', -4.0, (0.9, 0.2, 0.2)),
]


def glass_case(pigment, reflection, transmission):
    pov = ['#version 3.7;',
           'global_settings { assumed_gamma 1.0 max_trace_level 12 adc_bailout 0 ambient_light rgb 1 }',
           'background { rgb <0.8, 0.6, 0.3> }',
           'camera { location <3, 1.5, -5> look_at <0,0,0> right x*4/3 angle 40 }']
    toml = ['[image]', 'width = 320', 'height = 240', 'background = [0.8, 0.6, 0.3]', 'max_depth = 12', '',
            '[camera]', 'position = [3.0, 1.5, 5.0]', 'look_at = [0.0, 0.0, 0.0]', 'hfov = 40', '',
            '[ambient]', 'color = 1.0', '']
    for i, (plane, normal, distance, c) in enumerate(WALLS):
        pov.append(f'plane {{ {plane} pigment {{ rgb <{c[0]}, {c[1]}, {c[2]}> }} finish {{ ambient 1 diffuse 0 }} }}')
        toml += [f'[materials.wall{i}]', 'model = "lambert"', 'diffuse = 0.0', f'ambient = {list(c)}', '',
                 '[[objects]]', 'type = "plane"', f'normal = {normal}', f'distance = {distance}',
                 f'material = "wall{i}"', '']
    pov.append('box { <-1,-1,-1>, <1,1,1> rotate <0,0,30>')
    pov.append(f'  pigment {{ {pigment} }} finish {{ ambient 0 diffuse 0 reflection {reflection} }}')
    pov.append('  interior { ior 1.5 } }')
    toml += ['[materials.glass]', 'diffuse = 0.0', 'ambient = 0.0', f'reflection = {reflection}',
             f'transmission = {transmission}', 'ior = 1.5', '',
             '[[objects]]', 'type = "box"', 'min = [-1.0, -1.0, -1.0]', 'max = [1.0, 1.0, 1.0]',
             'rotate = [0.0, 0.0, 30.0]', 'material = "glass"', '']
    return '\n'.join(pov) + '\n', '\n'.join(toml)


def fill_light_case():
    """A red Phong sphere on a grey floor under a key light with shadows and highlights and a
    fill light from the other side without either."""
    pov = '''#version 3.7;
global_settings { assumed_gamma 1.0 max_trace_level 5 adc_bailout 0 ambient_light rgb 1 }
background { rgb <0.2, 0.3, 0.5> }
camera { location <0, 1.5, -5> look_at <0, 0.7, 0> right x*4/3 angle 45 }
light_source { <-4, 6, -3> color rgb <0.9, 0.9, 0.9> }
light_source { <5, 2, -4> color rgb <0.4, 0.4, 0.5> shadowless }
plane { y, 0 pigment { rgb <0.7, 0.7, 0.7> } finish { ambient 0.05 diffuse 0.8 } }
sphere { <0, 0.8, 0>, 0.8 pigment { rgb <0.8, 0.1, 0.1> } finish { ambient 0.1 diffuse 0.7 phong 0.8 phong_size 60 } }
'''
    toml = '''[image]
width = 320
height = 240
background = [0.2, 0.3, 0.5]

[camera]
position = [0.0, 1.5, 5.0]
look_at = [0.0, 0.7, 0.0]
hfov = 45

[ambient]
color = 1.0

[[lights]]
type = "point"
position = [-4.0, 6.0, 3.0]
color = 0.9

[[lights]]
type = "point"
position = [5.0, 2.0, 4.0]
color = [0.4, 0.4, 0.5]
shadows = false
highlights = false

[materials.floor]
model = "lambert"
ambient = [0.035, 0.035, 0.035]
diffuse = [0.56, 0.56, 0.56]

[materials.red]
model = "phong"
ambient = [0.08, 0.01, 0.01]
diffuse = [0.56, 0.07, 0.07]
specular = 0.8
shininess = 60

[[objects]]
type = "plane"
material = "floor"

[[objects]]
type = "sphere"
centre = [0.0, 0.8, 0.0]
radius = 0.8
material = "red"
'''
    return pov, toml


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument('--strahl', default='target/release/strahl')
    ap.add_argument('--out', default='target/optics')
    a = ap.parse_args()
    strahl = os.path.abspath(a.strahl)
    os.makedirs(a.out, exist_ok=True)
    cases = [(f'tir_{k}', *glass_case(*v)) for k, v in GLASS.items()] + [('fill_light', *fill_light_case())]
    print('| case | PSNR (dB) | largest error | pixels > 8/255 |')
    print('|---|---|---|---|')
    for name, pov, toml in cases:
        base = os.path.join(a.out, name)
        with open(base + '.pov', 'w') as f:
            f.write(pov)
        with open(base + '.toml', 'w') as f:
            f.write(toml)
        subprocess.run(['povray', f'+I{name}.pov', f'+O{name}_povray.png', '+W320', '+H240', '-A', '-D', '+FN'],
                       cwd=a.out, check=True, capture_output=True)
        subprocess.run([strahl, 'render', base + '.toml', '-o', base + '_strahl.png'], check=True, capture_output=True)
        out = subprocess.run([strahl, 'compare', base + '_povray.png', base + '_strahl.png'], check=True,
                             capture_output=True, text=True).stdout
        m = re.search(r'psnr ([\d.]+|inf) dB, max (\d+)/255, [\d.]+% > 1/255, ([\d.]+)% > 8/255', out)
        if not m:
            sys.exit(f'{name}: cannot read {out!r}')
        print(f'| {name} | {m.group(1)} | {m.group(2)}/255 | {m.group(3)} % |')


if __name__ == '__main__':
    main()
