"""Ground truth for weather/'s intrinsic decomposition and shape from shading (Blender 3.4 Cycles).

  blender -b --factory-startup -P bench/weather/make_intrinsic_scenes.py -- OUT_DIR
          [--scenes a,b,...] [--samples N] [--threads N] [--seed-offset K]

Made the way MPI-Sintel's intrinsic set was: the same scene rendered once, with the render passes
giving the true albedo (Diffuse Color) and the true shading (Diffuse Direct + Indirect). Every scene
is a flat-ish weathered-material sample: a 2 x 2 plane (world x, y in [-1, 1]) displaced by a
procedural height (noise / voronoi / bumps) plus a few larger shapes (half-buried spheres, a pipe, a
ridge), purely diffuse (Diffuse BSDF only, no specular, no emission) with an albedo made of
procedural textures only (noise, voronoi, musgrave, colour ramps, mixes: rust patches, stains,
pits). Lights: one sun (known direction, angle 0 = hard shadows) and a world colour (uniform
coloured ambient), plus the diffuse inter-reflections Cycles computes (max 2 diffuse bounces).
Camera: orthographic, straight down (world -z), image up = world +y, so world space IS image space
(x right, y up, z towards the viewer) and the Normal pass (world space in Cycles) is the view-space
normal. Few samples, denoising off, pixel filter 0.01 px (box: no blur across pixels).

Writes OUT_DIR/<scene>/ (see README.md written beside them):
  image.png         the photo: combined pass, sRGB 8-bit RGB (view transform Standard, no dither)
  image.exr         the same, linear f32 RGB
  albedo.exr        Diffuse Color pass, linear f32 RGB (the true albedo)
  albedo.png        the same, sRGB 8-bit (for viewing)
  shading.exr       (Diffuse Direct + Indirect) averaged over R, G, B: linear f32, 1 channel 'Y'
  shading_rgb.exr   Diffuse Direct + Indirect, linear f32 RGB (coloured where the ambient is)
  normal.exr        Normal pass, f32 RGB = (nx, ny, nz) in image space, components in [-1, 1]
  light.json        sun direction (towards the light) in image space, slant, tilt, colours
Prints 'SCENE name seconds' per scene and 'TOTAL_SECONDS s'.
"""
import argparse
import json
import math
import os
import shutil
import sys
import time

import bpy

T_START = time.perf_counter()

# name: resolution, relief, albedo kind, sun slant/tilt (degrees), sun colour/strength, ambient
SCENES = {
    'rust_plate': dict(res=256, relief='noise', albedo='rust', slant=35, tilt=40, sun=(1.0, 1.0, 1.0),
                       strength=3.0, ambient=(0.06, 0.06, 0.06), seed=1),
    'stained_concrete': dict(res=256, relief='voronoi', albedo='concrete', slant=55, tilt=150,
                             sun=(1.0, 0.95, 0.85), strength=3.0, ambient=(0.05, 0.07, 0.12), seed=2),
    'pitted_copper': dict(res=256, relief='pits', albedo='patina', slant=45, tilt=265, sun=(1.0, 1.0, 1.0),
                          strength=3.0, ambient=(0.08, 0.08, 0.08), seed=3),
    'raking_rust': dict(res=256, relief='ridges', albedo='rust_spots', slant=70, tilt=5, sun=(1.0, 0.97, 0.92),
                        strength=3.5, ambient=(0.04, 0.05, 0.08), seed=4),
    'overhead_lichen': dict(res=256, relief='noise_fine', albedo='lichen', slant=12, tilt=300,
                            sun=(1.0, 1.0, 1.0), strength=2.5, ambient=(0.10, 0.09, 0.06), seed=5),
    'peeling_paint_512': dict(res=512, relief='bumps', albedo='paint', slant=50, tilt=115, sun=(1.0, 1.0, 1.0),
                              strength=3.0, ambient=(0.06, 0.06, 0.07), seed=6),
}


def parse_args():
    argv = sys.argv[sys.argv.index('--') + 1:] if '--' in sys.argv else []
    p = argparse.ArgumentParser(prog='make_intrinsic_scenes.py')
    p.add_argument('out_dir')
    p.add_argument('--scenes', default=','.join(SCENES))
    p.add_argument('--samples', type=int, default=48)
    p.add_argument('--threads', type=int, default=2)
    p.add_argument('--seed-offset', type=int, default=0,
                   help='other noise patches and shape placements, same recipes (held-out scenes)')
    return p.parse_args(argv)


def clear_scene():
    for o in list(bpy.data.objects):
        bpy.data.objects.remove(o, do_unlink=True)
    for coll in (bpy.data.meshes, bpy.data.materials, bpy.data.textures, bpy.data.lights, bpy.data.cameras,
                 bpy.data.worlds, bpy.data.images):
        for b in list(coll):
            coll.remove(b)


# ---- geometry --------------------------------------------------------------------------------------

def blender_texture(name, kind, **kw):
    t = bpy.data.textures.new(name, kind)
    for k, v in kw.items():
        setattr(t, k, v)
    return t


RELIEF_ORIGIN = [None]  # an empty whose position shifts the relief textures (--seed-offset)


def add_displace(obj, tex, strength, mid=0.5):
    m = obj.modifiers.new(tex.name, 'DISPLACE')
    m.texture = tex
    m.texture_coords = 'OBJECT'
    m.texture_coords_object = RELIEF_ORIGIN[0]
    m.strength = strength
    m.mid_level = mid
    m.direction = 'Z'
    return m


def apply_modifiers(obj):
    bpy.context.view_layer.objects.active = obj
    for m in list(obj.modifiers):
        bpy.ops.object.modifier_apply(modifier=m.name)


def make_relief(kind, res, seed, offset):
    """A 2 x 2 grid plane (about 1.5 vertices per pixel) with a procedural displacement."""
    origin = bpy.data.objects.new('relief_origin', None)
    origin.location = (offset * 3.1, offset * 1.7, 0.0)
    bpy.context.scene.collection.objects.link(origin)
    RELIEF_ORIGIN[0] = origin
    n = int(res * 1.5)
    bpy.ops.mesh.primitive_grid_add(x_subdivisions=n, y_subdivisions=n, size=2.0)
    plane = bpy.context.active_object
    plane.name = 'relief'
    if kind in ('noise', 'noise_fine'):
        big = blender_texture('big', 'CLOUDS', noise_scale=0.45 if kind == 'noise' else 0.3, noise_depth=3,
                              noise_basis='ORIGINAL_PERLIN')
        add_displace(plane, big, 0.25 if kind == 'noise' else 0.12)
        fine = blender_texture('fine', 'CLOUDS', noise_scale=0.06, noise_depth=2)
        add_displace(plane, fine, 0.05)
    elif kind == 'voronoi':
        cells = blender_texture('cells', 'VORONOI', noise_scale=0.35, distance_metric='DISTANCE',
                                color_mode='INTENSITY')
        add_displace(plane, cells, -0.15)
        fine = blender_texture('fine', 'CLOUDS', noise_scale=0.08, noise_depth=2)
        add_displace(plane, fine, 0.05)
    elif kind == 'pits':
        pits = blender_texture('pits', 'VORONOI', noise_scale=0.12, distance_metric='DISTANCE_SQUARED',
                               color_mode='INTENSITY')
        add_displace(plane, pits, 0.08)
        big = blender_texture('big', 'CLOUDS', noise_scale=0.6, noise_depth=1)
        add_displace(plane, big, 0.2)
    elif kind == 'ridges':
        wood = blender_texture('ridges', 'WOOD', wood_type='BANDNOISE', noise_scale=0.5, turbulence=6.0,
                               noise_basis_2='SIN')
        add_displace(plane, wood, 0.06)
        fine = blender_texture('fine', 'CLOUDS', noise_scale=0.1, noise_depth=2)
        add_displace(plane, fine, 0.05)
    elif kind == 'bumps':
        bumps = blender_texture('bumps', 'STUCCI', stucci_type='PLASTIC', noise_scale=0.25, turbulence=5.0)
        add_displace(plane, bumps, 0.08)
        big = blender_texture('big', 'CLOUDS', noise_scale=0.7, noise_depth=1)
        add_displace(plane, big, 0.2)
    apply_modifiers(plane)
    bpy.ops.object.shade_smooth()
    objs = [plane]
    # a few larger shapes, half buried, placed from the seed
    import random
    rnd = random.Random(seed + 1000 * offset)
    for i in range(3):
        r = rnd.uniform(0.12, 0.25)
        x, y = rnd.uniform(-0.7, 0.7), rnd.uniform(-0.7, 0.7)
        bpy.ops.mesh.primitive_uv_sphere_add(radius=r, location=(x, y, -r * 0.2), segments=64, ring_count=32)
        s = bpy.context.active_object
        s.scale = (1.0, rnd.uniform(0.6, 1.0), 0.6)
        bpy.ops.object.shade_smooth()
        objs.append(s)
    if seed % 2 == 0:  # a pipe lying across
        bpy.ops.mesh.primitive_cylinder_add(radius=0.1, depth=3.0, location=(0, rnd.uniform(-0.5, 0.5), -0.02),
                                            rotation=(0, math.pi / 2, rnd.uniform(-0.6, 0.6)), vertices=96)
        bpy.ops.object.shade_smooth()
        objs.append(bpy.context.active_object)
    else:  # a ridge (a long flattened box with bevelled edges)
        bpy.ops.mesh.primitive_cube_add(size=1.0, location=(rnd.uniform(-0.4, 0.4), 0, 0.0),
                                        rotation=(0, 0, rnd.uniform(-0.8, 0.8)), scale=(0.12, 3.0, 0.08))
        c = bpy.context.active_object
        bev = c.modifiers.new('bevel', 'BEVEL')
        bev.width = 0.03
        bev.segments = 6
        bpy.ops.object.shade_smooth()
        objs.append(c)
    return objs


# ---- albedo ------------------------------------------------------------------------------------------

class Nodes:
    def __init__(self, mat, offset):
        self.nt = mat.node_tree
        self.nt.nodes.clear()
        tc = self.nt.nodes.new('ShaderNodeTexCoord')
        add = self.nt.nodes.new('ShaderNodeVectorMath')
        add.operation = 'ADD'
        self.link(tc.outputs['Object'], add.inputs[0])
        add.inputs[1].default_value = offset  # a different patch of the noise per scene
        self.coord = add.outputs['Vector']

    def new(self, kind, **inputs):
        n = self.nt.nodes.new(kind)
        for k, v in inputs.items():
            n.inputs[k].default_value = v
        return n

    def link(self, a, b):
        self.nt.links.new(a, b)

    def noise(self, scale, detail=4.0, rough=0.55, distortion=0.0, w=None):
        n = self.new('ShaderNodeTexNoise', Scale=scale, Detail=detail, Roughness=rough, Distortion=distortion)
        self.link(self.coord, n.inputs['Vector'])
        return n

    def voronoi(self, scale, feature='F1', rand=1.0):
        n = self.new('ShaderNodeTexVoronoi', Scale=scale, Randomness=rand)
        n.feature = feature
        self.link(self.coord, n.inputs['Vector'])
        return n

    def musgrave(self, scale, kind='FBM', detail=6.0, dim=2.0):
        n = self.new('ShaderNodeTexMusgrave', Scale=scale, Detail=detail, Dimension=dim)
        n.musgrave_type = kind
        self.link(self.coord, n.inputs['Vector'])
        return n

    def ramp(self, fac, stops, interp='LINEAR'):
        r = self.new('ShaderNodeValToRGB')
        r.color_ramp.interpolation = interp
        els = r.color_ramp.elements
        while len(els) > 1:
            els.remove(els[-1])
        els[0].position, els[0].color = stops[0][0], (*stops[0][1], 1.0)
        for pos, col in stops[1:]:
            e = els.new(pos)
            e.color = (*col, 1.0)
        self.link(fac, r.inputs['Fac'])
        return r.outputs['Color']

    def mix(self, fac, a, b, blend='MIX'):
        m = self.nt.nodes.new('ShaderNodeMixRGB')
        m.blend_type = blend
        for sock, v in ((m.inputs['Fac'], fac), (m.inputs['Color1'], a), (m.inputs['Color2'], b)):
            if isinstance(v, (int, float)):
                sock.default_value = v
            elif isinstance(v, tuple):
                sock.default_value = (*v, 1.0)
            else:
                self.link(v, sock)
        return m.outputs['Color']

    def finish(self, color):
        bsdf = self.nt.nodes.new('ShaderNodeBsdfDiffuse')
        bsdf.inputs['Roughness'].default_value = 0.0  # Lambertian
        self.link(color, bsdf.inputs['Color'])
        out = self.nt.nodes.new('ShaderNodeOutputMaterial')
        self.link(bsdf.outputs['BSDF'], out.inputs['Surface'])


def make_albedo(kind, seed):
    mat = bpy.data.materials.new('albedo_' + kind)
    mat.use_nodes = True
    off = seed * 7.31
    nd = Nodes(mat, (off, off * 0.7, off * 0.3))
    if kind == 'rust':
        metal = nd.ramp(nd.noise(6.0, 6.0).outputs['Fac'], [(0.3, (0.30, 0.32, 0.34)), (0.7, (0.42, 0.43, 0.45))])
        rust = nd.ramp(nd.noise(14.0, 8.0).outputs['Fac'], [(0.3, (0.35, 0.12, 0.04)), (0.7, (0.55, 0.24, 0.07))])
        mask = nd.ramp(nd.noise(2.2, 5.0, 0.6).outputs['Fac'], [(0.50, (0, 0, 0)), (0.54, (1, 1, 1))])
        col = nd.mix(mask, metal, rust)
        stain = nd.ramp(nd.voronoi(5.0).outputs['Distance'], [(0.0, (0.55, 0.55, 0.55)), (0.25, (1, 1, 1))])
        col = nd.mix(1.0, col, stain, 'MULTIPLY')
    elif kind == 'concrete':
        base = nd.ramp(nd.musgrave(8.0).outputs['Fac'], [(0.0, (0.40, 0.39, 0.36)), (1.0, (0.62, 0.60, 0.56))])
        stain = nd.ramp(nd.noise(1.8, 4.0, 0.5, 0.4).outputs['Fac'],
                        [(0.45, (0.22, 0.24, 0.20)), (0.55, (1.0, 1.0, 1.0))], 'CONSTANT')
        col = nd.mix(1.0, base, stain, 'MULTIPLY')
        spots = nd.ramp(nd.voronoi(12.0).outputs['Distance'], [(0.0, (1.0, 0.0, 0.0)), (0.12, (0.0, 0, 0))],
                        'CONSTANT')
        col = nd.mix(spots, col, (0.15, 0.13, 0.12))
    elif kind == 'patina':
        copper = nd.ramp(nd.noise(9.0, 5.0).outputs['Fac'], [(0.3, (0.55, 0.25, 0.12)), (0.7, (0.70, 0.36, 0.18))])
        green = nd.ramp(nd.noise(20.0, 6.0).outputs['Fac'], [(0.3, (0.10, 0.42, 0.33)), (0.7, (0.22, 0.58, 0.46))])
        mask = nd.ramp(nd.noise(2.5, 5.0, 0.6, 0.8).outputs['Fac'], [(0.50, (0, 0, 0)), (0.53, (1, 1, 1))])
        col = nd.mix(mask, copper, green)
    elif kind == 'rust_spots':
        paint = (0.20, 0.30, 0.55)
        v = nd.voronoi(4.0)
        cells = nd.ramp(v.outputs['Distance'], [(0.0, (1, 1, 1)), (0.28, (0, 0, 0))], 'CONSTANT')
        rust = nd.ramp(nd.noise(18.0, 6.0).outputs['Fac'], [(0.35, (0.30, 0.10, 0.03)), (0.65, (0.52, 0.22, 0.06))])
        col = nd.mix(cells, paint, rust)
        streak = nd.ramp(nd.noise(3.0, 2.0, 0.5, 1.5).outputs['Fac'], [(0.3, (0.75, 0.75, 0.75)), (0.7, (1, 1, 1))])
        col = nd.mix(1.0, col, streak, 'MULTIPLY')
    elif kind == 'lichen':
        stone = nd.ramp(nd.noise(10.0, 8.0).outputs['Fac'], [(0.2, (0.35, 0.35, 0.33)), (0.8, (0.55, 0.54, 0.50))])
        lichen = nd.ramp(nd.voronoi(7.0, 'SMOOTH_F1').outputs['Distance'],
                         [(0.0, (0.0, 0, 0)), (0.22, (1.0, 1, 1))], 'CONSTANT')
        col = nd.mix(lichen, (0.62, 0.58, 0.12), stone)
        moss = nd.ramp(nd.noise(3.0, 4.0).outputs['Fac'], [(0.55, (0, 0, 0)), (0.58, (1, 1, 1))], 'CONSTANT')
        col = nd.mix(moss, col, (0.16, 0.26, 0.08))
    elif kind == 'paint':
        paint = (0.70, 0.66, 0.55)
        wood = nd.ramp(nd.noise(12.0, 3.0, 0.5, 3.0).outputs['Fac'],
                       [(0.3, (0.28, 0.18, 0.10)), (0.7, (0.42, 0.28, 0.16))])
        peel = nd.ramp(nd.musgrave(3.0, 'FBM', 7.0).outputs['Fac'], [(-0.05, (0, 0, 0)), (0.0, (1, 1, 1))],
                       'CONSTANT')
        col = nd.mix(peel, wood, paint)
        dirt = nd.ramp(nd.noise(5.0, 6.0).outputs['Fac'], [(0.3, (0.7, 0.68, 0.62)), (0.7, (1, 1, 1))])
        col = nd.mix(1.0, col, dirt, 'MULTIPLY')
    nd.finish(col)
    return mat


# ---- lights, camera, passes --------------------------------------------------------------------------

def sun_direction(slant, tilt):
    s, t = math.radians(slant), math.radians(tilt)
    return (math.sin(s) * math.cos(t), math.sin(s) * math.sin(t), math.cos(s))


def setup_lights(cfg):
    d = sun_direction(cfg['slant'], cfg['tilt'])
    light = bpy.data.lights.new('sun', 'SUN')
    light.energy = cfg['strength']
    light.color = cfg['sun']
    light.angle = 0.0
    sun = bpy.data.objects.new('sun', light)
    bpy.context.scene.collection.objects.link(sun)
    # a sun shines along its local -z: point local +z at the direction towards the light
    from mathutils import Vector
    sun.rotation_mode = 'QUATERNION'
    sun.rotation_quaternion = Vector(d).to_track_quat('Z', 'Y')
    world = bpy.data.worlds.new('ambient')
    world.use_nodes = True
    bg = world.node_tree.nodes['Background']
    bg.inputs['Color'].default_value = (*cfg['ambient'], 1.0)
    bg.inputs['Strength'].default_value = 1.0
    bpy.context.scene.world = world
    return d


def setup_camera(scene):
    cam = bpy.data.cameras.new('cam')
    cam.type = 'ORTHO'
    cam.ortho_scale = 2.0
    cam.clip_start, cam.clip_end = 0.1, 20.0
    obj = bpy.data.objects.new('cam', cam)
    obj.location = (0.0, 0.0, 5.0)
    obj.rotation_euler = (0.0, 0.0, 0.0)  # looks along -z, image up = +y
    scene.collection.objects.link(obj)
    scene.camera = obj


def setup_render(scene, res, samples, threads):
    scene.render.engine = 'CYCLES'
    scene.cycles.device = 'CPU'
    scene.cycles.samples = samples
    scene.cycles.use_adaptive_sampling = False
    scene.cycles.use_denoising = False
    scene.cycles.max_bounces = 4
    scene.cycles.diffuse_bounces = 2
    scene.cycles.glossy_bounces = 0
    scene.cycles.transmission_bounces = 0
    scene.cycles.volume_bounces = 0
    scene.cycles.transparent_max_bounces = 0
    scene.cycles.filter_width = 0.01
    scene.cycles.seed = 0
    scene.render.threads_mode = 'FIXED'
    scene.render.threads = threads
    scene.render.resolution_x = scene.render.resolution_y = res
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = False
    scene.render.dither_intensity = 0.0
    scene.display_settings.display_device = 'sRGB'
    scene.view_settings.view_transform = 'Standard'
    scene.view_settings.look = 'None'
    scene.view_settings.exposure = 0.0
    scene.view_settings.gamma = 1.0
    scene.render.image_settings.file_format = 'PNG'
    scene.render.image_settings.color_mode = 'RGB'
    scene.render.image_settings.color_depth = '8'
    vl = scene.view_layers[0]
    vl.use_pass_combined = True
    vl.use_pass_diffuse_color = True
    vl.use_pass_diffuse_direct = True
    vl.use_pass_diffuse_indirect = True
    vl.use_pass_normal = True


def setup_compositor(scene, out_dir):
    scene.use_nodes = True
    nt = scene.node_tree
    nt.nodes.clear()
    rl = nt.nodes.new('CompositorNodeRLayers')
    comp = nt.nodes.new('CompositorNodeComposite')
    nt.links.new(rl.outputs['Image'], comp.inputs['Image'])
    add = nt.nodes.new('CompositorNodeMixRGB')
    add.blend_type = 'ADD'
    add.use_clamp = False
    add.inputs['Fac'].default_value = 1.0
    nt.links.new(rl.outputs['DiffDir'], add.inputs[1])
    nt.links.new(rl.outputs['DiffInd'], add.inputs[2])

    fo = nt.nodes.new('CompositorNodeOutputFile')
    fo.base_path = out_dir
    fo.file_slots.clear()
    def slot(name, socket, fmt, mode, depth):
        fo.file_slots.new(name)
        s = fo.file_slots[name]
        s.use_node_format = False
        s.format.file_format = fmt
        s.format.color_mode = mode
        s.format.color_depth = depth
        if fmt == 'OPEN_EXR':
            s.format.exr_codec = 'ZIP'
        nt.links.new(socket, fo.inputs[name])
    slot('image_exr_', rl.outputs['Image'], 'OPEN_EXR', 'RGB', '32')
    slot('albedo_exr_', rl.outputs['DiffCol'], 'OPEN_EXR', 'RGB', '32')
    slot('albedo_png_', rl.outputs['DiffCol'], 'PNG', 'RGB', '8')
    slot('shading_rgb_exr_', add.outputs['Image'], 'OPEN_EXR', 'RGB', '32')
    slot('normal_exr_', rl.outputs['Normal'], 'OPEN_EXR', 'RGB', '32')


RENAMES = {'image_exr_': 'image.exr', 'albedo_exr_': 'albedo.exr', 'albedo_png_': 'albedo.png',
           'shading_rgb_exr_': 'shading_rgb.exr', 'shading_exr_': 'shading.exr', 'normal_exr_': 'normal.exr'}


def write_exr_y(path, rows, width, height):
    """A one-channel ('Y') 32-bit float OpenEXR, uncompressed scanlines; rows = top row first."""
    import struct

    def attr(name, kind, payload):
        return name.encode() + b'\0' + kind.encode() + b'\0' + struct.pack('<i', len(payload)) + payload
    box = struct.pack('<iiii', 0, 0, width - 1, height - 1)
    header = (b'\x76\x2f\x31\x01' + struct.pack('<i', 2)
              + attr('channels', 'chlist', b'Y\0' + struct.pack('<iBBBBii', 2, 0, 0, 0, 0, 1, 1) + b'\0')
              + attr('compression', 'compression', b'\0')
              + attr('dataWindow', 'box2i', box) + attr('displayWindow', 'box2i', box)
              + attr('lineOrder', 'lineOrder', b'\0') + attr('pixelAspectRatio', 'float', struct.pack('<f', 1.0))
              + attr('screenWindowCenter', 'v2f', struct.pack('<ff', 0.0, 0.0))
              + attr('screenWindowWidth', 'float', struct.pack('<f', 1.0)) + b'\0')
    line_bytes = 8 + 4 * width
    start = len(header) + 8 * height
    offsets = b''.join(struct.pack('<Q', start + y * line_bytes) for y in range(height))
    with open(path, 'wb') as fh:
        fh.write(header + offsets)
        for y in range(height):
            fh.write(struct.pack('<ii', y, 4 * width) + rows[y].astype('<f4').tobytes())


def write_grey_shading(out_dir):
    """shading.exr = the mean over R, G, B of shading_rgb.exr."""
    import numpy as np
    img = bpy.data.images.load(os.path.join(out_dir, 'shading_rgb.exr'))
    w, h = img.size
    px = np.empty(w * h * 4, dtype=np.float32)
    img.pixels.foreach_get(px)  # linear (EXR), bottom row first
    px = px.reshape(h, w, 4)[::-1, :, :3]
    write_exr_y(os.path.join(out_dir, 'shading.exr'), px.mean(axis=2), w, h)
    bpy.data.images.remove(img)


def render_scene(name, cfg, out_root, samples, threads, offset):
    t0 = time.perf_counter()
    clear_scene()
    scene = bpy.context.scene
    out_dir = os.path.join(out_root, name)
    os.makedirs(out_dir, exist_ok=True)
    for f in os.listdir(out_dir):
        os.remove(os.path.join(out_dir, f))
    objs = make_relief(cfg['relief'], cfg['res'], cfg['seed'], offset)
    mat = make_albedo(cfg['albedo'], cfg['seed'] + 13 * offset)
    for o in objs:
        o.data.materials.clear()
        o.data.materials.append(mat)
    d = setup_lights(cfg)
    setup_camera(scene)
    setup_render(scene, cfg['res'], samples, threads)
    setup_compositor(scene, out_dir)
    scene.frame_set(1)
    scene.render.filepath = os.path.join(out_dir, 'image.png')
    bpy.ops.render.render(write_still=True)
    for f in os.listdir(out_dir):
        for prefix, final in RENAMES.items():
            if f.startswith(prefix) and f[len(prefix):len(prefix) + 4].isdigit():
                shutil.move(os.path.join(out_dir, f), os.path.join(out_dir, final))
    write_grey_shading(out_dir)
    light = {
        'direction': [round(c, 6) for c in d],
        'frame': 'image space: x right, y up (towards row 0), z towards the viewer; unit vector towards the sun',
        'slant_deg': cfg['slant'], 'tilt_deg': cfg['tilt'],
        'slant_tilt': 'slant = angle from +z; tilt = atan2(y, x) in degrees, counter-clockwise from +x (image right)',
        'sun_color': list(cfg['sun']), 'sun_strength_w_m2': cfg['strength'],
        'ambient_color': list(cfg['ambient']),
        'resolution': cfg['res'], 'samples': samples, 'relief': cfg['relief'], 'albedo': cfg['albedo'],
        'pixel_size_world': 2.0 / cfg['res'], 'seed_offset': offset,
    }
    with open(os.path.join(out_dir, 'light.json'), 'w') as fh:
        json.dump(light, fh, indent=2)
        fh.write('\n')
    dt = time.perf_counter() - t0
    print('SCENE %s %.1f' % (name, dt), flush=True)


def main():
    args = parse_args()
    names = [s for s in args.scenes.split(',') if s]
    for n in names:
        if n not in SCENES:
            sys.exit('make_intrinsic_scenes.py: unknown scene ' + n)
    os.makedirs(args.out_dir, exist_ok=True)
    for n in names:
        render_scene(n, SCENES[n], os.path.abspath(args.out_dir), args.samples, args.threads, args.seed_offset)
    print('TOTAL_SECONDS %.1f' % (time.perf_counter() - T_START), flush=True)


main()
