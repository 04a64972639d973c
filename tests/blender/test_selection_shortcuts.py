"""The add-on preference that gives Ctrl+C and Ctrl+V to Mien: off, Mien's copy and paste are
Ctrl+Alt+C and Ctrl+Alt+V and plain Ctrl+C / Ctrl+V stay Blender's; on, they are Mien's; off
again, Blender's once more. The add-on keymap is inspected (background Blender fills only that)."""
import bpy

from mien import selection_ops


def _mien_items():
    """{(editor, operator): (key, ctrl, alt)} of Mien's copy and paste in the add-on keymap."""
    out = {}
    for km in bpy.context.window_manager.keyconfigs.addon.keymaps:
        for kmi in km.keymap_items:
            if kmi.idname in {"mien.copy_keys", "mien.paste_keys"}:
                assert (km.name, kmi.idname) not in out, "registered twice"
                out[(km.name, kmi.idname)] = (kmi.type, kmi.ctrl, kmi.alt)
    return out


def _expect(ctrl_only):
    want = {}
    for editor, _space in selection_ops.EDITORS:
        want[(editor, "mien.copy_keys")] = ('C', True, not ctrl_only)
        want[(editor, "mien.paste_keys")] = ('V', True, not ctrl_only)
    assert _mien_items() == want


def test_ctrl_c_is_blenders_unless_the_preference_gives_it_to_mien():
    addons = bpy.context.preferences.addons
    entry = addons.get(selection_ops.__package__) or addons.new()
    entry.module = selection_ops.__package__
    try:
        prefs = entry.preferences
        assert prefs is not None and prefs.own_copy_paste is False
        selection_ops.register_keymaps()
        _expect(ctrl_only=False)
        prefs.own_copy_paste = True  # its update re-registers the keymap
        _expect(ctrl_only=True)
        prefs.own_copy_paste = False
        _expect(ctrl_only=False)
    finally:
        addons.remove(entry)
        selection_ops.register_keymaps()
    _expect(ctrl_only=False)
