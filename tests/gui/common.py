"""Shared helpers of the real-window tests (run under Xvfb with --enable-event-simulate).

Each test script builds its scene, turns the 3D viewport into a Graph Editor, and drives the
window from a generator registered with bpy.app.timers: every `yield seconds` returns control to
Blender's event loop. Results are printed as "N passed, N failed" and the exit code says it too.
"""
import array
import os
import sys
import time
import traceback

import bpy

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(ROOT, "tests", "blender"))

SHOTS = os.environ.get("MIEN_SCREENSHOTS") or os.path.join(
    os.environ.get("TMPDIR", "/tmp"), "mien-screenshots")

import mien  # noqa: E402
from mien import compat, engine, sessions  # noqa: E402
from conftest import keys  # noqa: E402,F401  (the headless suite's reader; the tests import it from here)

if not hasattr(bpy.types.Scene, "mien"):
    mien.register()
bpy.context.preferences.view.show_splash = False


class Results:
    def __init__(self):
        self.passed = 0
        self.failed = 0
        self.lines = []

    def check(self, cond, what):
        if cond:
            self.passed += 1
            self.lines.append("PASS " + what)
        else:
            self.failed += 1
            self.lines.append("FAIL " + what)
        print(self.lines[-1], flush=True)
        return cond

    def finish(self):
        print("\n".join(self.lines))
        print("%d passed, %d failed" % (self.passed, self.failed), flush=True)
        os._exit(0 if self.failed == 0 and self.passed > 0 else 1)


JAW_SMILE = {"JawOpen": [(1, 0.0), (10, 0.2), (20, 0.0), (60, 0.0)],
             "Smile": [(1, 0.1), (30, 1.0), (60, 0.1)]}


def enforced_face(requirements, curves=None, window=24):
    """The test face (tests/blender/conftest.make_face; JAW_SMILE unless curves), Live
    Enforcement on with the given local window, the requirement text loaded. Returns the
    session."""
    from conftest import load_requirements, make_face
    make_face(curves or JAW_SMILE)
    scene = bpy.context.scene
    scene.mien.window = window
    scene.mien.enabled = True
    s = sessions.get_session()
    load_requirements(s, requirements)
    return s


def graph_area():
    win = bpy.context.window_manager.windows[0]
    areas = [a for a in win.screen.areas if a.type == 'GRAPH_EDITOR']
    if areas:
        return win, areas[0]
    big = max(win.screen.areas, key=lambda a: a.width * a.height)
    big.type = 'GRAPH_EDITOR'
    return win, big


def window_region(area):
    return next(r for r in area.regions if r.type == 'WINDOW')


def key_to_window(area, frame, value):
    reg = window_region(area)
    x, y = reg.view2d.view_to_region(frame, value, clip=False)
    return reg.x + x, reg.y + y


def value_to_window_y(area, value):
    return key_to_window(area, 0, value)[1]


def ev(win, type, value, x, y, **kw):
    win.event_simulate(type=type, value=value, x=int(x), y=int(y), **kw)


def press(win, type, x, y, **kw):
    """A key or button pressed and released (the release carries no text)."""
    ev(win, type, 'PRESS', x, y, **kw)
    kw.pop("unicode", None)
    ev(win, type, 'RELEASE', x, y, **kw)


def undo(win, x, y, redo=False):
    """Ctrl+Z, or Ctrl+Shift+Z with redo."""
    press(win, 'Z', x, y, ctrl=True, shift=redo, unicode='Z' if redo else 'z')


def undo_redo(res, win, x, y, now, before, after, what):
    """Ctrl+Z, then Ctrl+Shift+Z, with the mouse at (x, y): the first must show exactly
    `before`, the second exactly `after` (all_keys() snapshots); now() reads the current one."""
    undo(win, x, y)
    yield 1.0
    got = now()
    res.check(got == before, "%s: one Ctrl+Z restores the state before exactly (%s)"
              % (what, describe_difference(before, got)))
    undo(win, x, y, redo=True)
    yield 1.0
    got = now()
    res.check(got == after, "%s: Ctrl+Shift+Z brings back the state after exactly (%s)"
              % (what, describe_difference(after, got)))


KEY_NAMES = {"0": 'ZERO', "1": 'ONE', "2": 'TWO', "3": 'THREE', "4": 'FOUR', "5": 'FIVE',
             "6": 'SIX', "7": 'SEVEN', "8": 'EIGHT', "9": 'NINE', ".": 'PERIOD', "-": 'MINUS'}


def type_number(win, x, y, text, shot=None):
    """Type a number into the field under (x, y): Enter over a number field starts editing its
    text, Ctrl+A selects it, the digits replace it, Enter confirms. shot: a screenshot's name,
    taken before the confirming Enter."""
    press(win, 'RET', x, y)
    yield 0.3
    press(win, 'A', x, y, ctrl=True)
    for ch in text:
        ev(win, KEY_NAMES[ch], 'PRESS', x, y, unicode=ch)
        ev(win, KEY_NAMES[ch], 'RELEASE', x, y)
        yield 0.05
    if shot:
        screenshot(win, shot)
    press(win, 'RET', x, y)
    yield 0.5


class RedrawCounter:
    """Counts the redraws of one area's main region (a draw handler runs in every area of its
    space type, so the area is told apart by its pointer)."""

    def __init__(self, space_type, area):
        self.count = 0
        self._area = area.as_pointer()
        self._space_type = space_type
        self._handle = space_type.draw_handler_add(self._counted, (), 'WINDOW', 'POST_PIXEL')

    def _counted(self):
        area = bpy.context.area
        if area is not None and area.as_pointer() == self._area:
            self.count += 1

    def remove(self):
        self._space_type.draw_handler_remove(self._handle, 'WINDOW')


def redraws_of_move(counter, win, x, y, settle=0.8, at_most=5.0):
    """Sends one mouse move and returns the redraws it caused: counted until the first redraw
    came and then `settle` seconds passed with no more (a second redraw that a handler or timer
    asks for comes within that), so a busy machine delays the count but does not change it."""
    counter.count = 0
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    start = time.monotonic()
    while counter.count == 0 and time.monotonic() - start < at_most:
        yield 0.02
    seen, quiet_since = counter.count, time.monotonic()
    while time.monotonic() - quiet_since < settle:
        yield 0.05
        if counter.count != seen:
            seen, quiet_since = counter.count, time.monotonic()
    return counter.count


def screenshot(win, name):
    os.makedirs(SHOTS, exist_ok=True)
    path = os.path.join(SHOTS, name)
    with bpy.context.temp_override(window=win):
        bpy.ops.screen.screenshot(filepath=path)
    print("screenshot", path, flush=True)
    return path


def load_png(path):
    """The screenshot as a numpy array [row from the bottom][x][rgba], values 0..1: rows count
    from the bottom like window coordinates (event_simulate, view_to_region + region.x/y)."""
    import numpy
    img = bpy.data.images.load(path, check_existing=False)
    try:
        w, h = img.size
        buf = numpy.empty(w * h * 4, dtype=numpy.float32)
        img.pixels.foreach_get(buf)
        return buf.reshape(h, w, 4)
    finally:
        bpy.data.images.remove(img)


def color_near(px, x, y, rgb, tol=0.12, radius=3):
    """How many pixels within `radius` of window point (x, y) have colour rgb (each channel
    within tol)."""
    import numpy
    x, y = int(round(x)), int(round(y))
    patch = px[max(0, y - radius):y + radius + 1, max(0, x - radius):x + radius + 1, :3]
    d = numpy.abs(patch - numpy.array(rgb, dtype=numpy.float32)).max(axis=2)
    return int((d <= tol).sum())


def _longest_run(indices, gap=1):
    """(first, last) of the longest stretch of sorted indices with steps of at most gap."""
    best, start, prev = None, None, None
    for i in list(indices) + [None]:
        if i is not None and prev is not None and i - prev <= gap:
            prev = i
            continue
        if start is not None and (best is None or prev - start > best[1] - best[0]):
            best = (start, prev)
        start = prev = i
    return best


def popup_rect(px, min_width=300):
    """(x, y, w, h) in window coordinates of the popup (a report, a menu) drawn in a
    load_png() array, or None: the largest block in the theme's menu background colour. OCR of
    just that block is not disturbed by what lies around it (a Graph Editor's scale numbers)
    wherever Blender puts the popup, and the popup's width follows its message."""
    import numpy
    rgb = numpy.array(bpy.context.preferences.themes[0].user_interface.wcol_menu_back.inner[:3],
                      dtype=numpy.float32)
    inside = numpy.abs(px[..., :3] - rgb).max(axis=2) <= 1.5 / 255
    # a popup's rows are mostly its background, but a line of text and the separator under its
    # title break that for a few rows: allow gaps
    rows = _longest_run(numpy.nonzero(inside.sum(axis=1) >= min_width // 3)[0], gap=16)
    if rows is None:
        return None
    cols = _longest_run(numpy.nonzero(inside[rows[0]:rows[1] + 1].mean(axis=0) > 0.5)[0])
    if cols is None or cols[1] - cols[0] + 1 < min_width:
        return None
    return cols[0], rows[0], cols[1] - cols[0] + 1, rows[1] - rows[0] + 1


def ocr_words(px, x0, y0, w, h, rotate=False, scale=4, threshold=None):
    """Words tesseract reads in the window rectangle (x0, y0, w, h) of a load_png() array:
    [(text, confidence, x, y)] with (x, y) the word's centre in window coordinates. rotate=True
    reads text that runs top to bottom (the sidebar's tabs). Blender draws light text on dark
    grey: the patch is turned to grey, inverted and enlarged so tesseract reads small UI text.
    threshold: a brightness (0..1) above which a pixel counts as text and the rest as background
    (black on white: a panel of another shade, or widgets behind the text, then no longer
    disturb tesseract; dimmed labels are lost)."""
    import numpy
    import subprocess
    import tempfile
    x0, y0, w, h = int(x0), int(y0), int(w), int(h)
    patch = px[y0:y0 + h, x0:x0 + w, :3][::-1]          # rows from the top, as in an image
    grey = 1.0 - (0.2126 * patch[..., 0] + 0.7152 * patch[..., 1] + 0.0722 * patch[..., 2])
    if threshold is not None:
        grey = numpy.where(grey < 1.0 - threshold, 0.0, 1.0)
    if rotate:
        grey = numpy.rot90(grey, k=-1)                   # clockwise: the text runs left to right
    grey = numpy.repeat(numpy.repeat(grey, scale, axis=0), scale, axis=1)
    rows, cols = grey.shape
    data = (numpy.clip(grey, 0.0, 1.0) * 255).astype(numpy.uint8)
    with tempfile.TemporaryDirectory() as d:
        pgm = os.path.join(d, "patch.pgm")
        with open(pgm, "wb") as f:
            f.write(b"P5 %d %d 255\n" % (cols, rows))
            f.write(data.tobytes())
        out = subprocess.run(["tesseract", pgm, "-", "--psm", "11", "tsv"], capture_output=True,
                             text=True, timeout=120, check=True).stdout
    words = []
    for line in out.splitlines()[1:]:
        f = line.split("\t")
        if len(f) < 12 or not f[11].strip():
            continue
        left, top, ww, hh = (int(v) / scale for v in f[6:10])
        cx, cy = left + ww / 2, top + hh / 2             # in the (rotated) patch, from its top
        if rotate:
            x, y = x0 + cy, y0 + cx
        else:
            x, y = x0 + cx, y0 + (h - 1 - cy)
        words.append((f[11].strip(), float(f[10]), x, y))
    return words


def words_text(words):
    """The words of ocr_words() as one string."""
    return " ".join(w for w, _, _, _ in words)


def click(win, x, y, away=None):
    """A left click at (x, y); away: a point to move the mouse to afterwards (no tooltip or
    highlight left in a screenshot)."""
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    ev(win, 'LEFTMOUSE', 'PRESS', x, y)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y)
    yield 1.0
    if away:
        ev(win, 'MOUSEMOVE', 'NOTHING', *away)
        yield 0.5


def open_sidebar_tab(win, area, name):
    """Click the tab `name` of the area's sidebar (Blender 3.4 has no Region.active_panel_category
    to set it): the tabs are drawn top to bottom along the sidebar's right edge, so the test reads
    them with OCR and clicks the word. Returns (found, the tabs read)."""
    area.spaces.active.show_region_ui = True
    yield 0.5
    ui = next(r for r in area.regions if r.type == 'UI')
    path = screenshot(win, "sidebar_tabs.png")
    strip = int(round(22 * bpy.context.preferences.system.ui_scale))
    tabs = ocr_words(load_png(path), ui.x + ui.width - strip, ui.y, strip, ui.height, rotate=True)
    hits = [w for w in tabs if w[0].lower() == name.lower()]
    if not hits:
        return False, words_text(tabs)
    tab = max(hits, key=lambda w: w[1])
    yield from click(win, tab[2], tab[3],
                     away=(area.x + area.width // 3, area.y + area.height // 2))
    return True, words_text(tabs)


def copied_under_mouse(win, x, y, **mods):
    """What Blender copies to the clipboard when C is pressed with the modifiers mods (ctrl=True,
    ...) over (x, y) ("" if nothing): Ctrl+C copies the value of the button under the mouse,
    Ctrl+Alt+C the whole array of an array button, Ctrl+Shift+Alt+C its full data path. Blender
    itself says what is under the mouse, so a test finds a field without assuming pixel
    positions of the layout."""
    wm = bpy.context.window_manager
    wm.clipboard = ""
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    press(win, 'C', x, y, unicode='c', **mods)
    yield 0.05
    return wm.clipboard


def path_under_mouse(win, x, y):
    """The full data path of the button at (x, y) ("Copy Full Data Path"; "" if none, or if
    Blender cannot compute it: the F-Curve sidebar's fields have none)."""
    return (yield from copied_under_mouse(win, x, y, ctrl=True, shift=True, alt=True))


def runs(samples):
    """[(path, first, last)] of consecutive (position, path) samples with the same path."""
    out = []
    for pos, path in samples:
        if out and out[-1][0] == path:
            out[-1][2] = pos
        else:
            out.append([path, pos, pos])
    return out


def scan_under_mouse(win, positions, at, read=path_under_mouse, stop=None):
    """runs() of what read(win, x, y) gives (the data path under the mouse unless told) at
    positions (at(p) is the window point); stop(runs): the scan may end once it says True."""
    samples = []
    for p in positions:
        got = yield from read(win, *at(p))
        samples.append((p, got))
        if stop and stop(runs(samples)):
            break
    return runs(samples)


def region_text(win, area, region, name):
    """Screenshot of the window and the words OCR reads in one region: (path, words)."""
    path = screenshot(win, name)
    return path, ocr_words(load_png(path), region.x, region.y, region.width, region.height)


def view_all(win, area):
    reg = window_region(area)
    with bpy.context.temp_override(window=win, area=area, region=reg):
        bpy.ops.graph.view_all()


def face_in_graph_editor(requirements, curves=None):
    """enforced_face() shown whole in the Graph Editor, with an undo step pushed to come back
    to. A generator (yield from it): returns (window, Graph Editor area)."""
    enforced_face(requirements, curves)
    win, area = graph_area()
    yield 1.0
    view_all(win, area)
    bpy.ops.ed.undo_push(message="scene ready")
    yield 0.5
    return win, area


def grab_key(win, area, frame, value):
    """Click the key at (frame, value) and press G. A generator: returns the key's window
    position, where the transform starts."""
    x, y = key_to_window(area, frame, value)
    ev(win, 'MOUSEMOVE', 'NOTHING', x, y)
    yield 0.2
    ev(win, 'LEFTMOUSE', 'PRESS', x, y)
    ev(win, 'LEFTMOUSE', 'RELEASE', x, y)
    yield 0.4
    ev(win, 'G', 'PRESS', x, y, unicode='g')
    ev(win, 'G', 'RELEASE', x, y)
    yield 0.4
    return x, y


def all_keys(obj):
    out = {}
    for fc in compat.key_fcurves(obj.data.shape_keys):
        n = len(fc.keyframe_points)
        co = array.array("f", bytes(8 * n))
        hl = array.array("f", bytes(8 * n))
        hr = array.array("f", bytes(8 * n))
        fc.keyframe_points.foreach_get("co", co)
        fc.keyframe_points.foreach_get("handle_left", hl)
        fc.keyframe_points.foreach_get("handle_right", hr)
        out[fc.data_path] = (list(co), list(hl), list(hr))
    return out


def describe_difference(a, b):
    """First difference between two all_keys() snapshots, for failure messages."""
    for path in sorted(set(a) | set(b)):
        if path not in a or path not in b:
            return "%s only in one" % path
        for name, x, y in zip(("co", "handle_left", "handle_right"), a[path], b[path]):
            if x != y:
                if len(x) != len(y):
                    return "%s %s: %d vs %d values" % (path, name, len(x), len(y))
                i = next(i for i in range(len(x)) if x[i] != y[i])
                return "%s %s[%d]: %r vs %r (key %d)" % (path, name, i, x[i], y[i], i // 2)
    return "no difference"


def real_violations(s, tol=1e-5):
    """Violations beyond float32 rounding: Blender stores key coordinates as float32, so 0.3
    reads back as 0.30000001 and an exact bound of 0.3 would be 'violated' by 1e-8."""
    out = []
    for v in s.model.check().get("violations", []):
        lo, hi = v.get("allowed", [0, 0])
        m = v.get("measured", 0)
        if m < lo - tol or m > hi + tol:
            out.append(v)
    return out


def run(gen_fn):
    res = Results()
    gen = gen_fn(res)
    deadline = time.monotonic() + float(os.environ.get("MIEN_GUI_TIMEOUT", "240"))

    def step():
        try:
            if time.monotonic() > deadline:
                res.check(False, "finished before the time limit")
                res.finish()
            return next(gen)
        except StopIteration:
            res.finish()
        except Exception:
            traceback.print_exc()
            res.check(False, "test ran without an exception")
            res.finish()
        return None

    bpy.app.timers.register(step, first_interval=1.0)
