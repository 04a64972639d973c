# Export the shape-key animation of .blend files for mien-check.
#
#   blender -b --factory-startup -Y --python mien_check_export.py -- [--ready PATH] \
#       [--object NAME] [--samples-per-frame N] --job IN.blend OUT.json [--job ...]
#
# --ready PATH: an empty file written as soon as bpy works, before any job, so that mien-check
# can tell a Blender that never got to run this script (its short start failed) from a job
# that failed.
# For each job, OUT.json gets either {"error": "..."} or the object's shape-key channels, and
# OUT.json.bin their numbers as 32-bit floats (little-endian; what Blender stores), so that a
# take of 100 000 keys costs no decimal printing and parsing. Per channel, JSON gives its name,
# slider range, and where its numbers are in the .bin ("offset", in floats):
#   keys      frame, value of each key: 2 * keys floats
#   handles   if the curve has Bezier segments: each key's interpolation (Keyframe enum as a
#             float), then its left and right handles (x, y): 5 * keys floats. mien-check
#             evaluates these segments itself, exactly (check/bezier.hpp).
#   samples   frame, value pairs evaluated by Blender (fc.evaluate) between the keys of every
#             other segment that can leave the straight line between its keys (easing modes),
#             and of every segment of a curve with F-modifiers, at --samples-per-frame N
#             (default: the add-on's Check's rule, curves.SAMPLES_PER_FRAME): 2 * samples floats.
# Standard library and bpy only, and the add-on's own reader of the Key's curves: its curves.py
# (with the between-key sampling rule Check uses) and compat.py (the slot-aware access of every
# Blender version), found beside this script as mien_curves.py and mien_compat.py (build tree,
# installed), else in the source tree's addon/mien/. Files are opened without running their
# scripts.
import array
import importlib.util
import json
import os
import sys

import bpy


def _load_addon_module(name):
    """The add-on's module `name`, registered as mien_<name> (curves.py imports mien_compat)."""
    here = os.path.dirname(os.path.abspath(__file__))
    for path in (os.path.join(here, "mien_%s.py" % name),
                 os.path.join(here, "..", "..", "addon", "mien", "%s.py" % name)):
        if os.path.isfile(path):
            spec = importlib.util.spec_from_file_location("mien_" + name, path)
            module = importlib.util.module_from_spec(spec)
            sys.modules["mien_" + name] = module
            spec.loader.exec_module(module)
            return module
    raise SystemExit("mien_check_export.py: mien_%s.py is missing beside %s" % (name, here))


_load_addon_module("compat")
curves = _load_addon_module("curves")


def parse_args(argv):
    args = argv[argv.index("--") + 1:] if "--" in argv else []
    opts = {"object": None, "spf": curves.SAMPLES_PER_FRAME, "jobs": [], "ready": None}
    i = 0
    while i < len(args):
        a = args[i]
        if a == "--object":
            opts["object"] = args[i + 1]
            i += 2
        elif a == "--samples-per-frame":
            opts["spf"] = max(1, int(args[i + 1]))
            i += 2
        elif a == "--ready":
            opts["ready"] = args[i + 1]
            i += 2
        elif a == "--job":
            opts["jobs"].append((args[i + 1], args[i + 2]))
            i += 3
        else:
            raise SystemExit("mien_check_export.py: unknown argument %r" % a)
    return opts


def shape_key_objects():
    out = []
    for obj in bpy.data.objects:
        data = getattr(obj, "data", None)
        key = getattr(data, "shape_keys", None) if data is not None else None
        if key is not None and len(key.key_blocks) > 1:
            out.append(obj)
    return out


def is_animated(obj):
    return bool(curves.shape_key_curves(obj.data.shape_keys))


def pick_object(name):
    candidates = shape_key_objects()
    if name is not None:
        obj = bpy.data.objects.get(name)
        if obj is None:
            names = ", ".join(sorted(o.name for o in candidates)) or "none"
            raise LookupError("no object named '%s' (objects with shape keys: %s)" % (name, names))
        if obj not in candidates:
            raise LookupError("object '%s' has no shape keys" % name)
        return obj
    animated = [o for o in candidates if is_animated(o)]
    if len(animated) == 1:
        return animated[0]
    if not animated:
        names = ", ".join(sorted(o.name for o in candidates)) or "none"
        raise LookupError("no object has animated shape keys (objects with shape keys: %s)" % names)
    raise LookupError("several objects have animated shape keys (%s): choose one with --object"
                      % ", ".join(sorted(o.name for o in animated)))


def export_object(obj, spf, numbers):
    """The object's channels as JSON; their numbers are appended to `numbers` (array of float)."""
    key = obj.data.shape_keys
    if not key.use_relative:
        raise ValueError("object '%s' uses absolute shape keys (evaluation time), which Mien does not check"
                         % obj.name)
    fcurves = curves.shape_key_curves(key)
    notes = []
    channels = []
    for kb in curves.channel_blocks(key):
        fc = fcurves.get(curves.data_path(kb.name))
        ch = {"name": kb.name, "slider_min": kb.slider_min, "slider_max": kb.slider_max,
              "value": kb.value, "offset": len(numbers), "keys": 0, "handles": False, "samples": 0}
        if fc is not None and fc.mute:
            notes.append("%s: its F-curve is muted and was not checked" % kb.name)
            fc = None
        if fc is not None:
            between = curves.BetweenKeys(fc, spf)
            numbers.extend(between.co)
            ch["keys"] = len(between.co) // 2
            if between.interpolation is not None:
                numbers.extend(array.array("f", between.interpolation))
                numbers.extend(between.handle_left)
                numbers.extend(between.handle_right)
                ch["handles"] = True
            numbers.extend(array.array("f", between.samples))
            ch["samples"] = len(between.samples) // 2
            if between.modified:
                notes.append("%s: its F-curve has modifiers: checked at its keys' values and at %d samples "
                             "per frame between them" % (kb.name, spf))
        channels.append(ch)
    drivers = key.animation_data.drivers if key.animation_data else []
    for d in drivers:
        notes.append("%s is driven, not keyed: not checked" % d.data_path)
    scene = bpy.context.scene
    return {
        "object": obj.name,
        "fps": scene.render.fps / scene.render.fps_base,
        "frame_start": scene.frame_start,
        "frame_end": scene.frame_end,
        "channels": channels,
        "notes": notes,
    }


def run_job(path, out_path, opts):
    try:
        bpy.ops.wm.open_mainfile(filepath=path, load_ui=False, use_scripts=False)
    except RuntimeError as e:  # not a .blend, unreadable, ...
        msg = str(e).strip().replace("Error: ", "")
        return {"error": "Blender cannot open it: %s" % (msg.splitlines()[-1] if msg else "unknown error")}
    numbers = array.array("f")
    try:
        obj = pick_object(opts["object"])
        data = export_object(obj, opts["spf"], numbers)
    except (LookupError, ValueError) as e:
        return {"error": str(e.args[0] if e.args else e)}
    data["file"] = path
    data["numbers"] = len(numbers)
    if sys.byteorder != "little":
        numbers.byteswap()
    with open(out_path + ".bin", "wb") as f:
        numbers.tofile(f)
    return data


def main():
    opts = parse_args(sys.argv)
    if opts["ready"] and hasattr(bpy.utils, "escape_identifier") and hasattr(bpy.ops.wm, "open_mainfile"):
        open(opts["ready"], "w").close()
    for path, out_path in opts["jobs"]:
        result = run_job(path, out_path, opts)
        # The JSON last: mien-check reads a job's .bin only once its JSON is there.
        with open(out_path, "w", encoding="utf-8") as f:
            json.dump(result, f, separators=(",", ":"))


main()
