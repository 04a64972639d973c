"""The all-platforms zip, installed the way a Blender 3.4-4.1 user installs an add-on
(Preferences > Add-ons > Install: Blender's own operator preferences.addon_install) into a fresh
Blender with scratch user folders: it enables, loads its own Linux library (the release build,
not this machine's development one), and one enforced edit works.

    blender -b --factory-startup --python-exit-code 1 --python test_install_legacy.py -- ZIP

BLENDER_USER_SCRIPTS and BLENDER_USER_CONFIG must name scratch folders (ctest sets them; they
are emptied first). $MIEN_LIBRARY must not be set. Exits 1 with the first failed expectation."""
import os
import sys

import addon_utils

import bpy

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from install_support import enforced_edit, expect, start  # noqa: E402

zip_path = start(("BLENDER_USER_SCRIPTS", "BLENDER_USER_CONFIG"))
result = bpy.ops.preferences.addon_install(filepath=zip_path, overwrite=True)
expect(result == {'FINISHED'}, "preferences.addon_install finished (%s)" % result)
installed = os.path.join(bpy.utils.user_resource('SCRIPTS', path="addons"), "mien")
expect(os.path.isfile(os.path.join(installed, "__init__.py")),
       "the add-on was unpacked into the user add-on folder (%s)" % installed)
result = bpy.ops.preferences.addon_enable(module="mien")
expect(result == {'FINISHED'}, "preferences.addon_enable finished (%s)" % result)
expect("mien" in bpy.context.preferences.addons, "the add-on is enabled as mien")
expect(addon_utils.check("mien")[1], "addon_utils reports it loaded")
engine = sys.modules["mien.engine"]
expect(engine.available(), "libmien loaded (%s)" % (engine.library_path() if engine.available() else engine.load_error()))
expect(engine.library_path() == os.path.join(installed, "lib", "libmien.so"),
       "from the add-on's own lib/ (%s)" % engine.library_path())
with open(engine.library_path(), "rb") as shipped, \
        open(os.path.join(os.path.dirname(zip_path), "release", "linux-x64", "dist", "libmien.so"), "rb") as built:
    expect(shipped.read() == built.read(), "it is the linux-x64 release build")

enforced_edit("mien")
print("legacy install test passed on Blender %s" % bpy.app.version_string)
