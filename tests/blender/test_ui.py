"""Operators read well in F3 search and follow Blender's conventions; the panel is in both
editors' sidebars; the Blender version differences stay in compat.py."""
import os
import re

import bpy

import mien
from mien import ops, ui

ADDON = os.path.dirname(os.path.abspath(mien.__file__))


def mien_operators():
    return [c for c in ops.classes]


def test_operator_names_and_descriptions():
    for c in mien_operators():
        assert re.fullmatch(r"mien\.[a-z_]+", c.bl_idname), c.bl_idname
        assert c.__name__ == "MIEN_OT_" + c.bl_idname.split(".")[1], c.__name__
        words = c.bl_label.split()
        # Title Case labels, short words excepted, no trailing punctuation
        assert all(w[0].isupper() or w in {"from", "to", "of", "the", "a", "in", "on"}
                   for w in words), c.bl_label
        assert not c.bl_label.endswith((".", ":")), c.bl_label
        doc = (c.__doc__ or "").strip()
        assert doc and doc[0].isupper() and not doc.endswith("."), (c.bl_idname, doc)
        # registered: Blender shows the docstring as the tooltip and in F3
        rna = getattr(bpy.ops.mien, c.bl_idname.split(".")[1]).get_rna_type()
        assert rna.name == c.bl_label and rna.description == doc


def test_data_changing_operators_have_undo():
    read_only = {"mien.check", "mien.reload_library", "mien.finish_edit"}
    for c in mien_operators():
        if c.bl_idname in read_only:
            continue
        assert 'UNDO' in c.bl_options, c.bl_idname


def test_operators_reachable_from_menus_for_f3():
    """Blender 3.x's F3 menu search lists operators through the menus holding them."""
    for m in ui.MENUS:
        funcs = getattr(bpy.types, m)._dyn_ui_initialize()
        assert ui._menu_entry in funcs, m
    import inspect
    src = inspect.getsource(ui.MIEN_MT_main.draw)
    for c in mien_operators():
        if 'INTERNAL' in c.bl_options or c.bl_idname in {
                "mien.jump_to_violation", "mien.pose_set", "mien.pose_source"}:
            continue  # internal, or buttons of the panel's rows that carry their row's argument
        assert '"%s"' % c.bl_idname in src, c.bl_idname


def test_panels_in_graph_editor_and_dope_sheet():
    for space, suffix in (("GRAPH_EDITOR", "graph"), ("DOPESHEET_EDITOR", "dopesheet")):
        for name in ("main", "requirements", "policy", "expressions", "local", "conflict", "check"):
            cls = getattr(bpy.types, "MIEN_PT_%s_%s" % (name, suffix))
            assert cls.bl_space_type == space and cls.bl_category == "Mien"


def test_version_differences_only_in_compat():
    """Action.fcurves (gone in 5.0), slots and channelbags (4.4+) are touched in compat.py only."""
    pat = re.compile(r"\.fcurves\b|action_slot|channelbag|\.layers\b|\.strips\b|bpy\.app\.version")
    offenders = []
    for name in sorted(os.listdir(ADDON)):
        if not name.endswith(".py") or name == "compat.py":
            continue
        with open(os.path.join(ADDON, name)) as f:
            for n, line in enumerate(f, 1):
                code = line.split("#")[0]
                if pat.search(code):
                    offenders.append("%s:%d: %s" % (name, n, line.strip()))
    assert offenders == []


def test_scripts_read_shape_key_curves_through_compat():
    """The tests and tools that run inside Blender reach the Key's curves through compat.py too:
    Action.fcurves is gone in 5.0 and shows only the first slot on 4.4-4.5."""
    root = os.path.dirname(os.path.dirname(ADDON))
    pat = re.compile(r"\baction\.fcurves\b")
    offenders = []
    for top in ("tests", "native/tools", "tools", "examples"):
        for folder, _dirs, files in os.walk(os.path.join(root, top)):
            for name in sorted(files):
                if not name.endswith((".py", ".sh")):
                    continue
                path = os.path.join(folder, name)
                with open(path, encoding="utf-8") as f:
                    for n, line in enumerate(f, 1):
                        if pat.search(line.split("#")[0]):
                            offenders.append("%s:%d: %s" % (os.path.relpath(path, root), n, line.strip()))
    assert offenders == []
