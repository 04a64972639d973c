"""One of the add-on's modules that need no bpy (addon/mien/NAME.py), loaded by its path outside
Blender, without the package (whose __init__ imports bpy)."""
import importlib.util
import os

SOURCE = os.environ.get("MIEN_SOURCE_DIR") or os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))


def load(name):
    spec = importlib.util.spec_from_file_location(name, os.path.join(SOURCE, "addon", "mien", name + ".py"))
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
