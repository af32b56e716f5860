"""Blender's MikkTSpace tangents as a reference for texforge::compute_tangents (Debian's blender 3.4.1).

blender -b --factory-startup --python bench/blender_tangents.py -- IN.obj OUT.txt [mirror] [decimate=RATIO]

Imports IN.obj (uvs from the file, else Smart UV Project), triangulates, shades smooth (Blender's own angle-weighted
vertex normals; no auto smooth), runs Mesh.calc_tangents() on the first uv map and writes
  v X Y Z                                  one per vertex
  c VERTEX U V NX NY NZ TX TY TZ SIGN      one per loop, three per triangle, in polygon order
With 'mirror', every uv of a vertex with x < 0 is reflected (u -> 1 - u) first, so the left half is
a mirrored island (seam vertices keep their uv only when their u is 0.5).
With 'decimate=RATIO', a collapse Decimate modifier (uvs kept) is applied first.
bench/tangents_compare reads OUT.txt, runs compute_tangents on the same corner values and compares.
"""
import sys

import bmesh
import bpy

argv = sys.argv[sys.argv.index('--') + 1:]
src, out = argv[0], argv[1]
mirror = 'mirror' in argv[2:]
ratio = [float(a.split('=')[1]) for a in argv[2:] if a.startswith('decimate=')]

bpy.ops.wm.read_factory_settings(use_empty=True)
bpy.ops.wm.obj_import(filepath=src, forward_axis='Y', up_axis='Z')
objs = [o for o in bpy.context.scene.objects if o.type == 'MESH']
bpy.ops.object.select_all(action='DESELECT')
for o in objs:
    o.select_set(True)
bpy.context.view_layer.objects.active = objs[0]
if len(objs) > 1:
    bpy.ops.object.join()
obj = bpy.context.view_layer.objects.active
if ratio:
    mod = obj.modifiers.new('decimate', 'DECIMATE')
    mod.ratio = ratio[0]
    bpy.ops.object.modifier_apply(modifier=mod.name)
me = obj.data

bm = bmesh.new()
bm.from_mesh(me)
bmesh.ops.triangulate(bm, faces=[f for f in bm.faces if len(f.verts) > 3])
bm.to_mesh(me)
bm.free()

if not me.uv_layers:  # no uvs in the file: Blender's Smart UV Project (many islands and seams)
    bpy.ops.object.mode_set(mode='EDIT')
    bpy.ops.mesh.select_all(action='SELECT')
    bpy.ops.uv.smart_project(angle_limit=1.15192, island_margin=0.01)
    bpy.ops.object.mode_set(mode='OBJECT')
if me.has_custom_normals:
    me.free_normals_split()
me.use_auto_smooth = False
for p in me.polygons:
    p.use_smooth = True
uv = me.uv_layers[0]
if mirror:
    for p in me.polygons:
        for li in p.loop_indices:
            if me.vertices[me.loops[li].vertex_index].co.x < 0:
                d = uv.data[li].uv
                uv.data[li].uv = (1.0 - d[0], d[1])
name = uv.name
me.calc_tangents(uvmap=name)
uv = me.uv_layers[name]  # calc_tangents reallocates the loop layers: fetch it again

with open(out, 'w') as f:
    for v in me.vertices:
        f.write('v %.9g %.9g %.9g\n' % tuple(v.co))
    for p in me.polygons:
        for li in p.loop_indices:
            l = me.loops[li]
            t = tuple(uv.data[li].uv)
            f.write('c %d %.9g %.9g %.9g %.9g %.9g %.9g %.9g %.9g %g\n' % (
                l.vertex_index, t[0], t[1], *tuple(l.normal), *tuple(l.tangent), l.bitangent_sign))
print('BLENDER_TANGENTS loops', len(me.loops), 'triangles', len(me.polygons))
