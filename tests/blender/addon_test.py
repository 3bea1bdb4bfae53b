# Headless test of the Blender add-on (run by tests/node/blender.test.mjs):
#
#   blender -b --factory-startup --python tests/blender/addon_test.py -- \
#     --zip ADDON.zip --node NODE --cli bin/garment-transfer.mjs --preset JOB.json --work DIR [--png OUT.png]
#
# Installs the add-on from its zip (into DIR, not Blender's user folder), loads the preset's meshes
# (OBJ, Y-up; a .glb target with its armature) into an empty scene with the source body and its garments moved aside (so that the
# world transforms are exercised), makes the marker empties from the preset's markers, checks the
# errors the panel gives for bad input, runs the Transfer operator, and checks that each imported
# garment has the garment's triangle count, is parented to the target (bound to its armature when it
# is skinned) and that its bounding box lies around the target body. With --png, renders the scene (Cycles, CPU) there. Exits 1 on a failure.

import argparse
import json
import math
import os
import sys
import zipfile

import addon_utils
import bpy
from mathutils import Vector

argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
ap = argparse.ArgumentParser()
ap.add_argument("--zip", required=True)
ap.add_argument("--node", required=True)
ap.add_argument("--cli", required=True)
ap.add_argument("--preset", required=True)
ap.add_argument("--work", required=True)
ap.add_argument("--png")
ap.add_argument("--garments", default="", help="comma-separated garment indices of the preset to use (default all)")
opts = ap.parse_args(argv)

failures = []


def check(ok, what):
    print(("ok   " if ok else "FAIL ") + what, flush=True)
    if not ok:
        failures.append(what)


# ---- the add-on, from its zip --------------------------------------------------------------------
addons_dir = os.path.join(opts.work, "addons")
with zipfile.ZipFile(opts.zip) as z:
    z.extractall(addons_dir)
sys.path.insert(0, addons_dir)
addon_utils.enable("garment_transfer", default_set=True, handle_error=lambda e: (_ for _ in ()).throw(e))
import garment_transfer  # noqa: E402  (on sys.path only now)

prefs = bpy.context.preferences.addons["garment_transfer"].preferences
prefs.node_path = opts.node
prefs.cli_path = opts.cli

# ---- the scene: the preset's meshes --------------------------------------------------------------
for o in list(bpy.data.objects):
    bpy.data.objects.remove(o)
scene = bpy.context.scene
job = json.load(open(opts.preset, encoding="utf-8"))
base = os.path.dirname(os.path.abspath(opts.preset))


def load_obj(uri, name):
    before = set(bpy.data.objects)
    bpy.ops.wm.obj_import(filepath=os.path.join(base, uri), forward_axis="NEGATIVE_Z", up_axis="Y")
    (obj,) = [o for o in bpy.data.objects if o not in before]
    obj.name = name
    return obj


def file_to_world(p):
    """A point of a Y-up OBJ as the importer places it in Blender: (x, y, z) -> (x, -z, y)."""
    return Vector((p[0], -p[2], p[1]))


def load_gltf(uri, name):
    """A .glb target (the fox: a skinned mesh under its armature); returns the mesh."""
    garment_transfer.numpy_bool_alias()  # Debian's Blender 3.4 importer on numpy 1.24
    before = set(bpy.data.objects)
    bpy.ops.import_scene.gltf(filepath=os.path.join(base, uri))
    (obj,) = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
    obj.name = name
    return obj


stem = lambda uri: os.path.splitext(os.path.basename(uri))[0]
picked = [int(i) for i in opts.garments.split(",")] if opts.garments else range(len(job["garments"]))
source = load_obj(job["source_body"]["uri"], "source_body")
garments = [load_obj(job["garments"][i]["uri"], stem(job["garments"][i]["uri"])) for i in picked]
target_uri = job["target_body"]["uri"]
target = (load_gltf if target_uri.endswith((".glb", ".gltf")) else load_obj)(target_uri, "target_body")
armature = garment_transfer.armature_of(target)
bpy.context.view_layer.update()

# The source and its garments side by side with the target: moved along -X by 1.2 body widths.
width = max(target.dimensions.x, source.dimensions.x)
offset = Vector((-1.2 * width, 0, 0))
for o in (source, *garments):
    o.location += offset
bpy.context.view_layer.update()


def tris(obj):
    return sum(len(p.vertices) - 2 for p in obj.data.polygons)


def world_box(obj):
    pts = [obj.matrix_world @ Vector(c) for c in obj.bound_box]
    return Vector([min(p[i] for p in pts) for i in range(3)]), Vector([max(p[i] for p in pts) for i in range(3)])


# ---- the panel's settings and errors on bad input ------------------------------------------------
s = scene.gt_settings
s.target_body = target
for g in garments:
    s.garments.add().obj = g


def transfer_error():
    """Run Transfer expecting a refusal: (whether it was refused, the panel's error)."""
    try:
        result = bpy.ops.garment_transfer.transfer()
    except RuntimeError:  # an operator's ERROR report raises when called from a script
        result = {"CANCELLED"}
    return "CANCELLED" in result, s.last_error


cancelled, err = transfer_error()
check(cancelled and "no source body picked" in err, f"no source picked is refused: {err!r}")
s.source_body = source

# Markers: the preset's pairs, the source ones parented to the (moved) source body.
for k, m in enumerate(job["markers"]):
    name = m.get("name", f"m{k}").replace(" ", "_").replace(".", "_")
    for side, body, shift in (("source", source, offset), ("target", target, Vector())):
        e = bpy.data.objects.new(f"GT_marker.{side}.{name}", None)
        scene.collection.objects.link(e)
        e.empty_display_size = 0.05
        e.location = file_to_world(m[side]) + shift
        e.parent = body
        e.matrix_parent_inverse = body.matrix_world.inverted()
bpy.context.view_layer.update()

lonely = bpy.data.objects.new("GT_marker.source.lonely", None)
scene.collection.objects.link(lonely)
cancelled, err = transfer_error()
check(cancelled and "GT_marker.source.lonely" in err and "without its pair" in err, f"a marker without its pair is named: {err!r}")
bpy.data.objects.remove(lonely)

prefs.node_path = os.path.join(opts.work, "no-such-node")
cancelled, err = transfer_error()
check(cancelled and "node not found" in err, f"a missing node is named: {err!r}")
prefs.node_path = opts.node

# The command line's own error line comes through as it is (a stand-in that refuses the job).
fake_cli = os.path.join(opts.work, "refusing-cli.mjs")
with open(fake_cli, "w") as f:
    f.write("console.error('[0.0 s] loading');\nconsole.error('garment-transfer: transfer.job.json: markers[0].source: not a point');\nprocess.exit(1);\n")
prefs.cli_path = fake_cli
cancelled, err = transfer_error()
check(cancelled and "transfer.job.json: markers[0].source: not a point" in err and "bad input" in err, f"the command line's error is shown as is: {err!r}")
prefs.cli_path = opts.cli

# ---- the transfer --------------------------------------------------------------------------------
before = set(bpy.data.objects)
try:
    result = bpy.ops.garment_transfer.transfer()
except RuntimeError:
    result = {"CANCELLED"}
check("FINISHED" in result, f"Transfer finished (error: {s.last_error!r})")
print("status:", s.status)
for line in s.summary.splitlines():
    print("summary:", line)
results = [o for o in bpy.data.objects if o not in before and o.type == "MESH"]
check(len(results) == len(garments), f"{len(results)} result meshes for {len(garments)} garments")
tmin, tmax = world_box(target)
diag = (tmax - tmin).length
for g in garments:
    r = next((o for o in results if o.get("gt_garment") == g.name), None)
    check(r is not None, f"a result for {g.name}")
    if r is None:
        continue
    check(tris(r) == tris(g), f"{r.name}: {tris(r)} triangles, the garment has {tris(g)}")
    if armature is None:
        check(r.parent == target, f"{r.name} is parented to {target.name}")
    else:
        bound = [m.object for m in r.modifiers if m.type == "ARMATURE"]
        check(r.parent == armature and bound == [armature], f"{r.name} is bound to the target's armature {armature.name} (parent {r.parent.name if r.parent else None}, armature modifiers {[b.name if b else None for b in bound]})")
        check(len(r.vertex_groups) > 0 and all(g.name in armature.data.bones for g in r.vertex_groups), f"{r.name}: its {len(r.vertex_groups)} vertex groups are bones of {armature.name}")
    rmin, rmax = world_box(r)
    inside = all(rmin[i] >= tmin[i] - 0.05 * diag and rmax[i] <= tmax[i] + 0.05 * diag for i in range(3))
    check(inside, f"{r.name}: box {tuple(round(v, 3) for v in rmin)}..{tuple(round(v, 3) for v in rmax)} around the target {tuple(round(v, 3) for v in tmin)}..{tuple(round(v, 3) for v in tmax)}")
    gmin, gmax = world_box(g)
    check((rmin - gmin + offset).length < 0.5 * diag, f"{r.name} moved from the source side onto the target")
check(bool(s.summary) and "time" in s.summary, "the report's figures are in the panel")


# ---- a picture -----------------------------------------------------------------------------------
def material(name, rgb):
    mat = bpy.data.materials.new(name)
    mat.use_nodes = True
    bsdf = mat.node_tree.nodes.get("Principled BSDF")
    bsdf.inputs["Base Color"].default_value = (*rgb, 1)
    bsdf.inputs["Roughness"].default_value = 0.6
    return mat


def paint(obj, mat):
    obj.data.materials.clear()
    obj.data.materials.append(mat)


if opts.png:
    skin = material("skin", (0.75, 0.62, 0.52))
    colours = [(0.15, 0.3, 0.75), (0.8, 0.25, 0.15), (0.2, 0.6, 0.3)]
    for o in (source, target):
        paint(o, skin)
    for k, g in enumerate(garments):
        mat = material(f"garment{k}", colours[k % len(colours)])
        paint(g, mat)
        for r in results:
            if r.get("gt_garment") == g.name:
                paint(r, mat)
    for o in scene.objects:
        if o.type == "EMPTY":
            o.hide_render = True
    lo, hi = world_box(source)
    lo = Vector([min(lo[i], tmin[i]) for i in range(3)])
    hi = Vector([max(hi[i], tmax[i]) for i in range(3)])
    centre = (lo + hi) / 2
    size = hi - lo
    cam_data = bpy.data.cameras.new("camera")
    cam_data.lens = 50
    cam = bpy.data.objects.new("camera", cam_data)
    scene.collection.objects.link(cam)
    # 50 mm lens on the 36 mm sensor across the 480 px width: tan(half fov) 0.36 across, 0.24 up.
    distance = 1.15 * max(size.x / 2 / 0.36, size.z / 2 / 0.24) + size.y / 2
    cam.location = centre + Vector((0, -distance, 0.1 * size.z))
    direction = centre - cam.location
    cam.rotation_euler = direction.to_track_quat("-Z", "Y").to_euler()
    scene.camera = cam
    sun = bpy.data.objects.new("sun", bpy.data.lights.new("sun", "SUN"))
    sun.data.energy = 3
    sun.rotation_euler = (math.radians(50), math.radians(10), math.radians(-30))
    scene.collection.objects.link(sun)
    world = bpy.data.worlds.new("world")
    world.use_nodes = True
    world.node_tree.nodes["Background"].inputs["Color"].default_value = (0.9, 0.9, 0.92, 1)
    world.node_tree.nodes["Background"].inputs["Strength"].default_value = 0.6
    scene.world = world
    scene.render.engine = "CYCLES"
    scene.cycles.device = "CPU"
    scene.cycles.samples = 16
    scene.cycles.use_denoising = False
    scene.render.resolution_x = 480
    scene.render.resolution_y = 320
    scene.render.resolution_percentage = 100
    scene.render.image_settings.file_format = "PNG"
    scene.render.filepath = os.path.abspath(opts.png)
    bpy.ops.render.render(write_still=True)
    check(os.path.isfile(opts.png), f"rendered {opts.png}")

print(f"blender add-on test: {len(failures)} failure(s)", flush=True)
sys.exit(1 if failures else 0)
