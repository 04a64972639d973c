"""What the Mien panel shows when libmien cannot be used, read from the screen (real window).

Blender starts with MIEN_LIBRARY pointing at a file that does not exist (and the add-on's own
lib/ folder is empty in the source tree), so register() cannot load the engine, as for a user
who installed the add-on without its library. The test opens the Mien tab of the Graph Editor's
sidebar with the mouse and reads the panel with OCR (tesseract) from a screenshot:
A. missing library: the panel says the engine is not loaded, names the path tried, says how to
   fix it (MIEN_LIBRARY, the lib/ folder) and offers Reload Library;
B. a library of the wrong ABI version, loaded with the panel's Reload Library button: the panel
   names the version found and the one needed;
C. the real library, Reload Library again: the message is gone and the panel shows Live
   Enforcement.
"""
import os
import subprocess
import sys

REAL_LIBRARY = os.environ.get("MIEN_LIBRARY", "")
os.environ["MIEN_LIBRARY"] = "/nonexistent/libmien.so"  # before the add-on registers (common)

import bpy  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import common  # noqa: E402
from common import engine, ev, press, region_text, words_text  # noqa: E402


def has_all(text, needles):
    low = text.lower()
    return [n for n in needles if n.lower() not in low]


def find_button(words):
    """The Reload Mien Library button: its three words in a row (the message above it also
    says "press Reload Library")."""
    for i in range(len(words) - 2):
        if [w[0].lower() for w in words[i:i + 3]] == ["reload", "mien", "library"]:
            return words[i + 1]
    return None


def fake_library(folder):
    """A shared library that is not this add-on's libmien: its ABI version is 999."""
    os.makedirs(folder, exist_ok=True)
    src = os.path.join(folder, "fake_abi.c")
    with open(src, "w") as f:
        f.write("unsigned mien_abi_version(void) { return 999; }\n")
    so = os.path.join(folder, "libmien.so")
    subprocess.run(["cc", "-shared", "-fPIC", "-o", so, src], check=True)
    return so


def click(win, area, x, y, away=True):
    away = (area.x + area.width // 3, area.y + area.height // 2) if away else None
    yield from common.click(win, x, y, away)


def scenario(res):
    res.check(not engine.available(), "the add-on registered without its engine")
    res.check("/nonexistent/libmien.so (no such file)" in engine.load_error(),
              "the load error names the missing file (%s)" % engine.load_error())
    win, area = common.graph_area()
    yield 1.0
    ui = next(r for r in area.regions if r.type == 'UI')
    found, tabs = yield from common.open_sidebar_tab(win, area, "Mien")
    res.check(found, "the sidebar has a Mien tab, clicked (tabs read: %s)" % tabs)
    if not found:
        return

    # ---- A. missing library
    _, words = region_text(win, area, ui, "library_missing_panel.png")
    text = words_text(words)
    print("panel A:", text, flush=True)
    # OCR often drops or misreads a "/" of a path, so the words are checked, not the paths
    missing = has_all(text, ["engine", "not loaded", "nonexistent", "no such file", "Fix",
                             "MIEN_LIBRARY", "add-on's lib", "folder", "Reload Mien Library"])
    res.check(not missing, "A: the panel says what is wrong and how to fix it (missing %s in %r)"
              % (missing, text))
    res.check("..." not in text, "A: no line of the message is clipped (%r)" % text)

    # ---- B. a library of the wrong version, through the panel's Reload button
    os.environ["MIEN_LIBRARY"] = fake_library(os.path.join(os.environ.get("TMPDIR", "/tmp"),
                                                           "mien-fake-abi"))
    button = find_button(words)
    res.check(button is not None, "A: the Reload Library button was found on the screen")
    if button is None:
        return
    yield from click(win, area, button[2], button[3], away=False)
    # the refused Reload reports its error in a popup at the mouse (it would cover the panel):
    # read it, then close it with Esc as a user would
    path = common.screenshot(win, "library_reload_report.png")
    bx, by = int(button[2]), int(button[3])
    # the popup runs across whatever lies under it (the Graph Editor's scale numbers): read just
    # the popup, found by its background colour, wherever Blender put it
    shot = common.load_png(path)
    rect = common.popup_rect(shot)
    res.check(rect is not None, "B: a popup is on the screen after Reload Library")
    if rect is None:
        return
    # tesseract misreads a word or two of this small text at one enlargement and not at another:
    # a phrase counts as shown when one of the readings has it
    readings = [words_text(common.ocr_words(shot, *rect, scale=scale)) for scale in (3, 4, 5)]
    for popup in readings:
        print("popup B:", popup, flush=True)
    # "not be loaded", not "could not ...": on some paths tesseract misreads "could" at every
    # enlargement, the words that say what failed are read reliably
    missing = [n for n in ["Report: Error", "not be loaded", "ABI version 999",
                           "says how to fix it"]
               if all(has_all(popup, [n]) for popup in readings)]
    res.check(not missing, "B: Reload Library reports the error at the mouse (missing %s in %r)"
              % (missing, readings))
    press(win, 'ESC', bx, by)
    yield 0.5
    ev(win, 'MOUSEMOVE', 'NOTHING', area.x + area.width // 3, area.y + area.height // 2)
    yield 0.5
    res.check(not engine.available(), "B: the wrong library was refused")
    _, words = region_text(win, area, ui, "library_wrong_abi_panel.png")
    text = words_text(words)
    print("panel B:", text, flush=True)
    missing = has_all(text, ["not loaded", "mien-fake-abi", "ABI version 999",
                             "needs %d" % engine.ABI_VERSION, "same build", "Reload Mien Library"])
    res.check(not missing, "B: the panel names the version found and the one needed (missing %s "
              "in %r)" % (missing, text))
    res.check("..." not in text, "B: no line of the message is clipped (%r)" % text)

    # ---- C. the real library
    os.environ["MIEN_LIBRARY"] = REAL_LIBRARY
    button = find_button(words)
    res.check(button is not None, "B: the Reload Library button is still there")
    if button is None:
        return
    yield from click(win, area, button[2], button[3])
    res.check(engine.available(), "C: Reload Library loaded the real engine (%s)" % engine.load_error())
    _, words = region_text(win, area, ui, "library_loaded_panel.png")
    text = words_text(words)
    print("panel C:", text, flush=True)
    res.check("not loaded" not in text.lower() and not has_all(text, ["Live Enforcement"]),
              "C: the message is gone and the panel shows Live Enforcement (%r)" % text)
    res.check(not has_all(text, ["Select a mesh with shape keys", "Local Window", "Window 24"])
              and "..." not in text, "C: no label of the panel is clipped (%r)" % text)


common.run(scenario)
