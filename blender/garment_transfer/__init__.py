# Garment Transfer for Blender: a panel in the 3D view's sidebar (N, tab "Garment") that moves the
# garments modelled on a source body onto a target body with the garment-transfer command line.
#
# How it meets the command line (SPEC sections 2-4): each chosen mesh is written to its own .glb in a
# temporary folder, in world space (modifiers applied, the object's transform baked into the vertices;
# the exporter turns Blender's Z-up into glTF's Y-up). So a marker's world position, turned the same
# way ((x, y, z) -> (x, z, -y)), is in the coordinates of the file it points into, and the result
# comes back in the target's file coordinates = the world; the glTF importer turns it back to Z-up.
# Each result mesh is parented to the target (its world placement kept); when the target is skinned
# (an Armature modifier) it is exported with its armature, and a result that carries a skin is bound
# to the target's own armature (the result's vertex groups are named after its bones).
#
# Markers are empties named GT_marker.source.<name> and GT_marker.target.<name> (job.py), anywhere in
# the scene (parented to the body or not); "Add marker pair" puts one at the 3D cursor, parented to
# the bodies so that they follow them.

bl_info = {
    "name": "Garment Transfer",
    "author": "garment-transfer",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D View > Sidebar (N) > Garment",
    "description": "Move garments from one body onto another with the garment-transfer command line",
    "category": "Object",
}

import json
import os
import shutil
import subprocess
import tempfile

import bpy

from . import job as gtjob

ADDON = __name__


def prefs(context):
    addon = context.preferences.addons.get(ADDON)
    return addon.preferences if addon else None


def is_mesh(_self, obj):
    return obj is not None and obj.type == "MESH"


class GT_Preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON

    node_path: bpy.props.StringProperty(
        name="Node", default="node", subtype="FILE_PATH", description="Path to node (Node 20 or later), or a command name found on PATH"
    )
    cli_path: bpy.props.StringProperty(
        name="Command line",
        default="",
        subtype="FILE_PATH",
        description="Path to bin/garment-transfer.mjs; empty: the garment-transfer installed on PATH, or $GARMENT_TRANSFER_CLI",
    )
    keep_files: bpy.props.BoolProperty(
        name="Keep the exchange files", default=False, description="Keep the exported meshes, the job, the result and the report in the temporary folder"
    )

    def draw(self, _context):
        col = self.layout.column()
        col.prop(self, "node_path")
        col.prop(self, "cli_path")
        col.prop(self, "keep_files")


class GT_GarmentItem(bpy.types.PropertyGroup):
    obj: bpy.props.PointerProperty(name="Garment", type=bpy.types.Object, poll=is_mesh)


class GT_Settings(bpy.types.PropertyGroup):
    source_body: bpy.props.PointerProperty(name="Source body", type=bpy.types.Object, poll=is_mesh, description="The body the garments are modelled on")
    target_body: bpy.props.PointerProperty(name="Target body", type=bpy.types.Object, poll=is_mesh, description="The body to move the garments onto")
    garments: bpy.props.CollectionProperty(type=GT_GarmentItem)
    garment_index: bpy.props.IntProperty()
    marker_name: bpy.props.StringProperty(name="Name", default="", description="Name of the next marker pair (empty: m1, m2, ...)")
    status: bpy.props.StringProperty(default="")
    summary: bpy.props.StringProperty(default="")
    last_error: bpy.props.StringProperty(default="")


def settings(context):
    return context.scene.gt_settings


# ---- the exchange with the command line -----------------------------------------------------------


def safe_stem(name):
    stem = "".join(c if c.isalnum() or c in "-_" else "_" for c in name).strip("_")
    return stem or "mesh"


def armature_of(obj):
    for mod in obj.modifiers:
        if mod.type == "ARMATURE" and mod.object is not None:
            return mod.object
    return obj.parent if obj.parent is not None and obj.parent.type == "ARMATURE" else None


class Selection:
    """Keeps the selection and the active object, and puts them back (the export needs its own)."""

    def __init__(self, context):
        self.view_layer = context.view_layer
        self.selected = [o for o in context.view_layer.objects if o.select_get()]
        self.active = context.view_layer.objects.active

    def only(self, objects):
        for o in self.view_layer.objects:
            o.select_set(False)
        for o in objects:
            o.select_set(True)
        self.view_layer.objects.active = objects[0]

    def restore(self):
        for o in self.view_layer.objects:
            o.select_set(o in self.selected)
        self.view_layer.objects.active = self.active


def numpy_bool_alias():
    """Blender 3.4's glTF importer uses np.bool, which numpy 1.24 removed (Debian 12's Blender runs on
    the system's numpy 1.24): give it back as the builtin it stood for, where it is missing."""
    try:
        import numpy
    except ImportError:
        return  # the glTF add-on says so itself
    if "bool" not in vars(numpy):
        numpy.bool = bool


def gltf_call(operator, what, **kwargs):
    """Run a glTF import / export operator; its failure as a TransferError with the cause's last line."""
    numpy_bool_alias()
    try:
        return operator(**kwargs)
    except RuntimeError as e:
        cause = [ln for ln in str(e).splitlines() if ln.strip()][-1:] or ["(no message)"]
        hint = " (Blender's glTF add-on needs numpy: on Debian, apt-get install python3-numpy)" if "No module named 'numpy'" in str(e) else ""
        raise gtjob.TransferError(f"the glTF {what} failed: {cause[0].strip()}{hint}") from e


def export_glb(context, selection, objects, path, materials, skins):
    selection.only(objects)
    result = gltf_call(
        bpy.ops.export_scene.gltf,
        f"export of {', '.join(o.name for o in objects)}",
        filepath=path,
        export_format="GLB",
        use_selection=True,
        export_apply=not skins,
        export_yup=True,
        export_materials="EXPORT" if materials else "NONE",
        export_animations=False,
        export_skins=skins,
        export_morph=False,
        export_cameras=False,
        export_lights=False,
    )
    if "FINISHED" not in result or not os.path.isfile(path):
        raise gtjob.TransferError(f"the glTF export of {', '.join(o.name for o in objects)} to {path} failed")


def export_world_mesh(context, selection, obj, path, materials):
    """obj's evaluated mesh with its world transform baked in, as the only object of a .glb."""
    depsgraph = context.evaluated_depsgraph_get()
    mesh = bpy.data.meshes.new_from_object(obj.evaluated_get(depsgraph), preserve_all_data_layers=True, depsgraph=depsgraph)
    mesh.transform(obj.matrix_world)
    if obj.matrix_world.determinant() < 0:
        mesh.flip_normals()
    temp = bpy.data.objects.new(f"GT_export_{safe_stem(obj.name)}", mesh)
    context.scene.collection.objects.link(temp)
    try:
        export_glb(context, selection, [temp], path, materials, skins=False)
    finally:
        bpy.data.objects.remove(temp)
        bpy.data.meshes.remove(mesh)


def export_target(context, selection, obj, path):
    """The target: in world space, or, when skinned, with its armature so that the result is skinned too."""
    armature = armature_of(obj)
    if armature is None:
        return export_world_mesh(context, selection, obj, path, materials=False)
    export_glb(context, selection, [obj, armature], path, materials=False, skins=True)


def marker_points(context):
    """[(object_name, world point in glTF axes)] of every object in the scene named by the marker rule."""
    return [
        (o.name, gtjob.blender_to_gltf(tuple(o.matrix_world.translation)))
        for o in context.scene.objects
        if gtjob.parse_marker_name(o.name) is not None
    ]


def check_inputs(s):
    if s.source_body is None:
        raise gtjob.TransferError("no source body picked: pick the mesh the garments are modelled on")
    if s.target_body is None:
        raise gtjob.TransferError("no target body picked: pick the mesh to move the garments onto")
    garments = [item.obj for item in s.garments if item.obj is not None]
    if not garments:
        raise gtjob.TransferError("no garment picked: add the garment meshes to the list")
    picked = [s.source_body, s.target_body, *garments]
    if len({o.name for o in picked}) != len(picked):
        raise gtjob.TransferError("the source body, the target body and the garments must be different objects")
    stems = [safe_stem(o.name) for o in garments]
    if len(set(stems)) != len(stems):
        raise gtjob.TransferError("two garments have the same name once made a file name: rename one")
    return garments


def prepare(context):
    """Export the meshes, write the job; returns (command line args, folder, garments)."""
    s = settings(context)
    garments = check_inputs(s)
    pairs = gtjob.pair_markers(marker_points(context))
    if not pairs:
        raise gtjob.TransferError(f"no markers: add pairs of empties named {gtjob.marker_name('source', '<name>')} / {gtjob.marker_name('target', '<name>')}")
    p = prefs(context)
    command = gtjob.resolve_command(p.node_path if p else "node", p.cli_path if p else "")
    folder = tempfile.mkdtemp(prefix="garment-transfer-")
    selection = Selection(context)
    try:
        source_file = os.path.join(folder, f"source_{safe_stem(s.source_body.name)}.glb")
        export_world_mesh(context, selection, s.source_body, source_file, materials=False)
        garment_files = []
        for g in garments:
            garment_files.append(os.path.join(folder, f"{safe_stem(g.name)}.glb"))
            export_world_mesh(context, selection, g, garment_files[-1], materials=True)
        target_file = os.path.join(folder, f"target_{safe_stem(s.target_body.name)}.glb")
        export_target(context, selection, s.target_body, target_file)
    finally:
        selection.restore()
    job_path = os.path.join(folder, "transfer.job.json")
    gtjob.write_job(gtjob.build_job(source_file, garment_files, target_file, pairs, folder), job_path)
    args = gtjob.transfer_args(command, job_path, os.path.join(folder, "result.glb"), os.path.join(folder, "report.json"))
    return args, folder, garments


def import_result(context, folder, garments):
    """Import result.glb, parent (or bind) each mesh to the target; returns the new mesh objects."""
    s = settings(context)
    target = s.target_body
    before = set(bpy.data.objects)
    selection = Selection(context)
    try:
        result = gltf_call(bpy.ops.import_scene.gltf, "import of the result", filepath=os.path.join(folder, "result.glb"))
    finally:
        selection.restore()
    if "FINISHED" not in result:
        raise gtjob.TransferError(f"the result {os.path.join(folder, 'result.glb')} could not be imported")
    new = [o for o in bpy.data.objects if o not in before]
    # The result's nodes are named after the garment files (safe_stem of each garment's name); the
    # importer adds ".001" where the scene has the name already.
    by_stem = {safe_stem(g.name): g for g in garments}
    base = lambda name: name.rsplit(".", 1)[0] if name.rsplit(".", 1)[-1].isdigit() else name
    order = {safe_stem(g.name): i for i, g in enumerate(garments)}
    meshes = sorted((o for o in new if o.type == "MESH"), key=lambda o: order.get(base(o.name), len(order)))
    target_armature = armature_of(target)
    collection = target.users_collection[0] if target.users_collection else context.scene.collection
    for obj in meshes:
        garment = by_stem.get(base(obj.name))
        world = obj.matrix_world.copy()
        skin = next((m for m in obj.modifiers if m.type == "ARMATURE"), None)
        parent = target
        if skin is not None and target_armature is not None:
            skin.object = target_armature
            parent = target_armature
        elif skin is not None:
            obj.modifiers.remove(skin)
        obj.parent = parent
        obj.matrix_world = world
        obj.name = f"{garment.name if garment else base(obj.name)} on {target.name}"
        obj["gt_garment"] = garment.name if garment else ""
        for c in list(obj.users_collection):
            c.objects.unlink(obj)
        collection.objects.link(obj)
    for o in new:
        if o not in meshes:
            bpy.data.objects.remove(o)
    return meshes


def finish(context, folder, garments):
    s = settings(context)
    meshes = import_result(context, folder, garments)
    with open(os.path.join(folder, "report.json"), encoding="utf-8") as f:
        report = json.load(f)
    s.summary = "\n".join(gtjob.report_summary(report))
    s.status = f"{len(meshes)} garment{'s' if len(meshes) != 1 else ''} on {s.target_body.name}"
    p = prefs(context)
    if p is None or not p.keep_files:
        shutil.rmtree(folder, ignore_errors=True)
    else:
        s.status += f" (files in {folder})"
    return meshes


def show_error(operator, context, message):
    s = settings(context)
    s.last_error = message
    s.status = "failed"
    operator.report({"ERROR"}, message)
    if not bpy.app.background and context.window_manager is not None:
        context.window_manager.popup_menu(lambda menu, _c: menu.layout.label(text=message), title="Garment transfer", icon="ERROR")


# ---- operators -------------------------------------------------------------------------------------


class GT_OT_transfer(bpy.types.Operator):
    """Export the bodies and garments, run garment-transfer and import the result onto the target"""

    bl_idname = "garment_transfer.transfer"
    bl_label = "Transfer"
    bl_options = {"REGISTER"}

    _process = None
    _timer = None

    def start(self, context):
        s = settings(context)
        s.last_error = ""
        s.summary = ""
        s.status = "exporting"
        return prepare(context)

    def execute(self, context):
        """Synchronous run (scripts, background mode)."""
        try:
            args, folder, garments = self.start(context)
            s = settings(context)
            s.status = "running garment-transfer"
            gtjob.run_transfer(args)
            finish(context, folder, garments)
        except gtjob.TransferError as e:
            show_error(self, context, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, settings(context).status)
        return {"FINISHED"}

    def invoke(self, context, _event):
        """In the UI: the command line runs beside Blender, its progress in the panel."""
        if bpy.app.background:
            return self.execute(context)
        try:
            self.args, self.folder, self.garments = self.start(context)
        except gtjob.TransferError as e:
            show_error(self, context, str(e))
            return {"CANCELLED"}
        self.stderr_path = os.path.join(self.folder, "stderr.txt")
        self.stderr = open(self.stderr_path, "w+", encoding="utf-8")
        try:
            self._process = subprocess.Popen(self.args, stdout=subprocess.DEVNULL, stderr=self.stderr, text=True)
        except OSError as e:
            self.stderr.close()
            show_error(self, context, f"could not run {self.args[0]!r}: {e}")
            return {"CANCELLED"}
        settings(context).status = "running garment-transfer"
        self._timer = context.window_manager.event_timer_add(0.5, window=context.window)
        context.window_manager.modal_handler_add(self)
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type != "TIMER":
            return {"PASS_THROUGH"}
        s = settings(context)
        with open(self.stderr_path, encoding="utf-8") as f:
            lines = [ln for ln in f.read().splitlines() if ln.strip()]
        if lines:
            s.status = lines[-1][:120]
        for area in context.screen.areas if context.screen else []:
            if area.type == "VIEW_3D":
                area.tag_redraw()
        code = self._process.poll()
        if code is None:
            return {"PASS_THROUGH"}
        context.window_manager.event_timer_remove(self._timer)
        self.stderr.close()
        try:
            if code != 0:
                raise gtjob.TransferError(gtjob.cli_failure(code, "\n".join(lines)))
            finish(context, self.folder, self.garments)
        except gtjob.TransferError as e:
            show_error(self, context, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, s.status)
        return {"FINISHED"}


class GT_OT_add_marker_pair(bpy.types.Operator):
    """Add a pair of marker empties at the 3D cursor (move the target one onto the target body)"""

    bl_idname = "garment_transfer.add_marker_pair"
    bl_label = "Add marker pair"
    bl_options = {"REGISTER", "UNDO"}

    name: bpy.props.StringProperty(name="Name", default="")

    def execute(self, context):
        s = settings(context)
        existing = {gtjob.parse_marker_name(o.name)[1] for o in bpy.data.objects if gtjob.parse_marker_name(o.name)}
        name = (self.name or s.marker_name).strip()
        if not name:
            k = 1
            while f"m{k}" in existing:
                k += 1
            name = f"m{k}"
        if "." in name:
            self.report({"ERROR"}, f"a marker name cannot hold a dot: {name!r}")
            return {"CANCELLED"}
        if name in existing:
            self.report({"ERROR"}, f"a marker pair named {name!r} exists already")
            return {"CANCELLED"}
        made = []
        for side, body in (("source", s.source_body), ("target", s.target_body)):
            empty = bpy.data.objects.new(gtjob.marker_name(side, name), None)
            empty.empty_display_type = "SPHERE" if side == "source" else "PLAIN_AXES"
            size = max(body.dimensions) if body is not None else 1.0
            empty.empty_display_size = 0.02 * size
            context.scene.collection.objects.link(empty)
            empty.matrix_world.translation = context.scene.cursor.location
            if body is not None:
                world = empty.matrix_world.copy()
                empty.parent = body
                empty.matrix_world = world
            made.append(empty)
        for o in context.view_layer.objects:
            o.select_set(False)
        made[1].select_set(True)
        context.view_layer.objects.active = made[1]
        s.marker_name = ""
        self.report({"INFO"}, f"marker pair {name!r} added; move {made[1].name} onto the target body")
        return {"FINISHED"}


class GT_OT_garment_add(bpy.types.Operator):
    """Add the selected meshes (other than the bodies) to the garments"""

    bl_idname = "garment_transfer.garment_add"
    bl_label = "Add selected"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = settings(context)
        have = {item.obj.name for item in s.garments if item.obj is not None}
        bodies = {o.name for o in (s.source_body, s.target_body) if o is not None}
        added = 0
        for o in context.selected_objects:
            if o.type == "MESH" and o.name not in have and o.name not in bodies:
                s.garments.add().obj = o
                added += 1
        if not added:
            self.report({"WARNING"}, "select garment meshes (not the bodies) first")
            return {"CANCELLED"}
        return {"FINISHED"}


class GT_OT_garment_remove(bpy.types.Operator):
    """Remove the active garment from the list"""

    bl_idname = "garment_transfer.garment_remove"
    bl_label = "Remove"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        s = settings(context)
        if 0 <= s.garment_index < len(s.garments):
            s.garments.remove(s.garment_index)
            s.garment_index = max(0, s.garment_index - 1)
        return {"FINISHED"}


# ---- the panel -------------------------------------------------------------------------------------


class GT_UL_garments(bpy.types.UIList):
    def draw_item(self, _context, layout, _data, item, _icon, _active_data, _active_propname, _index):
        layout.prop(item, "obj", text="", emboss=False, icon="MOD_CLOTH")


class GT_PT_panel(bpy.types.Panel):
    bl_label = "Garment Transfer"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "Garment"

    def draw(self, context):
        s = settings(context)
        layout = self.layout
        col = layout.column()
        col.prop(s, "source_body")
        col.label(text="Garments (inner first):")
        row = col.row()
        row.template_list("GT_UL_garments", "", s, "garments", s, "garment_index", rows=2)
        sub = row.column(align=True)
        sub.operator(GT_OT_garment_add.bl_idname, icon="ADD", text="")
        sub.operator(GT_OT_garment_remove.bl_idname, icon="REMOVE", text="")
        col.prop(s, "target_body")

        box = layout.box()
        pairs = sum(1 for o in context.scene.objects if (gtjob.parse_marker_name(o.name) or ("",))[0] == "source")
        box.label(text=f"Markers: {pairs} pair{'s' if pairs != 1 else ''} ({gtjob.MARKER_PREFIX}.source|target.<name>)")
        row = box.row(align=True)
        row.prop(s, "marker_name", text="")
        row.operator(GT_OT_add_marker_pair.bl_idname, icon="EMPTY_AXIS")

        layout.operator(GT_OT_transfer.bl_idname, icon="MOD_CLOTH")
        if s.status:
            layout.label(text=s.status)
        if s.last_error:
            err = layout.column()
            err.alert = True
            for chunk in wrap(s.last_error, 60):
                err.label(text=chunk)
        for line in s.summary.splitlines():
            layout.label(text=line)


def wrap(text, width):
    words, lines, line = text.split(), [], ""
    for w in words:
        if line and len(line) + 1 + len(w) > width:
            lines.append(line)
            line = w
        else:
            line = f"{line} {w}".strip()
    return lines + ([line] if line else [])


CLASSES = (
    GT_Preferences,
    GT_GarmentItem,
    GT_Settings,
    GT_OT_transfer,
    GT_OT_add_marker_pair,
    GT_OT_garment_add,
    GT_OT_garment_remove,
    GT_UL_garments,
    GT_PT_panel,
)


def register():
    for cls in CLASSES:
        bpy.utils.register_class(cls)
    bpy.types.Scene.gt_settings = bpy.props.PointerProperty(type=GT_Settings)


def unregister():
    del bpy.types.Scene.gt_settings
    for cls in reversed(CLASSES):
        bpy.utils.unregister_class(cls)
