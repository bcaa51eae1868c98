#!/usr/bin/env bash
# The fixed beam's midspan deflection u_y(3, 0.5) in bbm's FEM and in FreeFem++: the reference,
# the cheapest configurations to 1e-4 and 1e-6 relative, and their times (bench/freefem/README.md).
#
# Usage: bench/freefem/run.sh [reference|sweep|bbm-sweep|inprocess|pairs|startup|all]
#   reference  FreeFem P4 on corner-graded meshes, N = 16..44, and a three-level extrapolation
#   sweep      FreeFem P2-P4, uniform and graded (Q = 2, 3, 4), N = 1..12: relative error, CPU time
#   bbm-sweep  bbm Q2-Q4: single uniform levels and Kelly-adaptive studies, relative error, wall
#   inprocess  the chosen configurations, each solved REPS times: in-process times
#   pairs      the chosen configurations as whole processes, bbm and FreeFem in turn (PAIRS pairs)
#   startup    bbm --version, --only dem, --only fem, and the FEM library's dlopen
# Environment: BBM (default build/bin/bbm), OUT (default /tmp/bbm-freefem-bench), PAIRS (7),
# REPS (5). Exit 77 when FreeFem++ is not installed.
set -euo pipefail

here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
BBM=${BBM:-$root/build/bin/bbm}
OUT=${OUT:-/tmp/bbm-freefem-bench}
PAIRS=${PAIRS:-7}
REPS=${REPS:-5}
REF=-0.4462368791   # mm, bench/freefem/README.md ("The reference")
export FF_LOADPATH=${FF_LOADPATH:-/usr/lib/freefem++}
export LC_ALL=C

if ! command -v FreeFem++-nw >/dev/null 2>&1 || [ ! -e "$FF_LOADPATH/Element_P4.so" ]; then
  echo "run.sh: FreeFem++ is not installed (or $FF_LOADPATH has no Element_P4.so)." >&2
  echo "  Debian: apt-get install -y freefem++ libfreefem++" >&2
  exit 77
fi
if [ ! -x "$BBM" ]; then
  echo "run.sh: no bbm at $BBM (build it: cmake --build build --target bbm, or set BBM=...)" >&2
  exit 2
fi
mkdir -p "$OUT"
cd "$root"

# The configurations the README's table times (its "Time to accuracy" section says why these).
FF_1e4=(-deg 3 -grade 1 -q 3 -n 3)
FF_1e6=(-deg 3 -grade 1 -q 4.5 -n 6)
BBM_1e4=(--set fem.degree=3 --set fem.adaptive=true --set fem.first_level=1 --set fem.refinements=4)
BBM_1e6=(--set fem.degree=3 --set fem.adaptive=true --set fem.first_level=0 --set fem.refinements=9)

ff() { FreeFem++-nw -v 0 "$here/fixed_beam.edp" "$@" 2>&1 | tail -n 1; }

# bbm, FEM only, every level solved (no cache), nothing but u_y asked of the study; it exits 1
# (a pinned level leaves the other required metrics uncertified) and writes results.json anyway.
bbm_fem() {
  local out=$1; shift
  "$BBM" run cases/fixed_beam.toml --only fem --no-fem-cache -q --out "$out" \
    --set fem.tolerance=1e-8 --set 'fem.converge_on=["uy_mid_mm"]' "$@" >/dev/null 2>&1 || true
}

# Relative error of a FreeFem line's uy_mid_mm, and its fields.
ff_row() {
  awk -v ref="$REF" '{
    for (i = 1; i <= NF; ++i) { split($i, kv, "="); v[kv[1]] = kv[2] }
    if (!("uy_mid_mm" in v)) { print "FAILED: " $0; next }
    e = (v["uy_mid_mm"] - ref) / ref; if (e < 0) e = -e
    printf "P%s grade=%s q=%s N=%s dofs=%s uy_mid_mm=%s rel=%.2e cpu_s=%s wall_s=%s\n",
      v["deg"], v["grade"], v["q"], v["n"], v["dofs"], v["uy_mid_mm"], e, v["cpu_total_s"],
      v["wall_total_s"]
  }'
}

# bbm's results.json: u_y per level, relative error, level wall and the study's wall.
bbm_row() {
  python3 - "$1" "$REF" <<'PY'
import json, sys
d = json.load(open(sys.argv[1] + "/results.json"))[0]["fem"]
ref = float(sys.argv[2])
walls = {l["level"]: l["wall_s"] for l in d["levels"]}
rows = d["metrics"]["uy_mid_mm"]["table"]
cum = 0.0
for r in rows:
    cum += walls[r["level"]]
last = rows[-1]
print("Q%d %s L%d dofs=%d uy_mid_mm=%.12f rel=%.2e levels_wall_s=%.4f study_wall_s=%.4f" % (
    d["degree"], "adaptive" if len(rows) > 1 else "uniform", last["level"], last["dofs"],
    last["value"], abs(last["value"] - ref) / abs(ref), cum, d["wall_s"]))
PY
}

load() { cut -d' ' -f1-3 /proc/loadavg; }

reference() {
  echo "# FreeFem P4, corner-graded (Q = 3, R = 0.5), N = 16..44 (load $(load))"
  local f="$OUT/reference.txt"; : >"$f"
  for n in 16 24 32 40 44; do ff -deg 4 -grade 1 -q 3 -n "$n" -wall 0 | tee -a "$f"; done
  python3 - "$f" <<'PY'
import sys
v = {}
for line in open(sys.argv[1]):
    kv = dict(t.split("=", 1) for t in line.split() if "=" in t)
    v[int(kv["n"])] = float(kv["uy_mid_mm"])
def limit(a, b, c):  # u(N) = u + C N^-p through three meshes
    r = (v[b] - v[a]) / (v[c] - v[b])
    g = lambda p: (a**-p - b**-p) / (b**-p - c**-p) - r
    lo, hi = 0.5, 30.0
    for _ in range(200):
        mid = (lo + hi) / 2
        lo, hi = (lo, mid) if g(lo) * g(mid) <= 0 else (mid, hi)
    C = (v[c] - v[b]) / (c**-mid - b**-mid)
    return mid, v[c] + C * c**-mid
for t in ((16, 24, 32), (24, 32, 40), (16, 32, 44), (24, 32, 44)):
    p, u = limit(*t)
    print("extrapolated from N = %s: order %.2f, u_y = %.11f mm" % (t, p, u))
PY
  echo "# bbm Q3, Kelly-adaptive levels 0..12 (its own three-level extrapolation)"
  bbm_fem "$OUT/bbm_ref" --set fem.degree=3 --set fem.adaptive=true --set fem.refinements=12
  python3 -c "
import json; m = json.load(open('$OUT/bbm_ref/results.json'))[0]['fem']['metrics']['uy_mid_mm']
print('bbm: finest u_y = %.11f mm, extrapolated %.11f mm' % (m['value'], m['extrapolated']))"
}

sweep() {
  echo "# FreeFem sweep (load $(load))"
  for d in 2 3 4; do
    for n in 1 2 3 4 6 8 12 16; do ff -deg $d -grade 0 -n $n -wall 0 | ff_row; done
    for q in 2 3 4; do
      for n in 1 2 3 4 5 6 7 8 10 12; do ff -deg $d -grade 1 -q $q -n $n -wall 0 | ff_row; done
    done
  done | tee "$OUT/sweep.txt"
}

bbm_sweep() {
  echo "# bbm sweep (load $(load))"
  for d in 2 3 4; do
    for l in 2 3 4 5; do
      bbm_fem "$OUT/u$d$l" --set fem.degree=$d --set fem.first_level=$l --set fem.refinements=$l
      bbm_row "$OUT/u$d$l"
    done
    for f in 0 1 2; do  # fem.max_dofs stops the longer studies at about 100 k DOFs
      for top in $((f + 4)) $((f + 6)) $((f + 8)) $((f + 10)); do
        bbm_fem "$OUT/a$d$f$top" --set fem.degree=$d --set fem.adaptive=true \
          --set fem.first_level=$f --set fem.refinements=$top --set fem.max_dofs=100000
        bbm_row "$OUT/a$d$f$top"
      done
    done
  done | tee "$OUT/bbm_sweep.txt"
}

inprocess() {
  for target in 1e4 1e6; do
    local -n ffa="FF_$target" bba="BBM_$target"
    echo "# 1e-${target#1e}: FreeFem ${ffa[*]} | bbm ${bba[*]}"
    for r in $(seq "$REPS"); do
      echo "load $(load)"
      ff "${ffa[@]}" -wall 1 -tag $$ | ff_row
      bbm_fem "$OUT/in_$target" "${bba[@]}"
      bbm_row "$OUT/in_$target"
    done
  done | tee "$OUT/inprocess.txt"
}

# Whole-process wall time of one command, seconds (date before the start, after the exit).
wall_of() {
  local t0 t1
  t0=$(date +%s.%N)
  "$@" >/dev/null 2>&1 || true
  t1=$(date +%s.%N)
  awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.4f\n", b - a }'
}

pairs() {
  for target in 1e4 1e6; do
    local -n ffa="FF_$target" bba="BBM_$target"
    echo "# 1e-${target#1e}: A = bbm ${bba[*]}; B = FreeFem ${ffa[*]}; $PAIRS pairs, A and B in turn"
    echo "load before $(load)"
    bbm_fem "$OUT/p" "${bba[@]}"; ff "${ffa[@]}" -wall 0 >/dev/null  # warm-up, not counted
    local ratios=() as=() bs=()
    for i in $(seq "$PAIRS"); do
      a=$(wall_of bbm_fem "$OUT/p" "${bba[@]}")
      b=$(wall_of ff "${ffa[@]}" -wall 0)
      as+=("$a"); bs+=("$b"); ratios+=("$(awk -v a="$a" -v b="$b" 'BEGIN { printf "%.4f", a / b }')")
      printf 'pair %d: A %.3f s, B %.3f s, A/B %.3f\n' "$i" "$a" "$b" "${ratios[-1]}"
    done
    printf '%s\n' "${as[@]}" | sort -g | awk '{v[NR]=$1} END {printf "A median %.3f s (%.3f..%.3f)\n", v[int((NR+1)/2)], v[1], v[NR]}'
    printf '%s\n' "${bs[@]}" | sort -g | awk '{v[NR]=$1} END {printf "B median %.3f s (%.3f..%.3f)\n", v[int((NR+1)/2)], v[1], v[NR]}'
    printf '%s\n' "${ratios[@]}" | sort -g | awk '{v[NR]=$1} END {printf "A/B median %.2f (%.2f..%.2f), %d pairs\n", v[int((NR+1)/2)], v[1], v[NR], NR}'
    echo "load after $(load)"
  done | tee "$OUT/pairs.txt"
}

startup() {
  echo "# start-up (load $(load)); wall s, each of $REPS runs"
  local cmds=("$BBM --version"
              "$BBM run cases/fixed_beam.toml --only dem -q --out $OUT/su_dem"
              "$BBM run cases/fixed_beam.toml --only fem --no-fem-cache -q --out $OUT/su_fem --set fem.degree=2 --set fem.first_level=0 --set fem.refinements=0"
              "FreeFem++-nw -v 0 $here/fixed_beam.edp -deg 2 -grade 0 -n 1 -wall 0")
  for c in "${cmds[@]}"; do
    local ts=()
    for r in $(seq "$REPS"); do read -ra argv <<<"$c"; ts+=("$(wall_of "${argv[@]}")"); done
    printf '%s\n' "${ts[@]}" | sort -g | awk -v c="$c" '{v[NR]=$1} END {printf "median %.3f s (%.3f..%.3f)  %s\n", v[int((NR+1)/2)], v[1], v[NR], c}'
  done
  # The FEM library alone: dlopen(RTLD_NOW | RTLD_GLOBAL), as fem_reference/stack.cc does it.
  local lib
  lib=$(dirname "$(readlink -f "$BBM")")/../lib/libbbm_fem.so
  if [ -e "$lib" ] && command -v g++ >/dev/null; then
    cat >"$OUT/dlopen_time.cc" <<'CC'
#include <dlfcn.h>
#include <chrono>
#include <cstdio>
int main(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    auto t0 = std::chrono::steady_clock::now();
    void* h = dlopen(argv[i], RTLD_NOW | RTLD_GLOBAL);
    double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("dlopen %.3f s %s%s\n", s, argv[i], h ? "" : dlerror());
  }
}
CC
    g++ -O2 -o "$OUT/dlopen_time" "$OUT/dlopen_time.cc"
    for r in $(seq "$REPS"); do
      /usr/bin/time -f "  (process: %e s wall, %U s user, %S s sys)" "$OUT/dlopen_time" "$lib"
    done
    LD_DEBUG=statistics "$OUT/dlopen_time" "$lib" 2>&1 | grep -E "final number of relocations"
    LD_DEBUG=files "$OUT/dlopen_time" "$lib" 2>&1 | grep -c 'generating link map' |
      sed 's/^/shared objects mapped (the program and the FEM library with all it needs): /'
  fi
}

case "${1:-all}" in
  reference) reference ;;
  sweep) sweep ;;
  bbm-sweep) bbm_sweep ;;
  inprocess) inprocess ;;
  pairs) pairs ;;
  startup) startup ;;
  all) reference; sweep; bbm_sweep; inprocess; pairs; startup ;;
  *) echo "usage: $0 [reference|sweep|bbm-sweep|inprocess|pairs|startup|all]" >&2; exit 2 ;;
esac
