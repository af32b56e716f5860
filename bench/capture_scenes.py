"""Blender 3.4 (Cycles, CPU) side of bench/capture_scenes.sh: turntable rings of objects with
through-holes and concavities on realistic backdrops, for the capture benchmark (issue 13).

  blender -b --factory-startup --python bench/capture_scenes.py -- SCENE OUT_DIR
          [--views 16] [--size 640x480] [--samples 16] [--threads 2] [--plates auto|all|none] [--only K]

SCENE is one of SCENES below (--list prints them). OUT_DIR receives:
  cameras.json   texforge's JSON cameras (texforge-cameras-1: x_cam = R X + t, OpenCV axes, centre
                 of the top-left pixel at (0.5, 0.5)), one per image, in the OBJECT's frame, y up
  images/NNN.png the photos (RGB 8-bit)
  masks/NNN.png  reference silhouettes (255 = object), from a second render of the object alone
                 (backdrop hidden, transparent film, alpha >= 0.5): independent of texforge
  background/NNN.png  clean plates: the same view without the object (no object, no shadow);
                 by default only for turntable rigs (one render per elevation: the camera stays)
  truth.obj      the true mesh in the cameras' frame (y up, sits on y = 0)
  truth_surface.xyz   points sampled on truth.obj's exterior (a point counts when a ray from it
                 in one of 26 directions escapes the mesh): what a capture can see; interior
                 surfaces of multi-part meshes (the teapot's) are left out
  scene.json     what the scene is (object, backdrop, rig, truth genus, render settings, seconds)
  README.md      the same in words

Two rigs: 'orbit' (a static scene, the camera moves around it, as the Middlebury rings were shot)
and 'turntable' (camera, lights and backdrop fixed, the object turns: product photography on a
sweep; the backdrop then looks the same in every view of one elevation). Views: half on a low
ring (elevation 15 deg), half on a high ring (40 deg), the high ring offset by half a step.
Blender's world is z up; files are written in y up (x, z, -y), as texforge's own frames are.
Debian's Blender has no OpenImageDenoise: no denoising, so few samples look like sensor noise.
Measured on the shared 2 cores (load 5-15): 10-16 min per scene at 16 samples, 9-12 min at 8.
"""
import argparse
import json
import math
import os
import random
import shutil
import sys
import time

import bmesh
import bpy
from mathutils import Matrix, Vector
from mathutils.bvhtree import BVHTree

T0 = time.perf_counter()

# Scenes: object, its material, backdrop, rig, the true solid's genus (through-holes).
SCENES = {
    'teapot_cloth': dict(obj='teapot', material='ceramic', backdrop='cloth', rig='orbit', genus=1,
                         note='teapot (handle: one through-hole) with a painted glaze on dark draped cloth, hard key light'),
    'bowl_sweep': dict(obj='bowl', material='wood', backdrop='sweep', rig='turntable', genus=0,
                       note='open wooden bowl (concave) on a light sweep, soft light, turntable'),
    'chair_cloth': dict(obj='chair', material='wood_dark', backdrop='cloth', rig='orbit', genus=3,
                        note='chair-like shape (gaps in the back, under the seat, a front stretcher) in dark wood on dark cloth'),
    'chair_sweep': dict(obj='chair', material='wood', backdrop='sweep', rig='turntable', genus=3,
                        note='chair-like shape in light wood on a light sweep, turntable'),
    'teapot_plain_sweep': dict(obj='teapot', material='plain', backdrop='sweep', rig='turntable', genus=1,
                               note='plain glossy red teapot (no texture) on a light sweep, turntable'),
    'bowl_cloth': dict(obj='bowl', material='ceramic', backdrop='cloth', rig='orbit', genus=0,
                       note='glazed bowl (concave) on dark draped cloth'),
}
TEAPOT = os.environ.get('TEAPOT_OBJ', '/work/shared/data/meshes/teapot/teapot.obj')


def parse_args():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    p = argparse.ArgumentParser(prog='capture_scenes.py')
    p.add_argument('scene', nargs='?')
    p.add_argument('out', nargs='?')
    p.add_argument('--views', type=int, default=16)
    p.add_argument('--size', default='640x480')
    p.add_argument('--samples', type=int, default=16)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--plates', choices=('auto', 'all', 'none'), default='auto',
                   help='clean plates: auto = turntable rigs only (one per elevation), all = every view too')
    p.add_argument('--only', type=int, default=-1, help='render only view K (for tests of the settings)')
    p.add_argument('--list', action='store_true')
    a = p.parse_args(argv)
    if a.list:
        for k, v in SCENES.items():
            print(k, ':', v['note'])
        sys.exit(0)
    if a.scene not in SCENES or not a.out:
        sys.exit('capture_scenes.py: SCENE OUT_DIR needed; SCENE one of ' + ', '.join(SCENES))
    return a


# ---------------------------------------------------------------------------------------- objects
def mesh_object(name, bm):
    me = bpy.data.meshes.new(name)
    bm.to_mesh(me)
    bm.free()
    ob = bpy.data.objects.new(name, me)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def make_teapot():
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=TEAPOT, forward_axis='NEGATIVE_Z', up_axis='Y')
    new = [o for o in bpy.data.objects if o not in before and o.type == 'MESH']
    bpy.ops.object.select_all(action='DESELECT')
    for o in new:
        o.select_set(True)
    bpy.context.view_layer.objects.active = new[0]
    if len(new) > 1:
        bpy.ops.object.join()
    ob = bpy.context.view_layer.objects.active
    bpy.ops.object.transform_apply(location=True, rotation=True, scale=True)
    vs = [v.co for v in ob.data.vertices]
    lo = Vector((min(v.x for v in vs), min(v.y for v in vs), min(v.z for v in vs)))
    hi = Vector((max(v.x for v in vs), max(v.y for v in vs), max(v.z for v in vs)))
    s = 1.1 / (hi - lo).length
    c = (lo + hi) / 2
    ob.data.transform(Matrix.Diagonal((s, s, s, 1)) @ Matrix.Translation((-c.x, -c.y, -lo.z)))
    ob.data.polygons.foreach_set('use_smooth', [True] * len(ob.data.polygons))
    ob.name = 'object'
    return ob


def make_bowl(R=0.5, H=0.34, th=0.03, rf=0.14, seg=96, n=28):
    """A lathed open bowl with a wall thickness: closed two-manifold, genus 0, concave."""
    outer = [(rf + (R - rf) * i / n, H * (i / n) ** 1.6) for i in range(n + 1)]
    outer = [(rf * j / 4, 0.0) for j in range(1, 4)] + outer
    ri = R - th
    inner = [(ri - (ri - rf) * i / n, th + (H - th) * (1 - i / n) ** 1.6) for i in range(n + 1)]
    inner += [(rf * j / 4, th) for j in range(3, 0, -1)]
    prof = outer + [(R - th / 2, H + th * 0.45)] + inner  # rounded lip point between the walls
    bm = bmesh.new()
    rings = []
    for (r, z) in prof:
        ring = [bm.verts.new((r * math.cos(2 * math.pi * k / seg), r * math.sin(2 * math.pi * k / seg), z))
                for k in range(seg)]
        rings.append(ring)
    bottom = bm.verts.new((0, 0, 0))
    top = bm.verts.new((0, 0, th))
    for a, b in zip(rings, rings[1:]):
        for k in range(seg):
            bm.faces.new((a[k], a[(k + 1) % seg], b[(k + 1) % seg], b[k]))
    for k in range(seg):
        bm.faces.new((bottom, rings[0][(k + 1) % seg], rings[0][k]))
        bm.faces.new((top, rings[-1][k], rings[-1][(k + 1) % seg]))
    bmesh.ops.recalc_face_normals(bm, faces=bm.faces)
    ob = mesh_object('object', bm)
    ob.data.polygons.foreach_set('use_smooth', [True] * len(ob.data.polygons))
    return ob


def box(name, lo, hi):
    bm = bmesh.new()
    bmesh.ops.create_cube(bm, size=1.0)
    c = [(l + h) / 2 for l, h in zip(lo, hi)]
    s = [h - l for l, h in zip(lo, hi)]
    for v in bm.verts:
        v.co = Vector((c[0] + v.co.x * s[0], c[1] + v.co.y * s[1], c[2] + v.co.z * s[2]))
    return mesh_object(name, bm)


def make_chair():
    """Seat, four legs, back posts with a top and a middle rail, a front stretcher, unioned into one
    closed mesh: genus 3 (two gaps in the back, one between the stretcher, the front legs and the
    seat). The gap under the seat is background seen through, not a handle (the floor closes it)."""
    W, D, L = 0.6, 0.55, 0.055  # seat width (x), depth (y), leg side
    parts = [box('seat', (-W / 2, -D / 2, 0.46), (W / 2, D / 2, 0.52))]
    for sx in (-1, 1):
        x0 = sx * (W / 2 - 0.025) - L / 2
        parts.append(box('front_leg', (x0, -D / 2 + 0.025 - L / 2, 0.0), (x0 + L, -D / 2 + 0.025 + L / 2, 0.49)))
        parts.append(box('back_post', (x0, D / 2 - 0.025 - L / 2, 0.0), (x0 + L, D / 2 - 0.025 + L / 2, 1.12)))
    yb = D / 2 - 0.025
    parts.append(box('top_rail', (-W / 2 + 0.01, yb - 0.018, 0.98), (W / 2 - 0.01, yb + 0.018, 1.07)))
    parts.append(box('mid_rail', (-W / 2 + 0.01, yb - 0.014, 0.72), (W / 2 - 0.01, yb + 0.014, 0.77)))
    yf = -D / 2 + 0.025
    parts.append(box('stretcher', (-W / 2 + 0.01, yf - 0.016, 0.13), (W / 2 - 0.01, yf + 0.016, 0.17)))
    base = parts[0]
    for p in parts[1:]:
        m = base.modifiers.new('u', 'BOOLEAN')
        m.operation = 'UNION'
        m.solver = 'EXACT'
        m.object = p
        bpy.context.view_layer.objects.active = base
        bpy.ops.object.modifier_apply(modifier=m.name)
        bpy.data.objects.remove(p)
    # A small bevel-free shape: flat shaded boxes; triangulate for a clean export.
    bm = bmesh.new()
    bm.from_mesh(base.data)
    bmesh.ops.triangulate(bm, faces=bm.faces)
    bm.to_mesh(base.data)
    bm.free()
    base.name = 'object'
    return base


# -------------------------------------------------------------------------------------- materials
def nodes_material(name):
    m = bpy.data.materials.new(name)
    m.use_nodes = True
    nt = m.node_tree
    bsdf = nt.nodes['Principled BSDF']
    return m, nt, bsdf


def ramp(nt, stops):
    r = nt.nodes.new('ShaderNodeValToRGB')
    el = r.color_ramp.elements
    while len(el) < len(stops):
        el.new(0.5)
    for e, (pos, col) in zip(el, stops):
        e.position = pos
        e.color = (*col, 1.0)
    return r


def texcoord(nt, scale):
    tc = nt.nodes.new('ShaderNodeTexCoord')
    mp = nt.nodes.new('ShaderNodeMapping')
    mp.inputs['Scale'].default_value = (scale, scale, scale)
    nt.links.new(tc.outputs['Object'], mp.inputs['Vector'])
    return mp.outputs['Vector']


def material(kind):
    m, nt, bsdf = nodes_material(kind)
    L = nt.links.new
    if kind == 'plain':
        bsdf.inputs['Base Color'].default_value = (0.62, 0.07, 0.05, 1)
        bsdf.inputs['Roughness'].default_value = 0.3
        return m
    if kind == 'ceramic':  # painted glaze: blotches of several colours plus dots
        co = texcoord(nt, 5.0)
        nz = nt.nodes.new('ShaderNodeTexNoise')
        nz.inputs['Scale'].default_value = 2.5
        nz.inputs['Detail'].default_value = 4.0
        L(co, nz.inputs['Vector'])
        r = ramp(nt, [(0.3, (0.05, 0.18, 0.45)), (0.45, (0.85, 0.75, 0.45)), (0.55, (0.75, 0.2, 0.08)),
                      (0.7, (0.1, 0.45, 0.25))])
        L(nz.outputs['Fac'], r.inputs['Fac'])
        vo = nt.nodes.new('ShaderNodeTexVoronoi')
        vo.inputs['Scale'].default_value = 9.0
        L(co, vo.inputs['Vector'])
        dots = nt.nodes.new('ShaderNodeMath')
        dots.operation = 'LESS_THAN'
        dots.inputs[1].default_value = 0.12
        L(vo.outputs['Distance'], dots.inputs[0])
        mix = nt.nodes.new('ShaderNodeMixRGB')
        mix.inputs['Color2'].default_value = (0.95, 0.93, 0.88, 1)
        L(dots.outputs[0], mix.inputs['Fac'])
        L(r.outputs['Color'], mix.inputs['Color1'])
        L(mix.outputs['Color'], bsdf.inputs['Base Color'])
        bsdf.inputs['Roughness'].default_value = 0.25
        return m
    if kind in ('wood', 'wood_dark'):
        co = texcoord(nt, 3.0)
        wv = nt.nodes.new('ShaderNodeTexWave')
        wv.wave_type = 'RINGS'
        wv.inputs['Scale'].default_value = 2.0
        wv.inputs['Distortion'].default_value = 6.0
        wv.inputs['Detail'].default_value = 3.0
        L(co, wv.inputs['Vector'])
        if kind == 'wood':
            stops = [(0.0, (0.55, 0.33, 0.15)), (0.5, (0.78, 0.55, 0.3)), (1.0, (0.4, 0.22, 0.09))]
        else:
            stops = [(0.0, (0.06, 0.03, 0.015)), (0.5, (0.16, 0.08, 0.035)), (1.0, (0.035, 0.02, 0.01))]
        r = ramp(nt, stops)
        L(wv.outputs['Fac'], r.inputs['Fac'])
        L(r.outputs['Color'], bsdf.inputs['Base Color'])
        bsdf.inputs['Roughness'].default_value = 0.45
        return m
    if kind == 'cloth':  # dark fabric: sheen, a fine weave bump
        bsdf.inputs['Base Color'].default_value = (0.006, 0.006, 0.008, 1)
        bsdf.inputs['Roughness'].default_value = 0.8
        bsdf.inputs['Sheen'].default_value = 0.1
        co = texcoord(nt, 60.0)
        nz = nt.nodes.new('ShaderNodeTexNoise')
        nz.inputs['Scale'].default_value = 4.0
        L(co, nz.inputs['Vector'])
        bump = nt.nodes.new('ShaderNodeBump')
        bump.inputs['Strength'].default_value = 0.25
        L(nz.outputs['Fac'], bump.inputs['Height'])
        L(bump.outputs['Normal'], bsdf.inputs['Normal'])
        return m
    if kind == 'sweep':
        bsdf.inputs['Base Color'].default_value = (0.8, 0.8, 0.78, 1)
        bsdf.inputs['Roughness'].default_value = 0.85
        return m
    raise ValueError(kind)


# -------------------------------------------------------------------------------------- backdrops
def make_cloth(clear_radius):
    """A large dark cloth with folds: a subdivided plane displaced by random sinusoidal folds whose
    height grows with the distance from the object's footprint (flat within clear_radius, so the
    object stands on it), plus a few ridges running towards the object."""
    rnd = random.Random(13)
    bm = bmesh.new()
    bmesh.ops.create_grid(bm, x_segments=220, y_segments=220, size=5.0)
    waves = [(rnd.uniform(0, math.pi), rnd.uniform(5.0, 11.0), rnd.uniform(0, 6.3), rnd.uniform(0.008, 0.02))
             for _ in range(7)]
    ridges = [(rnd.uniform(0, 2 * math.pi), rnd.uniform(0.04, 0.07)) for _ in range(6)]
    for v in bm.verts:
        x, y = v.co.x, v.co.y
        r = math.hypot(x, y)
        w = min(1.0, max(0.0, (r - clear_radius) / 0.6))
        w = w * w * (3 - 2 * w)
        z = 0.0
        for ang, freq, ph, amp in waves:
            z += amp * math.sin(freq * (x * math.cos(ang) + y * math.sin(ang)) + ph)
        az = math.atan2(y, x)
        for ang, amp in ridges:
            d = math.atan2(math.sin(az - ang), math.cos(az - ang)) * r
            z += amp * math.exp(-(d / 0.07) ** 2) * min(1.0, r)
        v.co.z = w * (z + 0.03)
    ob = mesh_object('backdrop', bm)
    ob.data.polygons.foreach_set('use_smooth', [True] * len(ob.data.polygons))
    ob.data.materials.append(material('cloth'))
    return ob


def make_sweep():
    """A cyclorama: floor (z = 0) from y = -6 to y = 1.8, a quarter circle of radius 1.2 up into a wall
    at y = 3, 8 wide, 5 high."""
    prof = [(y, 0.0) for y in [-6 + 7.8 * i / 20 for i in range(21)]]
    for i in range(1, 17):
        a = math.pi / 2 * i / 16
        prof.append((1.8 + 1.2 * math.sin(a), 1.2 * (1 - math.cos(a))))
    prof += [(3.0, 1.2 + 3.8 * i / 6) for i in range(1, 7)]
    bm = bmesh.new()
    xs = [-4 + 8 * i / 32 for i in range(33)]
    grid = [[bm.verts.new((x, y, z)) for x in xs] for (y, z) in prof]
    for a, b in zip(grid, grid[1:]):
        for i in range(len(xs) - 1):
            bm.faces.new((a[i], a[i + 1], b[i + 1], b[i]))
    ob = mesh_object('backdrop', bm)
    ob.data.polygons.foreach_set('use_smooth', [True] * len(ob.data.polygons))
    ob.data.materials.append(material('sweep'))
    return ob


def area_light(name, loc, target, size, energy, color=(1, 1, 1)):
    ld = bpy.data.lights.new(name, 'AREA')
    ld.size = size
    ld.energy = energy
    ld.color = color
    ob = bpy.data.objects.new(name, ld)
    bpy.context.scene.collection.objects.link(ob)
    ob.location = loc
    ob.rotation_euler = (Vector(target) - Vector(loc)).to_track_quat('-Z', 'Y').to_euler()
    return ob


def world(color, strength):
    w = bpy.data.worlds.new('world')
    w.use_nodes = True
    bg = w.node_tree.nodes['Background']
    bg.inputs['Color'].default_value = (*color, 1)
    bg.inputs['Strength'].default_value = strength
    bpy.context.scene.world = w


# ------------------------------------------------------------------------------------------ rig
def look_at(cam, loc, target):
    cam.location = loc
    cam.rotation_euler = (Vector(target) - Vector(loc)).to_track_quat('-Z', 'Y').to_euler()


def ring(views):
    """(azimuth, elevation) in degrees: half at 15 deg, half at 40 deg offset by half a step."""
    lo = views - views // 2
    hi = views // 2
    out = [(360.0 * k / lo, 15.0) for k in range(lo)]
    out += [(360.0 * (k + 0.5) / hi, 40.0) for k in range(hi)]
    return out


# Blender world (z up) -> files (y up): (x, y, z) -> (x, z, -y).
A = Matrix(((1, 0, 0), (0, 0, 1), (0, -1, 0)))


def opencv_camera(cam_ob, obj_ob, W, H):
    """texforge JSON camera of Blender camera cam_ob in obj_ob's frame (then y up)."""
    cam = cam_ob.data
    fx = cam.lens / cam.sensor_width * W  # sensor fit AUTO with W >= H: the width fits
    M = obj_ob.matrix_world.inverted() @ cam_ob.matrix_world  # camera -> object frame (z up)
    Rc2o = M.to_3x3()
    C = M.translation
    Rw2c_bl = Rc2o.transposed()
    flip = Matrix(((1, 0, 0), (0, -1, 0), (0, 0, -1)))  # Blender camera axes -> OpenCV's
    R = flip @ Rw2c_bl @ A.transposed()
    t = -(R @ (A @ C))
    return {'K': [[fx, 0.0, W / 2], [0.0, fx, H / 2], [0.0, 0.0, 1.0]],
            'R': [list(r) for r in R], 't': list(t), 'width': W, 'height': H}


# ---------------------------------------------------------------------------------------- outputs
def export_truth(obj, path):
    bpy.ops.object.select_all(action='DESELECT')
    obj.select_set(True)
    bpy.context.view_layer.objects.active = obj
    bpy.ops.wm.obj_export(filepath=path, export_selected_objects=True, forward_axis='NEGATIVE_Z', up_axis='Y',
                          export_uv=False, export_normals=False, export_materials=False,
                          export_triangulated_mesh=True, apply_modifiers=True)


def exterior_samples(obj, n, path):
    """n area-weighted points on obj's surface that see out of it along one of 26 directions."""
    dg = bpy.context.evaluated_depsgraph_get()
    bm = bmesh.new()
    bm.from_object(obj, dg)
    bmesh.ops.triangulate(bm, faces=bm.faces)
    bm.transform(obj.matrix_world)
    tree = BVHTree.FromBMesh(bm)
    tris = [tuple(v.co.copy() for v in f.verts) for f in bm.faces]
    areas = [f.calc_area() for f in bm.faces]
    bm.free()
    dirs = []
    for i in range(26):  # Fibonacci sphere
        z = 1 - 2 * (i + 0.5) / 26
        r = math.sqrt(1 - z * z)
        a = i * math.pi * (3 - math.sqrt(5))
        dirs.append(Vector((r * math.cos(a), r * math.sin(a), z)))
    rnd = random.Random(7)
    picks = rnd.choices(range(len(tris)), weights=areas, k=n)
    out = []
    for f in picks:
        a, b, c = tris[f]
        u, v = rnd.random(), rnd.random()
        if u + v > 1:
            u, v = 1 - u, 1 - v
        p = a + (b - a) * u + (c - a) * v
        for d in dirs:
            if tree.ray_cast(p + d * 1e-4, d)[0] is None:
                out.append(A @ p)
                break
    with open(path, 'w') as fh:
        for p in out:
            fh.write('%.6f %.6f %.6f\n' % (p.x, p.y, p.z))
    return len(out)


def setup_render(scene, W, H, samples, threads):
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.render.resolution_x, scene.render.resolution_y = W, H
    scene.render.resolution_percentage = 100
    scene.render.threads_mode = 'FIXED'
    scene.render.threads = threads
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = True
    scene.cycles.adaptive_threshold = 0.05
    scene.cycles.max_bounces = 3
    scene.cycles.diffuse_bounces = 1
    scene.cycles.glossy_bounces = 1
    scene.cycles.transmission_bounces = 0
    scene.cycles.transparent_max_bounces = 2
    scene.cycles.caustics_reflective = False
    scene.cycles.caustics_refractive = False
    scene.cycles.use_denoising = False  # Debian's Blender 3.4 has no OpenImageDenoise
    scene.view_settings.view_transform = 'Filmic'
    scene.view_settings.look = 'Medium Contrast'
    scene.render.image_settings.file_format = 'PNG'
    scene.render.image_settings.color_depth = '8'


def mask_compositor(scene, on):
    """Alpha >= 0.5 -> white, as the composite output, for the mask renders."""
    scene.use_nodes = on
    if not on:
        return
    nt = scene.node_tree
    for nd in list(nt.nodes):
        nt.nodes.remove(nd)
    rl = nt.nodes.new('CompositorNodeRLayers')
    gt = nt.nodes.new('CompositorNodeMath')
    gt.operation = 'GREATER_THAN'
    gt.inputs[1].default_value = 0.5
    comp = nt.nodes.new('CompositorNodeComposite')
    comp.use_alpha = False
    nt.links.new(rl.outputs['Alpha'], gt.inputs[0])
    nt.links.new(gt.outputs[0], comp.inputs['Image'])


def render_to(scene, path):
    t = time.perf_counter()
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)
    print('RENDER %s %.1f s' % (path, time.perf_counter() - t), flush=True)


def main():
    a = parse_args()
    spec = SCENES[a.scene]
    W, H = (int(x) for x in a.size.lower().split('x'))
    out = os.path.abspath(a.out)
    for sub in ('images', 'masks', 'background'):
        shutil.rmtree(os.path.join(out, sub), ignore_errors=True)
        os.makedirs(os.path.join(out, sub))
    for ob in list(bpy.data.objects):
        bpy.data.objects.remove(ob)
    scene = bpy.context.scene
    setup_render(scene, W, H, a.samples, a.threads)

    obj = {'teapot': make_teapot, 'bowl': make_bowl, 'chair': make_chair}[spec['obj']]()
    obj.data.materials.clear()
    obj.data.materials.append(material(spec['material']))
    obj.pass_index = 1
    lo = Vector([min(v.co[i] for v in obj.data.vertices) for i in range(3)])
    hi = Vector([max(v.co[i] for v in obj.data.vertices) for i in range(3)])
    radius = max(math.hypot(lo.x, lo.y), math.hypot(hi.x, hi.y), math.hypot(lo.x, hi.y), math.hypot(hi.x, lo.y))
    centre = Vector((0, 0, hi.z / 2))
    size = (hi - lo).length

    os.makedirs(out, exist_ok=True)
    export_truth(obj, os.path.join(out, 'truth.obj'))
    n_ext = exterior_samples(obj, 20000, os.path.join(out, 'truth_surface.xyz'))

    if spec['backdrop'] == 'cloth':
        backdrop = make_cloth(radius + 0.08)
        area_light('key', (1.6, -1.2, 2.4), (0, 0, 0.2), 0.9, 260)
        area_light('rim', (-1.8, 1.5, 1.6), (0, 0, 0.3), 1.5, 90, (0.9, 0.95, 1.0))
        world((0.03, 0.03, 0.035), 0.3)
    else:
        backdrop = make_sweep()
        area_light('key', (-1.5, -1.8, 2.8), (0, 0, 0.2), 3.0, 220)
        area_light('fill', (2.2, -1.0, 1.5), (0, 0.3, 0.3), 2.5, 60)
        world((0.75, 0.75, 0.75), 0.25)

    cam = bpy.data.objects.new('camera', bpy.data.cameras.new('camera'))
    scene.collection.objects.link(cam)
    scene.camera = cam
    cam.data.lens = 35.0
    cam.data.sensor_width = 32.0
    cam.data.sensor_fit = 'HORIZONTAL'
    hfov = 2 * math.atan(cam.data.sensor_width / 2 / cam.data.lens)
    vfov = 2 * math.atan(math.tan(hfov / 2) * H / W)
    dist = size / 2 / math.tan(vfov / 2) * 1.05  # the object fills about half the frame height

    views = ring(a.views)
    cams, t_render, plates = [], 0.0, {}
    for k, (az, el) in enumerate(views):
        if a.only >= 0 and k != a.only:
            continue
        if spec['rig'] == 'orbit':
            obj.rotation_euler = (0, 0, 0)
            azr = math.radians(az)
        else:  # fixed camera at -y, the object turns by -azimuth
            obj.rotation_euler = (0, 0, -math.radians(az))
            azr = -math.pi / 2
        elr = math.radians(el)
        loc = centre + dist * Vector((math.cos(elr) * math.cos(azr), math.cos(elr) * math.sin(azr), math.sin(elr)))
        look_at(cam, loc, centre)
        bpy.context.view_layer.update()
        name = '%03d.png' % k
        c = opencv_camera(cam, obj, W, H)
        c.update({'name': name, 'image': 'images/' + name})
        cams.append(c)
        t = time.perf_counter()
        # photo
        mask_compositor(scene, False)
        scene.render.film_transparent = False
        scene.render.image_settings.color_mode = 'RGB'
        render_to(scene, os.path.join(out, 'images', name))
        t_render += time.perf_counter() - t
        # reference mask: the object alone, transparent film, alpha >= 0.5
        backdrop.hide_render = True
        scene.render.film_transparent = True
        keep = scene.cycles.samples, scene.cycles.max_bounces, scene.cycles.use_denoising
        scene.cycles.samples, scene.cycles.max_bounces, scene.cycles.use_denoising = 16, 0, False
        scene.render.image_settings.color_mode = 'BW'
        scene.view_settings.look = 'None'
        scene.view_settings.view_transform = 'Standard'
        mask_compositor(scene, True)
        render_to(scene, os.path.join(out, 'masks', name))
        scene.view_settings.view_transform = 'Filmic'
        scene.view_settings.look = 'Medium Contrast'
        scene.cycles.samples, scene.cycles.max_bounces, scene.cycles.use_denoising = keep
        backdrop.hide_render = False
        mask_compositor(scene, False)
        # clean plate: no object (turntable: one per elevation, the camera does not move)
        if a.plates == 'all' or (a.plates == 'auto' and spec['rig'] == 'turntable'):
            key = el if spec['rig'] == 'turntable' else k
            dst = os.path.join(out, 'background', name)
            if key in plates:
                shutil.copyfile(plates[key], dst)
            else:
                obj.hide_render = True
                scene.render.film_transparent = False
                scene.render.image_settings.color_mode = 'RGB'
                render_to(scene, dst)
                obj.hide_render = False
                plates[key] = dst
        print('VIEW %d az %.1f el %.1f done at %.1f s' % (k, az, el, time.perf_counter() - T0), flush=True)

    obj.rotation_euler = (0, 0, 0)
    with open(os.path.join(out, 'cameras.json'), 'w') as fh:
        json.dump({'format': 'texforge-cameras-1',
                   'convention': 'x_cam = R X + t (world to camera), OpenCV axes (x right, y down, z forward); '
                                 'centre of the top-left pixel at (0.5, 0.5); dist = OpenCV k1 k2 p1 p2 k3',
                   'images': cams}, fh, indent=1)
    meta = {'scene': a.scene, 'object': spec['obj'], 'material': spec['material'], 'backdrop': spec['backdrop'],
            'rig': spec['rig'], 'truth_genus': spec['genus'], 'note': spec['note'],
            'views': [{'name': c['name'], 'azimuth': v[0], 'elevation': v[1]} for c, v in zip(cams, views)],
            'width': W, 'height': H, 'samples': a.samples, 'threads': a.threads, 'blender': bpy.app.version_string,
            'truth_bbox_diagonal': size, 'exterior_samples': n_ext, 'camera_distance': dist,
            'photo_render_seconds': round(t_render, 1), 'total_seconds': round(time.perf_counter() - T0, 1)}
    with open(os.path.join(out, 'scene.json'), 'w') as fh:
        json.dump(meta, fh, indent=1)
    with open(os.path.join(out, 'README.md'), 'w') as fh:
        fh.write(f"""# {a.scene}

{spec['note']}.

Made by texforge's bench/capture_scenes.sh (bench/capture_scenes.py in Blender {bpy.app.version_string}, Cycles
on the CPU, {a.samples} samples, {W}x{H}); regenerate with `bench/capture_scenes.sh {a.scene}`. The teapot mesh is
the Utah teapot (Martin Newell, 1975; ../shared/data/meshes/teapot); the bowl, the chair and the backdrops are
made by the script (the teapot's terms: its README there, no licence stated by its source).

- `cameras.json`: {len(cams)} cameras, texforge-cameras-1 (x_cam = R X + t, OpenCV axes, pixel centres at +0.5),
  in the object's frame, y up, the object standing on y = 0. Rig: {spec['rig']}
  ({'the camera moves around a static scene' if spec['rig'] == 'orbit' else 'camera, lights and backdrop fixed, the object turns'});
  half the views at elevation 15 deg, half at 40 deg.
- `images/`: the photos. `masks/`: reference silhouettes (255 = object) from a render of the object alone
  (alpha >= 0.5), independent of texforge. `background/`: clean plates (the same views without the object).
- `truth.obj`: the true mesh (genus of the solid: {spec['genus']}); `truth_surface.xyz`: {n_ext} points on its
  exterior for surface distances.
""")
    print('SCENE_DONE %s %.1f s' % (a.scene, time.perf_counter() - T0), flush=True)


main()
