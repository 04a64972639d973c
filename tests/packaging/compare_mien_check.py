#!/usr/bin/env python3
"""mien-check.exe under wine gives the same verdict, summary and JSON report as mien-check on
Linux, on a real take.

    compare_mien_check.py --linux MIEN_CHECK --windows MIEN_CHECK_EXE --wine WINE64 -- ARGS...

Both run in the current folder with the same (relative) ARGS; each writes its JSON report
with --json. Exit status 0 when exit code, printed summary and report are identical, 1 with
the first difference otherwise.
"""
import argparse
import difflib
import json
import os
import subprocess
import sys
import tempfile


def run(command, report):
    p = subprocess.run(command + ["--json", report], capture_output=True, text=True, timeout=600)
    with open(report, encoding="utf-8") as f:
        data = json.load(f)
    # Windows ends printed lines with CR LF.
    return p.returncode, p.stdout.replace("\r\n", "\n"), data, p.stderr


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--linux", required=True)
    parser.add_argument("--windows", required=True)
    parser.add_argument("--wine", required=True)
    parser.add_argument("args", nargs="+")
    a = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mien-check-compare-", dir=os.getcwd()) as tmp:
        # Relative to the current folder, which wine sees as the same folder on drive Z:.
        rel = os.path.relpath(tmp)
        linux = run([a.linux] + a.args, os.path.join(rel, "linux.json"))
        windows = run([a.wine, a.windows] + a.args, os.path.join(rel, "windows.json"))
    print("linux: exit %d, windows: exit %d" % (linux[0], windows[0]))
    print(linux[1].splitlines()[0] if linux[1] else "(linux printed nothing)")
    failed = False
    if linux[0] != windows[0]:
        print("FAIL exit codes differ: linux %d, windows %d\n%s" % (linux[0], windows[0], windows[3]))
        failed = True
    if linux[1] != windows[1]:
        diff = difflib.unified_diff(linux[1].splitlines(), windows[1].splitlines(), "linux", "windows",
                                    lineterm="", n=1)
        print("FAIL the printed summaries differ:\n" + "\n".join(list(diff)[:40]))
        failed = True
    if linux[2] != windows[2]:
        diff = difflib.unified_diff(json.dumps(linux[2], indent=1).splitlines(),
                                    json.dumps(windows[2], indent=1).splitlines(), "linux", "windows",
                                    lineterm="", n=1)
        print("FAIL the JSON reports differ:\n" + "\n".join(list(diff)[:40]))
        failed = True
    if not failed:
        print("same exit code, summary and JSON report")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
