#!/usr/bin/env bash
# Benchmark of mien-check: one real capture as .csv (goal < 0.3 s) and as .blend (goal < 2 s
# including Blender's start), and synthetic takes of 1x, 10x and 100x the real one (the take
# concatenated, timecodes shifted) for throughput (MB of CSV per second) and peak memory
# (bytes of resident memory per key).
#
#   native/tools/bench_mien_check.sh [MIEN_CHECK] [RUNS] [OLD_MIEN_CHECK]
#
# MIEN_CHECK defaults to mien-check on PATH; RUNS (default 5) runs per case, the median and the
# minimum wall time are printed, with user+sys CPU time and the peak resident memory. With
# OLD_MIEN_CHECK the .csv cases run the two binaries alternately (old, new, old, new, ...) in
# one series, so that the machine's drift hits both alike. $MIEN_BENCH_SIZES (default "1 10")
# lists the synthetic sizes; add 100 where the machine has the memory for the old binary
# (checked on the engine's model, about 0.5 KB per key: 100x is 10 M keys, 5 GB; on columns
# about 6 B per key). The capture's .blend is timed with mien-check's short Blender
# start (the default) and with a usual one (MIEN_BLENDER_FULL_START=1). Needs python3, GNU time
# (/usr/bin/time, for the peak memory) and, for the .blend cases, Blender ($MIEN_BLENDER or
# blender); MIEN_BENCH_NO_BLEND=1 leaves them out.
# Data: $MIEN_SHARED_DIR (default: ../shared beside the source tree), requirements:
# examples/requirements/livelinkface-take.toml.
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
[ -x /usr/bin/time ] || { echo "bench: GNU time (/usr/bin/time, Debian package time) is needed for the peak memory" >&2; exit 2; }

tmp="$(mktemp -d "${TMPDIR:-/tmp}/mien-check-bench-XXXXXX")"
trap 'rm -rf "$tmp"' EXIT

old="${3:-}"
sizes="${MIEN_BENCH_SIZES:-1 10}"
# The take concatenated N times: timecodes shifted by the take's length plus one sample.
for n in $sizes; do
python3 - "$data/facial.csv" "$tmp/facial_x$n.csv" "$n" <<'EOF'
import sys
src, dst, times = sys.argv[1], sys.argv[2], int(sys.argv[3])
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
    for k in range(times):
        for r in rows:
            code, rest = r.split(",", 1)
            out.write(tc(secs(code) + k * span) + "," + rest + "\n")
EOF
done

have_blender=0
if [ -z "${MIEN_BENCH_NO_BLEND:-}" ] && command -v "$blender" >/dev/null; then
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

# .csv takes: wall, CPU, peak memory per key and throughput; old and new alternately.
csv_bench() {  # label input keys
  python3 - "$runs" "$reqs" "$1" "$2" "$3" "$check" $old <<'EOF'
import os, statistics, subprocess, sys, tempfile, time
runs, reqs, label, path, keys = int(sys.argv[1]), sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
binaries = sys.argv[6:]
names = ["new", "old"][:len(binaries)]
size = os.path.getsize(path)
stats = {n: ([], [], []) for n in names}
for _ in range(runs):
    for name, binary in zip(names[::-1], binaries[::-1]):  # the old one first in each pair
        t = time.perf_counter()
        p = subprocess.Popen([binary, path, "--requirements", reqs], stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        err = p.stderr.read().decode(errors="replace")
        _, status, ru = os.wait4(p.pid, 0)
        wall = time.perf_counter() - t
        rc = os.waitstatus_to_exitcode(status)
        if rc not in (0, 1):
            sys.exit("bench: %s (%s) failed (exit %d): %s" % (label, name, rc, err))
        stats[name][0].append(wall)
        stats[name][1].append(ru.ru_utime + ru.ru_stime)
# The peak of a process forked from this Python starts at Python's own resident size (a fork
# shares its pages, and exec keeps the larger high-water mark), so it is read by GNU time, a
# small process between the two, in one more run of each binary.
for name, binary in zip(names, binaries):
    with tempfile.NamedTemporaryFile("r") as out:
        subprocess.run(["/usr/bin/time", "-f", "%M", "-o", out.name, binary, path, "--requirements", reqs],
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        stats[name][2].append(int(out.read().split()[-1]) * 1024)
for name in names:
    walls, cpus, rss = stats[name]
    med = statistics.median(walls)
    print("%-30s %-3s median %7.3f s  min %7.3f s  cpu %7.3f s  %6.1f MB/s  peak %7.0f MB  %5.0f B/key  (%d runs)"
          % (label, name, med, min(walls), statistics.median(cpus), size / 1e6 / med, max(rss) / 1e6,
             max(rss) / keys, runs))
EOF
}

echo "mien-check benchmark: $(lscpu | sed -n 's/^Model name: *//p' | head -1), $(nproc) cores, load average $(cut -d' ' -f1-3 /proc/loadavg)"
csv_bench "facial.csv (1913 rows)" "$data/facial.csv" $((52 * 1913))
for n in $sizes; do
  csv_bench "facial x$n .csv ($((1913 * n)) rows)" "$tmp/facial_x$n.csv" $((52 * 1913 * n))
done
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
