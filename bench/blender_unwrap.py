"""Blender UV unwrap driver for bench/unwrap.sh (Blender 3.4; run by hand, not in CI).

  blender -b --factory-startup --python bench/blender_unwrap.py -- MODE IN.obj OUT.obj [MARGIN] [--weld]

MODE
  smart      Smart UV Project: angle limit 66 degrees, island margin MARGIN as a fraction of the
             UV square (margin_method FRACTION), no area weight, no rescale to bounds.
  abf_seams  IN.obj must carry UVs (bench/unwrap.sh passes texforge's own unwrap output): every
             mesh edge whose two faces disagree on the UVs of its end points becomes a seam, so
             Blender gets exactly texforge's charts; then uv.unwrap(ANGLE_BASED) and
             uv.pack_islands(rotate, margin MARGIN as a fraction).
MARGIN: fraction of the UV square between islands; bench/unwrap.sh passes texforge's
padding / resolution (2 / 1024 by default).

--weld: before unwrapping, merge vertices with bit-identical positions (for OBJ files whose writer
split vertices along UV seams, which would make every chart a separate piece of mesh). Off by
default: texforge's OBJ output keeps its input's vertices, so without --weld Blender unwraps
exactly the mesh texforge unwrapped (some inputs, e.g. teapot, have distinct coincident vertices).

Prints one line 'BLENDER_RESULT {json}' with: faces, vertices, merged (vertices removed by --weld),
seams (edges marked, abf_seams only), unwrap_s (wall clock of the unwrap + pack operators only: no
import, merge, seam marking or export), total_s (script start to after export).
Axes pass through unchanged (import and export with forward Y, up Z).
"""
import json
import math
import sys
import time

import bmesh
import bpy

T_START = time.perf_counter()


def parse_args():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    weld = '--weld' in argv
    argv = [a for a in argv if a != '--weld']
    if len(argv) not in (3, 4) or argv[0] not in ('smart', 'abf_seams'):
        sys.exit(__doc__)
    return argv[0], argv[1], argv[2], float(argv[3]) if len(argv) == 4 else 2.0 / 1024.0, weld


def import_one_mesh(path):
    """Imports an OBJ and returns one active, selected mesh object (joining several objects)."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.wm.obj_import(filepath=path, forward_axis='Y', up_axis='Z')
    meshes = [o for o in bpy.context.scene.objects if o.type == 'MESH']
    if not meshes:
        sys.exit('no mesh in ' + path)
    for o in meshes:
        o.select_set(True)
    bpy.context.view_layer.objects.active = meshes[0]
    if len(meshes) > 1:
        bpy.ops.object.join()
    return bpy.context.view_layer.objects.active


def merge_identical_vertices(bm):
    """Merges vertices whose coordinates are bit-identical (not 'close': exactly equal)."""
    first = {}
    targetmap = {}
    for v in bm.verts:
        key = tuple(v.co)
        if key in first:
            targetmap[v] = first[key]
        else:
            first[key] = v
    if targetmap:
        bmesh.ops.weld_verts(bm, targetmap=targetmap)
    return len(targetmap)


def mark_seams_from_uv_discontinuities(bm):
    """Marks every manifold edge whose two faces give different UVs to its end points."""
    uv = bm.loops.layers.uv.active
    if uv is None:
        sys.exit('abf_seams needs an input OBJ with UVs')
    marked = 0
    for e in bm.edges:
        e.seam = False
        if len(e.link_loops) != 2:
            continue  # boundary (or non-manifold) edge: already a cut for the unwrapper
        uvs = []
        for loop in e.link_loops:  # loop starts at loop.vert and runs along e to loop.link_loop_next.vert
            uvs.append({loop.vert.index: tuple(loop[uv].uv), loop.link_loop_next.vert.index:
                        tuple(loop.link_loop_next[uv].uv)})
        if uvs[0] != uvs[1]:
            e.seam = True
            marked += 1
    return marked


def main():
    mode, inp, outp, margin, weld = parse_args()
    obj = import_one_mesh(inp)
    me = obj.data
    bm = bmesh.new()
    bm.from_mesh(me)
    merged = merge_identical_vertices(bm) if weld else 0
    bm.verts.index_update()
    seams = mark_seams_from_uv_discontinuities(bm) if mode == 'abf_seams' else 0
    bm.to_mesh(me)
    bm.free()
    if len(me.uv_layers) == 0:
        me.uv_layers.new(name='UVMap')

    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    t0 = time.perf_counter()
    if mode == 'smart':
        bpy.ops.uv.smart_project(angle_limit=math.radians(66.0), margin_method='FRACTION', island_margin=margin,
                                 area_weight=0.0, correct_aspect=True, scale_to_bounds=False)
    else:
        bpy.ops.uv.unwrap(method='ANGLE_BASED', fill_holes=True, correct_aspect=True, margin_method='FRACTION',
                          margin=margin)
        bpy.ops.uv.select_all(action='SELECT')
        bpy.ops.uv.pack_islands(rotate=True, margin_method='FRACTION', margin=margin)
    unwrap_s = time.perf_counter() - t0
    bpy.ops.object.mode_set(mode='OBJECT')

    bpy.ops.wm.obj_export(filepath=outp, export_selected_objects=True, export_uv=True, export_normals=False,
                          export_materials=False, export_triangulated_mesh=False, forward_axis='Y', up_axis='Z',
                          apply_modifiers=False)
    result = {'mode': mode, 'faces': len(me.polygons), 'vertices': len(me.vertices), 'merged': merged,
              'seams': seams, 'unwrap_s': unwrap_s, 'total_s': time.perf_counter() - T_START}
    print('BLENDER_RESULT ' + json.dumps(result), flush=True)


main()
