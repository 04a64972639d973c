"""What the install tests share: their expectations, the zip they are given, scratch user
folders, and one enforced edit through the installed copy of the add-on."""
import importlib
import os
import shutil
import sys

import bpy


def expect(cond, what):
    """Exits 1 with `what` when cond is false (the first failed expectation ends the test)."""
    if not cond:
        print("install test FAILED: " + what, file=sys.stderr)
        sys.stdout.flush()
        sys.exit(1)
    print("ok: " + what)


def start(folder_variables):
    """The zip named after "--" on the command line, once the user folders named by the
    environment variables `folder_variables` (scratch folders) are emptied."""
    zip_path = os.path.abspath(sys.argv[sys.argv.index("--") + 1])
    expect(os.path.isfile(zip_path), "the zip %s exists" % zip_path)
    expect("MIEN_LIBRARY" not in os.environ, "MIEN_LIBRARY is not set (the library must come from the zip)")
    for var in folder_variables:
        folder = os.environ.get(var, "")
        expect(folder and os.path.isdir(folder), "%s names a scratch folder" % var)
        for name in os.listdir(folder):
            path = os.path.join(folder, name)
            shutil.rmtree(path) if os.path.isdir(path) and not os.path.islink(path) else os.remove(path)
    return zip_path


def enforced_edit(name):
    """One enforced edit through the installed add-on, whose module is `name`
    (bl_ext.user_default.mien, or mien for a legacy add-on)."""
    compat = importlib.import_module(name + ".compat")
    sessions = importlib.import_module(name + ".sessions")
    mesh = bpy.data.meshes.new("Face")
    mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
    obj = bpy.data.objects.new("Face", mesh)
    bpy.context.scene.collection.objects.link(obj)
    obj.shape_key_add(name="Basis")
    obj.shape_key_add(name="JawOpen", from_mix=False)
    key = mesh.shape_keys
    fc = compat.new_fcurve(key, 'key_blocks["JawOpen"].value')
    fc.keyframe_points.add(4)
    fc.keyframe_points.foreach_set("co", [1, 0.0, 10, 0.2, 20, 0.0, 60, 0.0])
    fc.keyframe_points.foreach_set("select_control_point", [False] * 4)
    for k in fc.keyframe_points:
        k.interpolation = 'LINEAR'
    fc.update()
    bpy.context.view_layer.objects.active = obj
    props = bpy.context.scene.mien
    props.enabled = False  # a second run starts enforcement afresh on its own face
    props.enabled = True
    s = sessions.get_session()
    expect(s is not None, "Mien has a session for the face (%s)" % sessions.session_error(obj))
    s.model.requirements_load_string('set = "face"\nsource = "physical"\n[[requirement]]\nname = "jaw step"\n'
                                     'scope = "channel"\nchannel = "JawOpen"\nconstraint = "v1 - v0 in [-0.3, 0.3]"\n',
                                     "jaw.toml")
    s.model_changed()
    fc = compat.find_fcurve(key, 'key_blocks["JawOpen"].value')
    fc.keyframe_points[1].co = (10, 0.5)
    bpy.context.view_layer.update()
    sessions.flush()
    values = [round(k.co[1], 4) for k in fc.keyframe_points]
    expect(values[1] == 0.5 and values[0] >= 0.2 - 1e-4 and values[2] >= 0.2 - 1e-4,
           "the edit was kept and its neighbours repaired (%s)" % values)
    expect(s.model.check().get("violations", []) == [], "no requirement is violated")
