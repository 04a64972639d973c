#!/usr/bin/env bash
# Benchmark of mien-check (issue 5): one real capture as .csv (goal < 0.3 s) and as .blend
# (goal < 2 s including Blender's start), and the same take concatenated 10 times (linearity).
#
#   native/tools/bench_mien_check.sh [MIEN_CHECK] [RUNS]
#
# MIEN_CHECK defaults to mien-check on PATH; RUNS (default 5) runs per case, the median and the
# minimum wall time are printed, with user+sys CPU time. The capture's .blend is timed with
# mien-check's short Blender start (the default) and with a usual one (MIEN_BLENDER_FULL_START=1). Needs python3 and, for the .blend
# cases, Blender ($MIEN_BLENDER or blender). Data: $MIEN_SHARED_DIR (default: ../shared beside
# the source tree), requirements: examples/requirements/livelinkface-take.toml.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
source_dir="${MIEN_SOURCE_DIR:-$(cd "$here/../.." && pwd)}"
shared="${MIEN_SHARED_DIR:-$source_dir/../shared}"
check="${1:-mien-check}"
runs="${2:-5}"
blender="${MIEN_BLENDER:-blender}"
reqs="$source_dir/examples/requirements/livelinkface-take.toml"
data="$shared/data/livelinkface"
[ -f "$reqs" ] || { echo "bench: no requirements at $reqs" >&2; exit 2; }
[ -f "$data/facial.csv" ] || { echo "bench: no captures in $data" >&2; exit 2; }
command -v "$check" >/dev/null || { echo "bench: cannot run $check" >&2; exit 2; }

tmp="$(mktemp -d "${TMPDIR:-/tmp}/mien-check-bench-XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

# The take concatenated 10 times: timecodes shifted by the take's length plus one sample.
python3 - "$data/facial.csv" "$tmp/facial_x10.csv" <<'EOF'
import sys
src, dst = sys.argv[1], sys.argv[2]
lines = open(src, encoding="utf-8").read().splitlines()
header, rows = lines[0], [l for l in lines[1:] if l.strip()]
def secs(tc):
    h, m, s, f = tc.split(":")
    return int(h) * 3600 + int(m) * 60 + int(s) + float(f) / 60
def tc(t):
    h = int(t // 3600); t -= h * 3600
    m = int(t // 60); t -= m * 60
    s = int(t); f = (t - s) * 60
    if f >= 59.9995: s, f = s + 1, 0.0   # keep FF below 60 after rounding
    return "%02d:%02d:%02d:%06.3f" % (h, m, s, f)
t0 = secs(rows[0].split(",", 1)[0]); t1 = secs(rows[-1].split(",", 1)[0])
span = t1 - t0 + 1 / 30
with open(dst, "w", encoding="utf-8") as out:
    out.write(header + "\n")
    for k in range(10):
        for r in rows:
            code, rest = r.split(",", 1)
            out.write(tc(secs(code) + k * span) + "," + rest + "\n")
EOF

have_blender=0
if command -v "$blender" >/dev/null; then
  have_blender=1
  # The .blend concatenated 10 times: every F-curve's keys repeated, shifted by the take's length.
  cat > "$tmp/x10.py" <<'EOF'
import array, sys, bpy
src, dst, addon = sys.argv[sys.argv.index("--") + 1:][:3]
sys.path.insert(0, addon)
import compat  # the add-on's: the Key's curves through its slot on every Blender version
bpy.ops.wm.open_mainfile(filepath=src, load_ui=False, use_scripts=False)
for fc in compat.key_fcurves(bpy.data.objects["LLF_Face"].data.shape_keys):
    n = len(fc.keyframe_points)
    co = array.array("f", bytes(8 * n)); fc.keyframe_points.foreach_get("co", co)
    span = co[2 * (n - 1)] - co[0] + 1
    out = array.array("f")
    for k in range(10):
        for i in range(n):
            out.append(co[2 * i] + k * span); out.append(co[2 * i + 1])
    fc.keyframe_points.add(9 * n)
    fc.keyframe_points.foreach_set("co", out)
    interp = array.array("i", [1]) * (10 * n)
    fc.keyframe_points.foreach_set("interpolation", interp)
    fc.update()
bpy.ops.wm.save_as_mainfile(filepath=dst, compress=False)
EOF
  "$blender" -b --factory-startup --python-exit-code 1 --python "$tmp/x10.py" -- \
    "$data/facial_30fps.blend" "$tmp/facial_x10.blend" "$source_dir/addon/mien" >"$tmp/x10.log" 2>&1 \
    || { echo "bench: making the 10x .blend failed:"; tail -5 "$tmp/x10.log"; exit 2; }
  # The take as an animator's curves: Bezier keys with AUTO handles (checked between keys).
  MIEN_SHARED_DIR="$shared" "$blender" -b --factory-startup --python-exit-code 1 \
    --python "$source_dir/tests/check/make_scene.py" -- bezier_take "$tmp/facial_bezier.blend" >"$tmp/bezier.log" 2>&1 \
    || { echo "bench: making the Bezier .blend failed:"; tail -5 "$tmp/bezier.log"; exit 2; }
fi

bench() {  # label input...   ($BENCH_ENV: NAME=value added to mien-check's environment)
  local label="$1"; shift
  python3 - "$runs" "$check" "$reqs" "$label" "$@" <<'EOF'
import os, resource, statistics, subprocess, sys, time
runs, check, reqs, label, inputs = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5:]
env = dict(os.environ)
if os.environ.get("BENCH_ENV"):
    name, value = os.environ["BENCH_ENV"].split("=", 1)
    env[name] = value
walls, cpus, rc = [], [], None
for _ in range(runs):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    p = subprocess.run([check, *inputs, "--requirements", reqs], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                       env=env)
    walls.append(time.perf_counter() - t)
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpus.append(after.ru_utime - before.ru_utime + after.ru_stime - before.ru_stime)
    rc = p.returncode
    if rc not in (0, 1):
        sys.exit("bench: %s failed (exit %d): %s" % (label, rc, p.stderr.decode()))
print("%-34s median %6.3f s  min %6.3f s  cpu %6.3f s  (exit %d, %d runs)"
      % (label, statistics.median(walls), min(walls), statistics.median(cpus), rc, runs))
EOF
}

echo "mien-check benchmark: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
bench "facial.csv (1913 rows)" "$data/facial.csv"
bench "facial x10 .csv (19130 rows)" "$tmp/facial_x10.csv"
if [ "$have_blender" = 1 ]; then
  bench "facial_30fps.blend" "$data/facial_30fps.blend"
  BENCH_ENV=MIEN_BLENDER_FULL_START=1 bench "facial_30fps.blend, full start" "$data/facial_30fps.blend"
  bench "facial x10 .blend" "$tmp/facial_x10.blend"
  bench "facial Bezier .blend" "$tmp/facial_bezier.blend"
  python3 - "$blender" "$runs" <<'EOF'
import os, statistics, subprocess, sys, time
walls, cpus = [], []
for _ in range(int(sys.argv[2])):
    t = time.perf_counter()
    p = subprocess.Popen([sys.argv[1], "-b", "--factory-startup", "-noaudio", "--python-expr", "pass"],
                         stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    _, _, ru = os.wait4(p.pid, 0)
    walls.append(time.perf_counter() - t)
    cpus.append(ru.ru_utime + ru.ru_stime)
print("%-34s median %6.3f s  min %6.3f s  cpu %6.3f s" % ("blender start+quit alone (full)", statistics.median(walls),
                                                          min(walls), statistics.median(cpus)))
EOF
else
  echo "no Blender ($blender): .blend cases not run"
fi
echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)"
