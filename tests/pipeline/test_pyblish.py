"""The Pyblish validator integrations/pyblish/validate_mien_check.py, run by the real
pyblish-base (from PyPI) with the real mien-check: on Live Link Face takes outside Blender,
and inside Blender on the current file, saved and with unsaved changes.

Run by ctest with the pipeline venv's Python (tests/pipeline/install_deps.sh):
  python test_pyblish.py [CLASS]
Needs MIEN_CHECK, MIEN_SOURCE_DIR, MIEN_SHARED_DIR; MIEN_BLENDER (default blender) for the
Blender tests.
"""
import json
import os
import shutil
import subprocess
import sys
import tempfile
import unittest

import pyblish.api
import pyblish.util

HERE = os.path.dirname(os.path.abspath(__file__))
SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(HERE, "..", ".."))
SHARED = os.environ.get("MIEN_SHARED_DIR", os.path.join(SOURCE, "..", "shared"))
DATA = os.path.join(SHARED, "data", "livelinkface")
PLUGINS = os.path.join(SOURCE, "integrations", "pyblish")
REQS = os.path.join(SOURCE, "examples", "requirements", "livelinkface-take.toml")
CHECK = os.environ.get("MIEN_CHECK", "mien-check")
BLENDER = os.environ.get("MIEN_BLENDER", "blender")

EXTRACTED = []


class ExtractTake(pyblish.api.InstancePlugin):
    """Stands for whatever a studio extracts after validation: it must not run after a failure."""
    order = pyblish.api.ExtractorOrder
    families = ["facial"]

    def process(self, instance):
        EXTRACTED.append(instance.name)


def excerpt(tmp, take, rows, name):
    with open(os.path.join(DATA, take), encoding="utf-8") as f:
        lines = f.readlines()
    path = os.path.join(tmp, name)
    with open(path, "w", encoding="utf-8") as f:
        f.writelines(lines[:rows + 1])
    return path


def result_of(context, plugin_name):
    (result,) = [r for r in context.data["results"] if r["plugin"].__name__ == plugin_name and r["instance"] is not None]
    return result


class OutsideBlender(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="mien-pyblish-test-")
        self.addCleanup(shutil.rmtree, self.tmp, True)
        pyblish.api.deregister_all_paths()
        pyblish.api.deregister_all_plugins()
        pyblish.api.register_plugin_path(PLUGINS)
        pyblish.api.register_plugin(ExtractTake)
        self.addCleanup(pyblish.api.deregister_all_paths)
        self.addCleanup(pyblish.api.deregister_all_plugins)
        del EXTRACTED[:]

    def publish(self, **data):
        context = pyblish.api.Context()
        instance = context.create_instance("face", families=["facial"])
        instance.data.update({"mienCheck": CHECK, "mienRequirements": [REQS]}, **data)
        pyblish.util.publish(context)
        return context, instance

    def test_the_plugin_is_discovered_at_validator_order(self):
        (plugin,) = [p for p in pyblish.api.discover() if p.__name__ == "ValidateMienCheck"]
        self.assertTrue(issubclass(plugin, pyblish.api.InstancePlugin))
        self.assertEqual(plugin.order, pyblish.api.ValidatorOrder)

    def test_a_take_that_meets_its_requirements_publishes(self):
        context, instance = self.publish(mienSource=excerpt(self.tmp, "facial.csv", 120, "facial_a.csv"))
        result = result_of(context, "ValidateMienCheck")
        self.assertTrue(result["success"], result["error"])
        self.assertEqual(instance.data["mienReport"]["exit"], 0)
        self.assertEqual(instance.data["mienReport"]["inputs"][0]["keys"], 52 * 120)
        self.assertEqual(EXTRACTED, ["face"])

    def test_violations_fail_the_publish_with_the_report(self):
        take = excerpt(self.tmp, "apfel.csv", 450, "apfel_jaw.csv")
        context, instance = self.publish(mienSource=take)
        result = result_of(context, "ValidateMienCheck")
        self.assertFalse(result["success"])
        message = str(result["error"])
        self.assertIn(take + " violates its requirements", message)
        self.assertIn("jaw speed", message)
        self.assertIn("frame 398.945-399.945  JawOpen  speed 0.436989/frame not in [-0.4, 0.4]/frame", message)
        self.assertEqual(instance.data["mienReport"]["exit"], 1)
        self.assertEqual(EXTRACTED, [], "pyblish stops before extraction when validation failed")

    def test_a_take_that_cannot_be_read_fails_the_publish(self):
        broken = os.path.join(self.tmp, "broken.csv")
        with open(broken, "w", encoding="utf-8") as f:
            f.write("Timecode,BlendShapeCount,JawOpen\nnot a take\n")
        context, _ = self.publish(mienSource=broken)
        result = result_of(context, "ValidateMienCheck")
        self.assertFalse(result["success"])
        self.assertIn("broken.csv could not be checked", str(result["error"]))
        self.assertIn("broken.csv: error:", str(result["error"]))
        self.assertEqual(EXTRACTED, [])

    def test_requirements_from_the_environment_or_none(self):
        take = excerpt(self.tmp, "facial.csv", 60, "facial_b.csv")
        os.environ["MIEN_REQUIREMENTS"] = REQS
        try:
            context, _ = self.publish(mienSource=take, mienRequirements=None)
            self.assertTrue(result_of(context, "ValidateMienCheck")["success"])
            del os.environ["MIEN_REQUIREMENTS"]
            context, _ = self.publish(mienSource=take, mienRequirements=None)
            result = result_of(context, "ValidateMienCheck")
            self.assertFalse(result["success"])
            self.assertIn("no requirement files", str(result["error"]))
        finally:
            os.environ.pop("MIEN_REQUIREMENTS", None)


# Inside Blender: publishes the current file of a scene this script makes, saved, then with an
# unsaved change that breaks a requirement; prints one JSON line of what it saw.
BLENDER_SCRIPT = r"""
import json, os, sys
import bpy
args = json.loads(sys.argv[sys.argv.index("--") + 1])
sys.path[:0] = args["sys_path"]
import pyblish.api, pyblish.util

bpy.ops.wm.read_factory_settings(use_empty=True)
mesh = bpy.data.meshes.new("Face")
mesh.from_pydata([(0, 0, 0), (1, 0, 0), (0, 1, 0)], [], [(0, 1, 2)])
face = bpy.data.objects.new("Face", mesh)
bpy.context.scene.collection.objects.link(face)
face.shape_key_add(name="Basis")
jaw = face.shape_key_add(name="JawOpen")
for frame, value in ((1, 0.0), (11, 0.5), (21, 0.2)):
    jaw.value = value
    jaw.keyframe_insert("value", frame=frame)
bpy.ops.wm.save_as_mainfile(filepath=args["blend"])

pyblish.api.register_host("blender")
pyblish.api.register_plugin_path(args["plugins"])

def publish():
    context = pyblish.api.Context()
    instance = context.create_instance("Face", families=["animation"])
    instance.data.update(mienCheck=args["check"], mienRequirements=[args["requirements"]])
    pyblish.util.publish(context)
    (r,) = [r for r in context.data["results"] if r["plugin"].__name__ == "ValidateMienCheck"]
    return {"success": r["success"], "error": str(r["error"] or ""),
            "exit": instance.data.get("mienReport", {}).get("exit")}

out = {"saved": publish()}
jaw.value = 0.97  # an unsaved edit: the key at frame 11 keyed again, as an animator would
jaw.keyframe_insert("value", frame=11)
out["unsaved"] = publish()
out["filepath_after"] = bpy.data.filepath
print("RESULT " + json.dumps(out))
"""


class InsideBlender(unittest.TestCase):
    def test_the_current_scene_saved_and_with_unsaved_changes(self):
        tmp = tempfile.mkdtemp(prefix="mien-pyblish-blender-")
        self.addCleanup(shutil.rmtree, tmp, True)
        blend = os.path.join(tmp, "shot.blend")
        requirements = os.path.join(tmp, "jaw.toml")
        with open(requirements, "w", encoding="utf-8") as f:
            f.write('[[requirement]]\nname = "jaw range"\nscope = "channel"\nchannel = "jawOpen"\n'
                    'constraint = "v in [0, 0.95]"\n')
        script = os.path.join(tmp, "publish.py")
        with open(script, "w", encoding="utf-8") as f:
            f.write(BLENDER_SCRIPT)
        pyblish_dir = os.path.dirname(os.path.dirname(pyblish.__file__))
        args = {"sys_path": [pyblish_dir], "plugins": PLUGINS, "check": CHECK, "requirements": requirements,
                "blend": blend}
        p = subprocess.run([BLENDER, "-b", "--factory-startup", "--python-exit-code", "1", "--python", script,
                            "--", json.dumps(args)], capture_output=True, text=True, timeout=300)
        self.assertEqual(p.returncode, 0, p.stdout[-3000:] + p.stderr[-3000:])
        (line,) = [l for l in p.stdout.splitlines() if l.startswith("RESULT ")]
        out = json.loads(line[len("RESULT "):])
        self.assertTrue(out["saved"]["success"], out["saved"]["error"])
        self.assertEqual(out["saved"]["exit"], 0)
        self.assertFalse(out["unsaved"]["success"])
        self.assertEqual(out["unsaved"]["exit"], 1)
        # The scene as it is in Blender was checked, not the file on disk.
        self.assertIn(blend, out["unsaved"]["error"])
        self.assertIn("violates its requirements", out["unsaved"]["error"])
        self.assertIn("jaw range", out["unsaved"]["error"])
        self.assertEqual(out["filepath_after"], blend, "the copy leaves the current file's path alone")
        # The file on disk is as it was saved: it still passes.
        rc = subprocess.run([CHECK, blend, "--requirements", requirements], capture_output=True, text=True).returncode
        self.assertEqual(rc, 0)


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0]] + sys.argv[1:])
