"""Renders frames of a toho .glb with Blender (a real glTF viewer: Blender's own importer).

    blender -b -P python/tools/render_glb_blender.py -- FILE.glb OUT.png [--frame F | --frames F1,F2,...]
        [--size WxH] [--view front-left|right]

Imports the file with io_import_scene_gltf2, sets the animation to frame F (default: the last),
puts a camera looking at the body (from its front-left, or from its right, the hand that holds
the object), a sun and a floor under the feet, and renders with Cycles on the CPU (no display
needed). With --frames every frame is rendered from one camera framing all of them, and the
renders are tiled left to right into OUT.png. y up in glTF is z up in Blender.
"""
import math
import os
import sys

import bpy
import numpy
from mathutils import Vector

# Debian's Blender 3.4 glTF importer still uses np.bool, which numpy 1.24 removed.
if not hasattr(numpy, "bool"):
    numpy.bool = bool


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) < 2:
        raise SystemExit("usage: blender -b -P render_glb_blender.py -- FILE.glb OUT.png [--frame F] [--size WxH]")
    glb, out = argv[0], argv[1]
    frames, size, view = None, (800, 600), "front-left"
    for i, a in enumerate(argv):
        if a == "--frame":
            frames = [int(argv[i + 1])]
        if a == "--frames":
            frames = [int(f) for f in argv[i + 1].split(",")]
        if a == "--size":
            w, h = argv[i + 1].split("x")
            size = (int(w), int(h))
        if a == "--view":
            view = argv[i + 1]
    if view not in VIEWS:
        raise SystemExit(f"--view must be one of {', '.join(VIEWS)}, not '{view}'")

    bpy.ops.wm.read_factory_settings(use_empty=True)
    bpy.ops.import_scene.gltf(filepath=glb)
    scene = bpy.context.scene
    end = max((int(a.frame_range[1]) for a in bpy.data.actions), default=1)
    frames = frames or [end]

    # Frame the evaluated (posed) meshes over every frame to render.
    points = []
    for frame in frames:
        scene.frame_set(frame)
        bpy.context.view_layer.update()
        points += posed_points(scene)
    lo = Vector((min(p.x for p in points), min(p.y for p in points), min(p.z for p in points)))
    hi = Vector((max(p.x for p in points), max(p.y for p in points), max(p.z for p in points)))
    center = (lo + hi) / 2
    extent = max((hi - lo).length, 1.0)
    stage(scene, center, lo, extent, view)
    scene.render.resolution_x, scene.render.resolution_y = size

    if len(frames) == 1:
        render(scene, frames[0], out)
    else:
        tiles = []
        for frame in frames:
            path = f"{out}.frame{frame}.png"
            render(scene, frame, path)
            image = bpy.data.images.load(path)
            tiles.append(numpy.array(image.pixels[:], dtype=numpy.float32).reshape(size[1], size[0], 4))
            bpy.data.images.remove(image)
            os.remove(path)
        wide = numpy.concatenate(tiles, axis=1)
        image = bpy.data.images.new("tiles", width=wide.shape[1], height=wide.shape[0], alpha=True)
        image.pixels[:] = wide.ravel()
        image.filepath_raw = out
        image.file_format = "PNG"
        image.save()
    print(f"rendered {glb} frames {frames} -> {out}")


# Camera directions in Blender coordinates (glTF +z, the body's front, is Blender -y; glTF -x,
# the body's right, is Blender -x).
VIEWS = {"front-left": (0.55, -1.0, 0.35), "right": (-1.0, -0.45, 0.3)}


def posed_points(scene):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    points = []
    for obj in scene.objects:
        if obj.type != "MESH":
            continue
        evaluated = obj.evaluated_get(depsgraph)
        mesh = evaluated.to_mesh()
        points += [evaluated.matrix_world @ v.co for v in mesh.vertices]
        evaluated.to_mesh_clear()
    return points


def stage(scene, center, lo, extent, view):
    """A floor under the feet, a camera, a sun and a sky."""
    bpy.ops.mesh.primitive_plane_add(size=extent * 6, location=(center.x, center.y, lo.z))
    floor = bpy.context.active_object
    floor_material = bpy.data.materials.new("floor")
    floor_material.diffuse_color = (0.8, 0.8, 0.78, 1.0)
    floor.data.materials.append(floor_material)
    direction = Vector(VIEWS[view]).normalized()
    bpy.ops.object.camera_add(location=center + direction * extent * 1.6)
    camera = bpy.context.active_object
    camera.rotation_euler = (center - camera.location).to_track_quat("-Z", "Y").to_euler()
    camera.data.lens = 40
    scene.camera = camera
    bpy.ops.object.light_add(type="SUN", rotation=(math.radians(40), math.radians(10), math.radians(30)))
    bpy.context.active_object.data.energy = 3.0
    world = bpy.data.worlds.new("world")
    world.color = (0.9, 0.92, 0.95)
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 24
    scene.cycles.use_denoising = False  # Debian builds Blender without OpenImageDenoise


def render(scene, frame, path):
    scene.frame_set(frame)
    bpy.context.view_layer.update()
    scene.render.filepath = path
    bpy.ops.render.render(write_still=True)


main()
