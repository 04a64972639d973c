"""bl_info (read by Blender 3.4-4.1), blender_manifest.toml (read by 4.2+) and CMake's
PROJECT_VERSION (the zips' names, MIEN_VERSION in the library) carry one version."""
import ast
import os
import tomllib

SOURCE = os.environ.get("MIEN_SOURCE_DIR") or os.path.dirname(os.path.dirname(
    os.path.dirname(os.path.abspath(__file__))))
ADDON = os.path.join(SOURCE, "addon", "mien")


def bl_info_version():
    """bl_info["version"] from __init__.py, read without importing it (it imports bpy)."""
    with open(os.path.join(ADDON, "__init__.py"), encoding="utf-8") as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and any(getattr(t, "id", "") == "bl_info" for t in node.targets):
            info = ast.literal_eval(node.value)
            return ".".join(str(n) for n in info["version"])
    raise AssertionError("addon/mien/__init__.py has no bl_info")


def manifest():
    with open(os.path.join(ADDON, "blender_manifest.toml"), "rb") as f:
        return tomllib.load(f)


def test_bl_info_and_manifest_agree():
    assert bl_info_version() == manifest()["version"]


def test_manifest_matches_project_version():
    project = os.environ.get("MIEN_PROJECT_VERSION")
    assert project, "MIEN_PROJECT_VERSION is not set: run this through ctest (tests/addon/)"
    assert manifest()["version"] == project
    assert bl_info_version() == project
