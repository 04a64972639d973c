"""The extension zip, installed the way a user installs it (Get Extensions > Install from Disk:
Blender's own operator extensions.package_install_files) into a fresh Blender 4.2+ (bpy) with
scratch user folders: it enables, loads the libmien inside it, and one enforced edit works.

    BUILD/bpy/LABEL/blender -b --python-exit-code 1 --python test_install.py -- ZIP

BLENDER_USER_CONFIG, BLENDER_USER_SCRIPTS and BLENDER_USER_EXTENSIONS must name scratch
folders (ctest sets them; they are emptied first). $MIEN_LIBRARY must not be set: the library
has to come from the extension. Exits 1 with the first failed expectation."""
import importlib
import os
import shutil
import sys

import bpy


def expect(cond, what):
    if not cond:
        print("extension install test FAILED: " + what, file=sys.stderr)
        sys.stdout.flush()
        sys.exit(1)
    print("ok: " + what)


zip_path = os.path.abspath(sys.argv[sys.argv.index("--") + 1])
expect(os.path.isfile(zip_path), "the zip %s exists" % zip_path)
expect("MIEN_LIBRARY" not in os.environ, "MIEN_LIBRARY is not set (the library must come from the extension)")
user_ext = os.environ.get("BLENDER_USER_EXTENSIONS", "")
expect(user_ext and os.path.isdir(user_ext), "BLENDER_USER_EXTENSIONS names a scratch folder")
for var in ("BLENDER_USER_EXTENSIONS", "BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG"):
    folder = os.environ[var]
    for name in os.listdir(folder):
        path = os.path.join(folder, name)
        shutil.rmtree(path) if os.path.isdir(path) and not os.path.islink(path) else os.remove(path)

repo = next((r for r in bpy.context.preferences.extensions.repos if r.module == "user_default"), None)
expect(repo is not None and repo.directory.startswith(user_ext),
       "the user repository is in the scratch folder (%s)" % (repo.directory if repo else None))
result = bpy.ops.extensions.package_install_files(filepath=zip_path, repo="user_default", enable_on_install=True)
expect(result == {'FINISHED'}, "package_install_files finished (%s)" % result)

name = "bl_ext.user_default.mien"
expect(name in bpy.context.preferences.addons, "the extension is enabled as %s" % name)
mien = sys.modules.get(name)
expect(mien is not None and os.path.dirname(mien.__file__) == os.path.join(repo.directory, "mien"),
       "it was imported from the installed folder")
engine = importlib.import_module(name + ".engine")
expect(engine.available(), "libmien loaded (%s)" % (engine.library_path() if engine.available() else engine.load_error()))
expect(engine.library_path().startswith(os.path.join(repo.directory, "mien")),
       "from the extension's own lib/ (%s)" % engine.library_path())

# One enforced edit, through the installed extension's modules.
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
print("extension install test passed on Blender %s" % bpy.app.version_string)
