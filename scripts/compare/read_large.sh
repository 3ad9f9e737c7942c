#!/usr/bin/env bash
# Large files, side by side: Quarry's readers against ezdxf (DXF), laspy (LAS, LAZ
# through lazrs), PDAL (LAS, when its command is installed) and numpy (text points),
# on files generated here (never committed):
#   big.dxf    ~DXF_MB of 3DFACE triangles of a benched pit (UTM coordinates)
#   mid.dxf    157,000 3DFACE triangles (the size of the ezdxf figure in issue 7)
#   big.xyz    POINTS lines `x y z`
#   big.las    POINTS points, LAS 1.2 point format 3 (laspy)
#   big.laz    the same, LAZ (laspy + lazrs)
#
#   scripts/compare/read_large.sh
#
# Env: RUNS (default 3; the peers on big.dxf run once, they take minutes), DXF_MB (200),
# POINTS (10000000), WORK (scratch folder, default a fresh mktemp -d), PYTHON (python3),
# KEEP=1 (keep the generated files), ONLY (a regular expression: time only the lines whose
# label matches, e.g. ONLY=big.dxf). Peers are pip-installed into $WORK/venv.
#
# Each run is a fresh process under /usr/bin/time: wall seconds and peak resident
# memory (maximum RSS) of the whole process, file bytes included. Quarry's line also
# gives the size of what it read (vertices x 24 + triangles x 12 bytes). Medians of RUNS.
set -euo pipefail

ROOT=$(cd "$(dirname "$0")/../.." && pwd)
RUNS=${RUNS:-3}
DXF_MB=${DXF_MB:-200}
POINTS=${POINTS:-10000000}
WORK=${WORK:-$(mktemp -d)}
PYTHON=${PYTHON:-python3}
mkdir -p "$WORK"
cd "$WORK"

echo "# machine: $(nproc) cores, $(uname -sr); load before: $(cut -d' ' -f1-3 /proc/loadavg)"
(cd "$ROOT" && cargo build --release -p quarry-core --example read --quiet)
READ="$ROOT/target/release/examples/read"

if [[ ! -x venv/bin/python ]]; then
  "$PYTHON" -m venv venv
  venv/bin/pip install --quiet ezdxf laspy lazrs numpy
fi
PY=venv/bin/python

# ---------------------------------------------------------------- generate
"$PY" - "$DXF_MB" "$POINTS" <<'EOF'
import math, os, sys
import numpy as np
import laspy

dxf_mb, points = float(sys.argv[1]), int(sys.argv[2])

def pit(n):
    """An n x n grid of a benched pit on UTM coordinates: x, y, z arrays."""
    g = np.linspace(-600.0, 600.0, n)
    x, y = np.meshgrid(g, g)
    r = np.hypot(x, y)
    z = np.clip(np.floor((r - 100.0) / 40.0) * 10.0, -60.0, 0.0) + 0.01 * np.sin(x * 0.37) * np.cos(y * 0.21)
    return x + 478000.0, y + 6771700.0, z + 300.0

def write_dxf(path, faces_wanted):
    n = int(math.sqrt(faces_wanted / 2)) + 1
    x, y, z = pit(n)
    with open(path, "w") as f:
        f.write("0\nSECTION\n2\nENTITIES\n")
        count = 0
        for j in range(n - 1):
            rows = []
            for i in range(n - 1):
                a = (x[j, i], y[j, i], z[j, i]); b = (x[j, i + 1], y[j, i + 1], z[j, i + 1])
                c = (x[j + 1, i + 1], y[j + 1, i + 1], z[j + 1, i + 1]); d = (x[j + 1, i], y[j + 1, i], z[j + 1, i])
                for t in ((a, b, c), (a, c, d)):
                    p = t + (t[2],)
                    rows.append("0\n3DFACE\n8\npit\n" + "".join(
                        f"1{k}\n{q[0]:.4f}\n2{k}\n{q[1]:.4f}\n3{k}\n{q[2]:.4f}\n" for k, q in enumerate(p)))
                    count += 1
            f.write("".join(rows))
            if count >= faces_wanted:
                break
        f.write("0\nENDSEC\n0\nEOF\n")
    return count

if not os.path.exists("big.dxf"):
    # A 3DFACE record of 4 corners is about 187 bytes here (mid.dxf: 29.3 MB, 156,800).
    print("big.dxf:", write_dxf("big.dxf", int(dxf_mb * 1e6 / 187)), "faces", file=sys.stderr)
if not os.path.exists("mid.dxf"):
    print("mid.dxf:", write_dxf("mid.dxf", 157000), "faces", file=sys.stderr)
n = int(math.sqrt(points)) + 1
if not os.path.exists("big.xyz") or not os.path.exists("big.las"):
    x, y, z = (a.ravel()[:points] for a in pit(n))
    x = x + (np.arange(points) % 7) * 0.013  # not a perfect grid
    if not os.path.exists("big.xyz"):
        with open("big.xyz", "w") as f:
            for k in range(0, points, 1_000_000):
                s = slice(k, k + 1_000_000)
                f.write("".join(f"{a:.3f} {b:.3f} {c:.3f}\n" for a, b, c in zip(x[s], y[s], z[s])))
    header = laspy.LasHeader(point_format=3, version="1.2")
    header.scales = [0.001, 0.001, 0.001]
    header.offsets = [478000.0, 6771700.0, 0.0]
    las = laspy.LasData(header)
    las.x, las.y, las.z = x, y, z
    las.classification = np.where(np.arange(points) % 3 == 0, 2, 1).astype(np.uint8)
    las.write("big.las")
    las.write("big.laz")
EOF
ls -l big.dxf mid.dxf big.xyz big.las big.laz | awk '{printf "# %s %.1f MB\n", $9, $5/1e6}'

# ---------------------------------------------------------------- time
median() { sort -n | awk '{a[NR]=$1} END {print (NR%2) ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2}'; }

# run LABEL RUNS FILE_MB CMD...: median wall seconds and peak RSS (MB) of RUNS runs.
run() {
  local label=$1 runs=$2 mb=$3; shift 3
  local t m
  [[ -z "${ONLY:-}" || "$label" =~ $ONLY ]] || return 0
  : > times; : > mems
  for _ in $(seq "$runs"); do
    /usr/bin/time -f "%e %M" -o tm "$@" > out 2>/dev/null || { echo "$label: failed"; return; }
    read -r t m < tm
    echo "$t" >> times; echo "$m" >> mems
  done
  t=$(median < times); m=$(median < mems)
  printf "%-34s %8.1f MB %9.2f s %8.1f MB/s %9.0f MB peak  %s\n" "$label" "$mb" "$t" \
    "$(echo "$mb / $t" | bc -l)" "$(echo "$m / 1024" | bc -l)" "$(head -c 200 out | tr '\n' ' ')"
}

size() { echo "$(stat -c%s "$1") / 1000000" | bc -l; }

echo "# tool and file, input size, median time, throughput, peak RSS, output"
run "quarry read mid.dxf" "$RUNS" "$(size mid.dxf)" "$READ" mid.dxf
run "ezdxf readfile mid.dxf" "$RUNS" "$(size mid.dxf)" "$PY" -c \
  "import ezdxf,sys; d=ezdxf.readfile('mid.dxf'); print(sum(1 for e in d.modelspace() if e.dxftype()=='3DFACE'), '3DFACE')"
run "quarry read big.dxf" "$RUNS" "$(size big.dxf)" "$READ" big.dxf
run "ezdxf readfile big.dxf" 1 "$(size big.dxf)" "$PY" -c \
  "import ezdxf,sys; d=ezdxf.readfile('big.dxf'); print(sum(1 for e in d.modelspace() if e.dxftype()=='3DFACE'), '3DFACE')"
run "quarry read big.xyz" "$RUNS" "$(size big.xyz)" "$READ" big.xyz
run "numpy loadtxt big.xyz" 1 "$(size big.xyz)" "$PY" -c \
  "import numpy as np; a=np.loadtxt('big.xyz'); print(a.shape)"
run "numpy fromfile big.xyz" "$RUNS" "$(size big.xyz)" "$PY" -c \
  "import numpy as np; a=np.fromfile('big.xyz', sep=' ').reshape(-1,3); print(a.shape)"
run "quarry read big.las" "$RUNS" "$(size big.las)" "$READ" big.las
run "laspy read big.las (x y z)" "$RUNS" "$(size big.las)" "$PY" -c \
  "import laspy,numpy as np; l=laspy.read('big.las'); p=np.vstack((l.x,l.y,l.z)); print(p.shape)"
run "quarry read big.las --ground" "$RUNS" "$(size big.las)" "$READ" --ground big.las
run "quarry read big.laz" "$RUNS" "$(size big.laz)" "$READ" big.laz
run "laspy+lazrs read big.laz (x y z)" "$RUNS" "$(size big.laz)" "$PY" -c \
  "import laspy,numpy as np; l=laspy.read('big.laz'); p=np.vstack((l.x,l.y,l.z)); print(p.shape)"
if command -v pdal > /dev/null; then
  run "pdal info --summary big.las" "$RUNS" "$(size big.las)" pdal info --summary big.las
  run "pdal translate big.las (text)" 1 "$(size big.las)" pdal translate big.las big-pdal.txt
else
  echo "# pdal: not installed (apt-get install pdal), skipped"
fi
echo "# load after: $(cut -d' ' -f1-3 /proc/loadavg)"
[[ -n "${KEEP:-}" ]] || rm -f big.dxf mid.dxf big.xyz big.las big.laz big-pdal.txt
