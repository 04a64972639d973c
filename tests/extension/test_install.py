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

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from install_support import enforced_edit, expect, start  # noqa: E402

zip_path = start(("BLENDER_USER_EXTENSIONS", "BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG"))
user_ext = os.environ["BLENDER_USER_EXTENSIONS"]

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

enforced_edit(name)

# A library put by hand into the extension's user folder (which survives upgrades, unlike the
# extension's own folder) is found when the extension's lib/ has none.
native_library = importlib.import_module(name + ".native_library")
user_lib = bpy.utils.extension_path_user(name, path="lib", create=True)
expect(native_library.extension_user_lib_dir(name) == user_lib,
       "the add-on names the extension's user folder %s" % user_lib)
installed = engine.library_path()
engine.unload()
moved = os.path.join(user_lib, os.path.basename(installed))
shutil.move(installed, moved)
engine.load()
expect(engine.available() and engine.library_path() == moved,
       "with lib/ empty, libmien loads from the extension's user folder (%s)"
       % (engine.library_path() if engine.available() else engine.load_error()))
enforced_edit(name)
print("extension install test passed on Blender %s" % bpy.app.version_string)
