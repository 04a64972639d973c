"""The layout docs/design.md describes holds: every path it names exists, and the add-on's
modules stay small (no file over 500 lines, no function over 80) unless design.md names the
file and says why."""
import ast
import os
import re

SOURCE = os.environ.get("MIEN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
DESIGN = os.path.join(SOURCE, "docs", "design.md")
ADDON = os.path.join(SOURCE, "addon", "mien")


def design_text():
    with open(DESIGN, encoding="utf-8") as f:
        return f.read()


def test_every_path_the_design_names_exists():
    text = design_text()
    named = set(re.findall(r"`([\w./-]+/[\w./-]*|[\w-]+\.(?:py|cpp|hpp|h|md|sh|cmake|toml|js))`", text))
    named |= {p for p in re.findall(r"\]\(([^)#\s]+)", text) if not p.startswith("http")}
    roots = [SOURCE, os.path.join(SOURCE, "docs"), os.path.join(SOURCE, "native", "src"), ADDON,
             os.path.join(SOURCE, "native", "tools"), os.path.join(SOURCE, "native", "include", "mien")]
    missing = [p for p in sorted(named)
               if not any(os.path.exists(os.path.normpath(os.path.join(r, p))) for r in roots)]
    assert named and not missing, missing


def test_modules_and_functions_stay_small_unless_the_design_says_why():
    text = design_text()
    too_long = []
    for name in sorted(os.listdir(ADDON)):
        if not name.endswith(".py"):
            continue
        with open(os.path.join(ADDON, name), encoding="utf-8") as f:
            source = f.read()
        lines = source.count("\n")
        if lines > 500 and name not in text:
            too_long.append("%s: %d lines" % (name, lines))
        for node in ast.walk(ast.parse(source)):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
                length = node.end_lineno - node.lineno + 1
                if length > 80 and "%s.%s" % (name[:-3], node.name) not in text:
                    too_long.append("%s: %s, %d lines" % (name, node.name, length))
    assert not too_long, too_long
