#!/usr/bin/env python3
"""Procedural benchmark scenes of the classic kind (Haines' Standard Procedural Databases),
each written twice with the same geometry, materials and lights: as a Strahl scene (TOML, with
OBJ meshes) and as a POV-Ray 3.7 scene, so that `benches/peers.py` can time both on them.

  flake7k     a sphere fractal of 7 381 mirror spheres on a plane, three lights
  flake66k    the same fractal one level deeper: 66 430 spheres
  rings       420 rings of 10 spheres joined by 10 cylinders (4 200 of each) on a plane
  gears       16 gears (four meshes, each instanced four times: 35 840 triangles), half of
              them transparent, five lights
  mountain    a fractal mountain of 8 192 triangles with four glass spheres
  teapot      a smooth vessel of 28 bicubic patches (14 336 triangles with normals) on a
              checkered floor
  tetra       a tetrahedron fractal of 4 096 tetrahedra (16 384 triangles)
  tree        a tree of 1 093 branches (cylinders) and 2 551 spheres on a plane

Strahl is right-handed with +y up; POV-Ray is left-handed: its files negate every z.
Everything is rendered at 512 x 512, depth 5, one sample per pixel.

Usage: python3 benches/procedural.py [-o DIR] [SCENE ...]   (default DIR: target/procedural)
"""
import argparse, math, os, random

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SIZE = 512
DEPTH = 5


def sub(a, b):
    return [a[0] - b[0], a[1] - b[1], a[2] - b[2]]


def add(a, b):
    return [a[0] + b[0], a[1] + b[1], a[2] + b[2]]


def mul(a, s):
    return [a[0] * s, a[1] * s, a[2] * s]


def cross(a, b):
    return [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]


def norm(a):
    length = math.sqrt(a[0] ** 2 + a[1] ** 2 + a[2] ** 2)
    return [a[0] / length, a[1] / length, a[2] / length]


def frame(d):
    """Two unit vectors perpendicular to the unit vector d and to each other."""
    helper = [1.0, 0.0, 0.0] if abs(d[0]) < 0.9 else [0.0, 1.0, 0.0]
    u = norm(cross(helper, d))
    return u, cross(d, u)


def num(v):
    return f'{v:.6g}'


def vec(v):
    return '[' + ', '.join(num(x) for x in v) + ']'


def pov(v):
    """A point or direction in POV-Ray's left-handed frame."""
    return f'<{num(v[0])}, {num(v[1])}, {num(-v[2])}>'


class Material:
    def __init__(self, diffuse, specular=0.0, shininess=32.0, reflection=0.0, transmission=0.0, ior=1.0,
                 checker=None):
        self.diffuse, self.specular, self.shininess = diffuse, specular, shininess
        self.reflection, self.transmission, self.ior, self.checker = reflection, transmission, ior, checker


class Mesh:
    """Triangles over shared vertices, with optional per-vertex normals."""

    def __init__(self):
        self.positions, self.normals, self.triangles = [], [], []

    def vertex(self, p, n=None):
        self.positions.append(p)
        if n is not None:
            self.normals.append(n)
        return len(self.positions) - 1

    def triangle(self, a, b, c):
        self.triangles.append((a, b, c))


class Scene:
    def __init__(self, name, camera, look_at, fov, background, lights):
        self.name, self.camera, self.look_at, self.fov = name, camera, look_at, fov
        self.background, self.lights = background, lights
        self.materials, self.meshes, self.objects = {}, {}, []

    def material(self, name, m):
        self.materials[name] = m

    def mesh(self, name, m):
        self.meshes[name] = m

    def sphere(self, centre, radius, material):
        self.objects.append(('sphere', centre, radius, material))

    def cylinder(self, a, b, radius, material):
        self.objects.append(('cylinder', a, b, radius, material))

    def plane(self, height, material):
        self.objects.append(('plane', height, material))

    def instance(self, mesh, material, rotate=(0.0, 0.0, 0.0), translate=(0.0, 0.0, 0.0)):
        self.objects.append(('mesh', mesh, material, rotate, translate))

    def write(self, out):
        os.makedirs(out, exist_ok=True)
        for name, m in self.meshes.items():
            self.write_obj(os.path.join(out, f'{self.name}_{name}.obj'), m)
        with open(os.path.join(out, f'{self.name}.toml'), 'w') as f:
            f.write(self.toml())
        with open(os.path.join(out, f'{self.name}.pov'), 'w') as f:
            f.write(self.pov())

    @staticmethod
    def write_obj(path, m):
        with open(path, 'w') as f:
            for p in m.positions:
                f.write(f'v {num(p[0])} {num(p[1])} {num(p[2])}\n')
            for n in m.normals:
                f.write(f'vn {num(n[0])} {num(n[1])} {num(n[2])}\n')
            for a, b, c in m.triangles:
                if m.normals:
                    f.write(f'f {a + 1}//{a + 1} {b + 1}//{b + 1} {c + 1}//{c + 1}\n')
                else:
                    f.write(f'f {a + 1} {b + 1} {c + 1}\n')

    def toml(self):
        intensity = 1.0 / math.sqrt(len(self.lights))
        s = [f'# {self.name}: written by benches/procedural.py (a POV-Ray twin beside it).',
             '[image]', f'width = {SIZE}', f'height = {SIZE}', f'max_depth = {DEPTH}',
             f'background = {vec(self.background)}', '',
             '[camera]', f'position = {vec(self.camera)}', f'look_at = {vec(self.look_at)}', f'fov = {num(self.fov)}', '']
        for p in self.lights:
            s += ['[[lights]]', 'type = "point"', f'position = {vec(p)}', f'intensity = {num(intensity)}', '']
        for name, m in self.materials.items():
            if m.checker:
                s += [f'[maps.{name}_checker]', 'type = "checker"', f'even = {vec(m.diffuse)}',
                      f'odd = {vec(m.checker)}', 'scale = 1.0', '']
            s += [f'[materials.{name}]', 'ambient = 0.0']
            s.append(f'diffuse = "{name}_checker"' if m.checker else f'diffuse = {vec(m.diffuse)}')
            s += [f'specular = {num(m.specular)}', f'shininess = {num(m.shininess)}']
            if m.reflection:
                s.append(f'reflection = {num(m.reflection)}')
            if m.transmission:
                s += [f'transmission = {num(m.transmission)}', f'ior = {num(m.ior)}']
            s.append('')
        for name in self.meshes:
            s += [f'[meshes.{name}]', f'file = "{self.name}_{name}.obj"', '']
        for o in self.objects:
            s.append('[[objects]]')
            if o[0] == 'sphere':
                s += ['type = "sphere"', f'centre = {vec(o[1])}', f'radius = {num(o[2])}', f'material = "{o[3]}"']
            elif o[0] == 'cylinder':
                s += ['type = "cylinder"', f'from = {vec(o[1])}', f'to = {vec(o[2])}', f'radius = {num(o[3])}',
                      f'material = "{o[4]}"']
            elif o[0] == 'plane':
                s += ['type = "plane"', f'distance = {num(o[1])}', f'material = "{o[2]}"']
            else:
                s += ['type = "mesh"', f'mesh = "{o[1]}"', f'material = "{o[2]}"', f'rotate = {vec(o[3])}',
                      f'translate = {vec(o[4])}']
            s.append('')
        return '\n'.join(s)

    def pov(self):
        intensity = 1.0 / math.sqrt(len(self.lights))
        s = [f'// {self.name}: written by benches/procedural.py (a Strahl twin beside it).',
             '#version 3.7;',
             f'global_settings {{ assumed_gamma 1.0 max_trace_level {DEPTH} ambient_light rgb <0, 0, 0> }}',
             'background { rgb <' + ', '.join(num(x) for x in self.background) + '> }',
             # POV-Ray's angle is horizontal: the image is square, so it is the vertical one too.
             f'camera {{ perspective location {pov(self.camera)} look_at {pov(self.look_at)} '
             f'right x*image_width/image_height up y angle {num(self.fov)} }}']
        for p in self.lights:
            s.append(f'light_source {{ {pov(p)} color rgb <{num(intensity)}, {num(intensity)}, {num(intensity)}> }}')
        for name, m in self.materials.items():
            colour = '<' + ', '.join(num(x) for x in m.diffuse) + '>'
            if m.checker:
                pigment = f'checker color rgb {colour} color rgb <{", ".join(num(x) for x in m.checker)}>'
            elif m.transmission:
                pigment = f'color rgbt <{", ".join(num(x) for x in m.diffuse)}, {num(m.transmission)}>'
            else:
                pigment = f'color rgb {colour}'
            finish = f'ambient 0 diffuse 1 phong {num(m.specular)} phong_size {num(m.shininess)} reflection {num(m.reflection)}'
            interior = f' interior {{ ior {num(m.ior)} }}' if m.transmission else ''
            s.append(f'#declare M_{name} = material {{ texture {{ pigment {{ {pigment} }} finish {{ {finish} }} }}{interior} }}')
        for name, m in self.meshes.items():
            s.append(f'#declare {name} = mesh2 {{')
            s.append('  vertex_vectors { %d, %s }' % (len(m.positions), ', '.join(pov(p) for p in m.positions)))
            if m.normals:
                s.append('  normal_vectors { %d, %s }' % (len(m.normals), ', '.join(pov(n) for n in m.normals)))
            s.append('  face_indices { %d, %s }' % (len(m.triangles), ', '.join(f'<{a}, {b}, {c}>' for a, b, c in m.triangles)))
            s.append('}')
        for o in self.objects:
            if o[0] == 'sphere':
                s.append(f'sphere {{ {pov(o[1])}, {num(o[2])} material {{ M_{o[3]} }} }}')
            elif o[0] == 'cylinder':
                s.append(f'cylinder {{ {pov(o[1])}, {pov(o[2])}, {num(o[3])} material {{ M_{o[4]} }} }}')
            elif o[0] == 'plane':
                s.append(f'plane {{ y, {num(o[1])} material {{ M_{o[2]} }} }}')
            else:
                # Strahl rotates about x, then y, then z, right-handed; mirrored in z, the
                # angles about x and y change sign.
                r = o[3]
                s.append(f'object {{ {o[1]} rotate <{num(-r[0])}, 0, 0> rotate <0, {num(-r[1])}, 0> '
                         f'rotate <0, 0, {num(r[2])}> translate {pov(o[4])} material {{ M_{o[2]} }} }}')
        return '\n'.join(s) + '\n'


def flake(levels, name):
    """The sphereflake: each sphere carries nine of a third its radius, six around its
    equator and three above, facing away from its parent."""
    sc = Scene(name, camera=[2.1, 1.7, -1.3], look_at=[0.0, 0.0, 0.0], fov=45,
               background=[0.078, 0.361, 0.753], lights=[[4.0, 2.0, -3.0], [1.0, 4.0, 4.0], [-3.0, 5.0, -1.0]])
    sc.material('floor', Material([0.8, 0.6, 0.264]))
    sc.material('ball', Material([0.5, 0.45, 0.35], specular=0.5, shininess=3.0827, reflection=0.5))
    sc.plane(-0.5, 'floor')
    directions = []
    for k in range(6):
        a = k * math.pi / 3
        directions.append((math.cos(a), 0.0, math.sin(a)))
    for k in range(3):
        a = k * 2 * math.pi / 3 + math.pi / 6
        e = math.radians(60)
        directions.append((math.cos(a) * math.cos(e), math.sin(e), math.sin(a) * math.cos(e)))

    def grow(centre, radius, up, level):
        sc.sphere(centre, radius, 'ball')
        if level == 0:
            return
        u, w = frame(up)
        for dx, dy, dz in directions:
            d = norm(add(add(mul(u, dx), mul(up, dy)), mul(w, dz)))
            r = radius / 3
            grow(add(centre, mul(d, radius + r)), r, d, level - 1)

    grow([0.0, 0.0, 0.0], 0.5, [0.0, 1.0, 0.0], levels)
    return sc


def rings():
    sc = Scene('rings', camera=[-5.0, 5.0, 10.0], look_at=[0.0, 0.0, 0.0], fov=45,
               background=[0.078, 0.361, 0.753], lights=[[-20.0, 30.0, 20.0], [25.0, 20.0, 10.0], [5.0, 40.0, -30.0]])
    sc.material('floor', Material([0.6, 0.6, 0.6], checker=[0.2, 0.2, 0.25]))
    sc.material('ball', Material([0.7, 0.2, 0.15], specular=0.5, shininess=40, reflection=0.3))
    sc.material('rod', Material([0.15, 0.5, 0.2], specular=0.3, shininess=20))
    sc.plane(-1.2, 'floor')
    rng = random.Random(7)
    for i in range(21):
        for j in range(20):
            centre = [(i - 10) * 1.2, 0.4 * math.sin(i * 0.7) * math.cos(j * 0.5), (j - 10) * 1.2]
            axis = norm([rng.uniform(-0.5, 0.5), 1.0, rng.uniform(-0.5, 0.5)])
            u, w = frame(axis)
            points = []
            for k in range(10):
                a = 2 * math.pi * k / 10
                points.append(add(centre, add(mul(u, 0.5 * math.cos(a)), mul(w, 0.5 * math.sin(a)))))
            for k in range(10):
                sc.sphere(points[k], 0.09, 'ball')
                sc.cylinder(points[k], points[(k + 1) % 10], 0.035, 'rod')
    return sc


def gear_mesh(teeth, radius, width):
    """An extruded toothed wheel: 14 outline vertices a tooth, fans top and bottom, sides."""
    m = Mesh()
    outline = []
    steps = 14
    for t in range(teeth):
        for s in range(steps):
            a = 2 * math.pi * (t + s / steps) / teeth
            f = s / steps
            tooth = 1.0 if 0.15 < f < 0.55 else (0.0 if f < 0.05 or f > 0.65 else None)
            if tooth is None:
                tooth = (f - 0.05) / 0.1 if f <= 0.15 else (0.65 - f) / 0.1
            r = radius * (0.86 + 0.14 * tooth)
            outline.append((r * math.cos(a), r * math.sin(a)))
    n = len(outline)
    for y in (width / 2, -width / 2):
        centre = m.vertex([0.0, y, 0.0])
        ring = [m.vertex([x, y, z]) for x, z in outline]
        for k in range(n):
            a, b = ring[k], ring[(k + 1) % n]
            if y > 0:
                m.triangle(centre, b, a)
            else:
                m.triangle(centre, a, b)
    top = [m.vertex([x, width / 2, z]) for x, z in outline]
    bottom = [m.vertex([x, -width / 2, z]) for x, z in outline]
    for k in range(n):
        a, b = k, (k + 1) % n
        m.triangle(top[a], top[b], bottom[b])
        m.triangle(top[a], bottom[b], bottom[a])
    return m


def gears():
    sc = Scene('gears', camera=[0.0, 9.0, 11.0], look_at=[0.0, 0.0, 0.0], fov=45,
               background=[0.1, 0.1, 0.15],
               lights=[[-8.0, 12.0, 6.0], [8.0, 12.0, 6.0], [0.0, 14.0, -8.0], [-10.0, 6.0, -4.0], [10.0, 6.0, -4.0]])
    sc.material('floor', Material([0.5, 0.5, 0.55]))
    sc.material('metal', Material([0.4, 0.35, 0.3], specular=0.6, shininess=30, reflection=0.3))
    sc.material('clear', Material([0.1, 0.15, 0.2], specular=0.7, shininess=60, transmission=0.7, ior=1.2))
    sc.plane(-0.5, 'floor')
    # 14 vertices a tooth, 4 triangles a vertex: 56 a tooth; 36 000 / 16 = 2 250 a gear.
    kinds = [('gear40', 40, 1.6), ('gear42', 42, 1.7), ('gear38', 38, 1.5), ('gear40b', 40, 1.4)]
    for name, teeth, radius in kinds:
        sc.mesh(name, gear_mesh(teeth, radius, 0.3))
    rng = random.Random(3)
    k = 0
    for i in range(4):
        for j in range(4):
            name = kinds[(i + j) % 4][0]
            tilt = rng.uniform(-25, 25)
            sc.instance(name, 'clear' if k % 2 else 'metal', rotate=[tilt, rng.uniform(0, 30), 0.0],
                        translate=[(i - 1.5) * 3.2, 0.6 + 0.3 * (j % 2), (j - 1.5) * 3.2])
            k += 1
    return sc


def mountain():
    """Midpoint displacement on a 64 x 64 grid of squares, two triangles each."""
    sc = Scene('mountain', camera=[0.0, 3.2, 7.5], look_at=[0.0, 0.6, 0.0], fov=45,
               background=[0.5, 0.7, 0.9], lights=[[-10.0, 12.0, 8.0], [8.0, 10.0, 10.0]])
    sc.material('rock', Material([0.45, 0.4, 0.3]))
    sc.material('glass', Material([0.0, 0.0, 0.0], specular=0.6, shininess=80, reflection=0.1,
                                  transmission=0.9, ior=1.33))
    n = 64
    rng = random.Random(11)
    h = [[0.0] * (n + 1) for _ in range(n + 1)]
    step, scale = n, 1.6
    while step > 1:
        half = step // 2
        for i in range(half, n, step):
            for j in range(half, n, step):
                h[i][j] = (h[i - half][j - half] + h[i + half][j - half] + h[i - half][j + half] +
                           h[i + half][j + half]) / 4 + rng.uniform(-scale, scale)
        for i in range(0, n + 1, half):
            for j in range((i + half) % step, n + 1, step):
                around = [h[a][b] for a, b in ((i - half, j), (i + half, j), (i, j - half), (i, j + half))
                          if 0 <= a <= n and 0 <= b <= n]
                h[i][j] = sum(around) / len(around) + rng.uniform(-scale, scale)
        step, scale = half, scale * 0.55
    m = Mesh()
    size = 8.0
    for i in range(n + 1):
        for j in range(n + 1):
            x, z = (i / n - 0.5) * size, (j / n - 0.5) * size
            fall = max(0.0, 1.0 - (x * x + z * z) / 16.0)
            m.vertex([x, max(h[i][j] * 0.5 + 1.2 * fall, -0.2), z])
    for i in range(n):
        for j in range(n):
            a, b, c, d = i * (n + 1) + j, (i + 1) * (n + 1) + j, (i + 1) * (n + 1) + j + 1, i * (n + 1) + j + 1
            m.triangle(a, c, b)
            m.triangle(a, d, c)
    sc.mesh('ground', m)
    sc.instance('ground', 'rock')
    for x, y, z, r in [(-1.5, 2.0, 1.0, 0.5), (1.2, 2.3, 0.5, 0.6), (0.2, 2.8, -1.2, 0.55), (-0.4, 1.9, 2.2, 0.35)]:
        sc.sphere([x, y, z], r, 'glass')
    return sc


def bezier(p, t):
    s = 1 - t
    return [s ** 3 * p[0][k] + 3 * s * s * t * p[1][k] + 3 * s * t * t * p[2][k] + t ** 3 * p[3][k] for k in range(len(p[0]))]


def bezier_d(p, t):
    s = 1 - t
    return [3 * s * s * (p[1][k] - p[0][k]) + 6 * s * t * (p[2][k] - p[1][k]) + 3 * t * t * (p[3][k] - p[2][k])
            for k in range(len(p[0]))]


def patch(m, point, du, dv, steps=16):
    """Tessellates a parametric patch over [0, 1]^2 with normals du x dv."""
    base = len(m.positions)
    for i in range(steps + 1):
        for j in range(steps + 1):
            u, v = i / steps, j / steps
            n = cross(du(u, v), dv(u, v))
            length = math.sqrt(sum(x * x for x in n))
            n = [x / length for x in n] if length > 1e-12 else [0.0, 1.0, 0.0]
            m.vertex(point(u, v), n)
    for i in range(steps):
        for j in range(steps):
            a = base + i * (steps + 1) + j
            b, c, d = a + steps + 1, a + steps + 2, a + 1
            m.triangle(a, b, c)
            m.triangle(a, c, d)


def teapot():
    """A vessel of bicubic patches: a body and a lid of revolution (profiles of Bezier
    segments, four quarter turns each, a cubic arc per quarter), and a handle and a spout
    swept along Bezier curves."""
    sc = Scene('teapot', camera=[0.0, 3.4, 6.5], look_at=[0.0, 1.1, 0.0], fov=40,
               background=[0.1, 0.1, 0.12], lights=[[-6.0, 9.0, 6.0], [6.0, 6.0, 4.0]])
    sc.material('floor', Material([0.8, 0.8, 0.8], checker=[0.1, 0.1, 0.1]))
    sc.material('china', Material([0.7, 0.12, 0.08], specular=0.8, shininess=40, reflection=0.15))
    sc.plane(0.0, 'floor')
    m = Mesh()
    # Profiles (radius, height) of the body and the lid: three and two cubic segments.
    body = [[(1.4, 0.0), (1.6, 0.0), (1.9, 0.4), (1.9, 0.9)],
            [(1.9, 0.9), (1.9, 1.4), (1.6, 1.8), (1.3, 1.9)],
            [(1.3, 1.9), (1.1, 1.95), (0.9, 2.0), (0.9, 2.0)]]
    lid = [[(0.9, 2.0), (0.9, 2.3), (0.35, 2.3), (0.15, 2.45)],
           [(0.15, 2.45), (0.3, 2.6), (0.2, 2.75), (0.0, 2.75)]]
    k = 4 / 3 * math.tan(math.pi / 8)  # a quarter circle as a cubic
    arc = [(1.0, 0.0), (1.0, k), (k, 1.0), (0.0, 1.0)]
    for seg in body + lid:
        for q in range(4):
            c, s = math.cos(q * math.pi / 2), math.sin(q * math.pi / 2)
            ring = [(a * c - b * s, a * s + b * c) for a, b in arc]

            def point(u, v, seg=seg, ring=ring):
                r, y = bezier(seg, u)
                x, z = bezier(ring, v)
                return [r * x, y, r * z]

            def du(u, v, seg=seg, ring=ring):
                dr, dy = bezier_d(seg, u)
                x, z = bezier(ring, v)
                return [dr * x, dy, dr * z]

            def dv(u, v, seg=seg, ring=ring):
                r, _ = bezier(seg, u)
                dx, dz = bezier_d(ring, v)
                return [r * dx, 0.0, r * dz]

            patch(m, point, dv, du)

    def tube(curve, radius):
        for seg in curve:
            for q in range(4):
                c, s = math.cos(q * math.pi / 2), math.sin(q * math.pi / 2)
                ring = [(a * c - b * s, a * s + b * c) for a, b in arc]

                def at(u, v, seg=seg, ring=ring):
                    centre = bezier(seg, u)
                    t = norm(bezier_d(seg, u))
                    n1 = norm(cross(t, [0.0, 0.0, 1.0]))
                    n2 = cross(t, n1)
                    x, y = bezier(ring, v)
                    r = radius(u)
                    return add(centre, add(mul(n1, r * x), mul(n2, r * y)))

                h = 1e-4
                patch(m, at, lambda u, v, at=at: mul(sub(at(u, min(v + h, 1)), at(u, max(v - h, 0))), 1 / (2 * h)),
                      lambda u, v, at=at: mul(sub(at(min(u + h, 1), v), at(max(u - h, 0), v)), 1 / (2 * h)))

    tube([[(-1.8, 1.6, 0.0), (-2.7, 1.8, 0.0), (-2.9, 0.8, 0.0), (-1.8, 0.5, 0.0)]], lambda u: 0.14)
    tube([[(1.8, 0.7, 0.0), (2.5, 0.9, 0.0), (2.4, 1.8, 0.0), (3.0, 2.1, 0.0)]], lambda u: 0.32 - 0.2 * u)
    sc.mesh('vessel', m)
    sc.instance('vessel', 'china')
    return sc


def tetra():
    sc = Scene('tetra', camera=[1.0, 1.2, 2.4], look_at=[0.0, 0.25, 0.0], fov=45,
               background=[0.078, 0.361, 0.753], lights=[[-3.0, 6.0, 5.0]])
    sc.material('stone', Material([0.75, 0.3, 0.25], specular=0.3, shininess=12))
    m = Mesh()
    s = 1.0
    corners = [[0.0, s * math.sqrt(6) / 3 * 1.5, 0.0]]
    for k in range(3):
        a = 2 * math.pi * k / 3
        corners.append([s * math.cos(a), -s * 0.5, s * math.sin(a)])

    def split(c, level):
        if level == 0:
            v = [m.vertex(p) for p in c]
            for a, b, d in ((0, 1, 2), (0, 2, 3), (0, 3, 1), (1, 3, 2)):
                m.triangle(v[a], v[b], v[d])
            return
        for i in range(4):
            split([mul(add(c[i], c[j]), 0.5) for j in range(4)], level - 1)

    split(corners, 6)
    sc.mesh('fractal', m)
    sc.instance('fractal', 'stone')
    return sc


def tree():
    sc = Scene('tree', camera=[0.0, 3.0, 9.5], look_at=[0.0, 2.6, 0.0], fov=45,
               background=[0.6, 0.75, 0.95], lights=[[-8.0, 12.0, 10.0], [6.0, 9.0, 6.0]])
    sc.material('ground', Material([0.3, 0.5, 0.2]))
    sc.material('bark', Material([0.35, 0.22, 0.12]))
    sc.material('leaf', Material([0.2, 0.55, 0.15], specular=0.3, shininess=20))
    sc.plane(0.0, 'ground')
    rng = random.Random(5)

    def branch(base, d, length, radius, level):
        tip = add(base, mul(d, length))
        sc.cylinder(base, tip, radius, 'bark')
        sc.sphere(tip, radius, 'bark')
        if level == 0:
            for _ in range(2):
                sc.sphere(add(tip, [rng.uniform(-0.15, 0.15) for _ in range(3)]), 0.12, 'leaf')
            return
        u, w = frame(d)
        spin = rng.uniform(0, 2 * math.pi)
        for k in range(3):
            a = spin + 2 * math.pi * k / 3
            e = math.radians(rng.uniform(30, 45))
            nd = norm(add(mul(d, math.cos(e)), add(mul(u, math.sin(e) * math.cos(a)), mul(w, math.sin(e) * math.sin(a)))))
            branch(tip, nd, length * 0.72, radius * 0.68, level - 1)

    branch([0.0, 0.0, 0.0], [0.0, 1.0, 0.0], 1.6, 0.16, 6)
    return sc


SCENES = {
    'flake7k': lambda: flake(4, 'flake7k'),
    'flake66k': lambda: flake(5, 'flake66k'),
    'rings': rings,
    'gears': gears,
    'mountain': mountain,
    'teapot': teapot,
    'tetra': tetra,
    'tree': tree,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('-o', '--out', default=os.path.join(ROOT, 'target', 'procedural'))
    ap.add_argument('scenes', nargs='*', default=list(SCENES))
    a = ap.parse_args()
    for name in a.scenes:
        sc = SCENES[name]()
        sc.write(a.out)
        tris = sum(len(sc.meshes[o[1]].triangles) for o in sc.objects if o[0] == 'mesh')
        print(f'{name}: {len(sc.objects)} objects, {tris} triangles in instances, {len(sc.lights)} lights -> '
              f'{a.out}/{name}.toml, {name}.pov')


if __name__ == '__main__':
    main()
