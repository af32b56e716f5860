"""Blender 3.4 Cycles side of bench/bake.sh: a tangent-space normal-map bake, high -> low.

  blender -b --factory-startup --python bench/blender_bake.py -- HIGH.obj LOW_UV.obj OUT.png RES
          [--cage-fraction F] [--threads N] [--margin PX]

Settings (the same as the reference numbers in the bake issue): Cycles on the CPU, 1 sample,
denoising off, bake type NORMAL in TANGENT space (MikkTSpace on LOW's first UV map, +X +Y +Z =
OpenGL), selected (HIGH) to active (LOW), cage_extrusion = F (default 0.01) x LOW's bounding-box
diagonal, max_ray_distance 0 (rays from the extruded surface inward are unlimited), margin PX
(default 16) texels, 8-bit non-colour PNG. Both meshes are smooth-shaded; normals an OBJ carries
('vn') are kept as Blender's custom normals, which is what its importer does. Axes pass through
unchanged (forward = Y, up = Z), so positions are those of the files. THREADS 0 (default) lets
Cycles use every core.

Prints 'IMPORT_SECONDS s' (both OBJ imports), 'BAKE_SECONDS s' (bpy.ops.object.bake alone),
'SAVE_SECONDS s', 'TOTAL_SECONDS s' (script start to PNG written; Blender's own start-up before
the script is not in it) and one 'BAKE_RESULT {json}' line with all of it.
"""
import argparse
import json
import sys
import time

import bpy
from mathutils import Vector

T_START = time.perf_counter()


def parse_args():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    p = argparse.ArgumentParser(prog='blender_bake.py')
    p.add_argument('high')
    p.add_argument('low')
    p.add_argument('out_png')
    p.add_argument('resolution', type=int)
    p.add_argument('--cage-fraction', type=float, default=0.01)
    p.add_argument('--threads', type=int, default=0)
    p.add_argument('--margin', type=int, default=16)
    return p.parse_args(argv)


def import_obj(path, name):
    """Imports one OBJ as a single smooth-shaded mesh object called `name` (parts joined)."""
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=path, forward_axis='Y', up_axis='Z')
    new = [o for o in bpy.data.objects if o not in before and o.type == 'MESH']
    if not new:
        sys.exit('blender_bake.py: no mesh in ' + path)
    bpy.ops.object.select_all(action='DESELECT')
    for o in new:
        o.select_set(True)
    bpy.context.view_layer.objects.active = new[0]
    if len(new) > 1:
        bpy.ops.object.join()
    obj = bpy.context.view_layer.objects.active
    obj.name = name
    polys = obj.data.polygons
    polys.foreach_set('use_smooth', [True] * len(polys))
    obj.data.update()
    return obj


def bbox_diagonal(obj):
    """Length of the world-space axis-aligned bounding box diagonal of `obj`'s vertices."""
    co = [0.0] * (3 * len(obj.data.vertices))
    obj.data.vertices.foreach_get('co', co)
    m = obj.matrix_world
    pts = [m @ Vector(co[i:i + 3]) for i in range(0, len(co), 3)]
    lo = [min(p[k] for p in pts) for k in range(3)]
    hi = [max(p[k] for p in pts) for k in range(3)]
    return sum((hi[k] - lo[k]) ** 2 for k in range(3)) ** 0.5


def bake_target(obj, res):
    """A res x res 8-bit non-colour image on an image-texture node that is active in `obj`'s only
    material: where Cycles writes the bake."""
    img = bpy.data.images.new('normal', width=res, height=res, alpha=False, float_buffer=False)
    img.colorspace_settings.name = 'Non-Color'
    mat = bpy.data.materials.new('bake')
    mat.use_nodes = True
    node = mat.node_tree.nodes.new('ShaderNodeTexImage')
    node.image = img
    mat.node_tree.nodes.active = node
    obj.data.materials.clear()
    obj.data.materials.append(mat)
    return img


def main():
    a = parse_args()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    t = time.perf_counter()
    high = import_obj(a.high, 'high')
    low = import_obj(a.low, 'low')
    t_import = time.perf_counter() - t
    if not low.data.uv_layers:
        sys.exit('blender_bake.py: LOW has no UVs: ' + a.low)
    diag = bbox_diagonal(low)
    cage = a.cage_fraction * diag
    img = bake_target(low, a.resolution)

    scene = bpy.context.scene
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = 1
    # Debian's Blender has no OpenImageDenoise; left on, Cycles bakes a flat grey image.
    scene.cycles.use_denoising = False
    if a.threads > 0:
        scene.render.threads_mode = 'FIXED'
        scene.render.threads = a.threads
    bake = scene.render.bake
    bake.margin = a.margin
    bake.margin_type = 'EXTEND'
    bake.normal_space = 'TANGENT'
    bake.normal_r, bake.normal_g, bake.normal_b = 'POS_X', 'POS_Y', 'POS_Z'

    bpy.ops.object.select_all(action='DESELECT')
    high.select_set(True)
    low.select_set(True)
    bpy.context.view_layer.objects.active = low
    print('blender_bake.py: high %d faces, low %d faces, %dx%d, cage extrusion %.6g (%.4g x diagonal %.6g), '
          'threads %d' % (len(high.data.polygons), len(low.data.polygons), a.resolution, a.resolution, cage,
                          a.cage_fraction, diag, scene.render.threads), flush=True)
    t = time.perf_counter()
    bpy.ops.object.bake(type='NORMAL', normal_space='TANGENT', use_selected_to_active=True,
                        cage_extrusion=cage, max_ray_distance=0.0, margin=a.margin, use_clear=True)
    t_bake = time.perf_counter() - t
    t = time.perf_counter()
    img.filepath_raw = a.out_png
    img.file_format = 'PNG'
    img.save()
    t_save = time.perf_counter() - t
    t_total = time.perf_counter() - T_START
    print('IMPORT_SECONDS %.6f' % t_import)
    print('BAKE_SECONDS %.6f' % t_bake)
    print('SAVE_SECONDS %.6f' % t_save)
    print('TOTAL_SECONDS %.6f' % t_total)
    print('BAKE_RESULT ' + json.dumps({
        'high_faces': len(high.data.polygons), 'low_faces': len(low.data.polygons), 'resolution': a.resolution,
        'cage_extrusion': cage, 'low_diagonal': diag, 'threads': scene.render.threads, 'import_s': t_import,
        'bake_s': t_bake, 'save_s': t_save, 'total_s': t_total}), flush=True)


main()
