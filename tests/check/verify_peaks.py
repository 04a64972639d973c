# Checks mien-check's between-key records against Blender's own evaluation (run inside Blender):
#   blender -b --factory-startup --python-exit-code 1 --python verify_peaks.py -- SCENE.blend REPORT.json
# For every between_keys record of the report's first input: Blender's fc.evaluate at the
# record's frame gives its measured value, and no frame of its key interval (every 0.01 frame)
# leaves the allowed interval further than the record says. Prints one summary line; exits 1 on
# the first mismatch.
import json
import os
import sys

import bpy

# the add-on's compat.py, alone: the Key's curves through its slot on every Blender version
sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "addon", "mien"))
import compat  # noqa: E402

scene, report = sys.argv[sys.argv.index("--") + 1:][:2]
bpy.ops.wm.open_mainfile(filepath=scene, load_ui=False, use_scripts=False)
with open(report, encoding="utf-8") as f:
    entry = json.load(f)["inputs"][0]
obj = bpy.data.objects[entry["object"]]
curves = {fc.data_path: fc for fc in compat.key_fcurves(obj.data.shape_keys)}
checked = 0
worst_value = worst_frame = 0.0
for v in entry["violations"]:
    if v["kind"] != "between_keys":
        continue
    (channel,), (frame,) = v["channels"], v["frames"]
    fc = curves['key_blocks["%s"].value' % channel]
    lo, hi = (x if x is not None else float("inf") * s for x, s in zip(v["allowed"], (-1, 1)))
    measured = v["measured"]
    blender = fc.evaluate(frame)
    if abs(blender - measured) > 1e-5:
        raise SystemExit("%s at %r: mien-check says %r, Blender evaluates %r" % (channel, frame, measured, blender))
    excess = max(lo - measured, measured - hi)
    a, b = v["between"]
    n = int(round((b - a) * 100))
    for i in range(1, n):
        t = a + i / 100
        e = max(lo - fc.evaluate(t), fc.evaluate(t) - hi)
        if e > excess + 1e-5:
            raise SystemExit("%s: at %r the curve is %r out of [%r, %r], more than the reported peak %r at %r"
                             % (channel, t, e, lo, hi, measured, frame))
    worst_value = max(worst_value, abs(blender - measured))
    checked += 1
print("verified %d between-key peaks; largest difference from Blender %.3g" % (checked, worst_value))
