#!/usr/bin/env bash
# Throughput of the 25 344-sphere bed: hoogoven against LAMMPS and LIGGGHTS,
# measured in one sitting, alternating codes, on 1 thread/rank and 2.
#
#   apt-get update && apt-get install -y lammps liggghts   # peers (Debian)
#   cargo build --release -p hoogoven
#   bash bench/compare-peers.sh [rounds]     # default 3 rounds, ~30 minutes
#
# 1. Preparation, once per code: the full bed (10 000 steps of fall, 15 000
#    of settling) on one rank / thread, which times the fall and settle
#    phases and leaves the settled bed (a restart, or a bench checkpoint).
#    LAMMPS runs `pair granular` (hm) and the classic `gran/hertz/history`
#    (hh); hh and LIGGGHTS are prepared on two ranks (only their state is
#    used).
# 2. Rounds: the dense phase (5 000 steps of the settled bed, ~62 400
#    contacts) of every code on 1 and 2 procs, alternating codes.
# 3. Medians over the rounds, the spread (min-max), and hoogoven's ratio to
#    each peer and to the fastest peer.
#
# LAMMPS and LIGGGHTS print "Loop time of T on P procs for N steps with A
# atoms" per run; throughput = A N / T. hoogoven prints particle-steps/s.
# Inputs: bench/peers/ (the same bed, walls and contact law for every code).
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
rounds=${1:-3}
bin=$here/target/release/hoogoven
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cp "$here"/bench/peers/* "$here"/bench/bed_init.data "$work"/
results=$work/results.txt
: > "$results"

for tool in lmp liggghts mpirun; do
  command -v "$tool" > /dev/null || { echo "$tool not found: apt-get install -y lammps liggghts" >&2; exit 1; }
done
[ -x "$bin" ] || { echo "$bin not found: cargo build --release -p hoogoven" >&2; exit 1; }

mps() { # log, which "Loop time" line -> million particle-steps/s
  grep "^Loop time" "$1" | sed -n "${2}p" | awk '{print $12*$9/$4/1e6}'
}

peer() { # exe input ranks log [vars...]
  local exe=$1 input=$2 ranks=$3 log=$4; shift 4
  (cd "$work" && if [ "$ranks" = 1 ]; then OMP_NUM_THREADS=1 "$exe" -in "$input" "$@" -log "$log" -screen none
   else OMP_NUM_THREADS=1 mpirun --allow-run-as-root --bind-to core -np "$ranks" "$exe" -in "$input" "$@" -log "$log" -screen none; fi) > /dev/null
}

record() { # phase procs code value
  printf '%-7s %-6s %-14s %s\n' "$1" "$2" "$3" "$4" | tee -a "$results"
}

echo "# preparation: fall and settle phases, settled beds"
(cd "$here" && "$bin" bench --threads 1 --phases 10000 15000 0 --save "$work/hoogoven.ckpt") > "$work/hg_prep.txt"
record fall 1 hoogoven "$(awk '/^fall/ {print $7}' "$work/hg_prep.txt")"
record settle 1 hoogoven "$(awk '/^settle/ {print $7}' "$work/hg_prep.txt")"
peer lmp in.bed_hm 1 prep_hm.log -var model hm
record fall 1 lammps-hm "$(mps "$work/prep_hm.log" 1)"
record settle 1 lammps-hm "$(mps "$work/prep_hm.log" 2)"
peer lmp in.bed_hm 2 prep_hh.log -var model hh
peer liggghts in.bed_liggghts 2 prep_lig.log -var model hm

echo "# rounds: dense phase"
for r in $(seq 1 "$rounds"); do
  for p in 1 2; do
    v=$( (cd "$here" && "$bin" bench --threads "$p" --phases 0 0 5000 --from "$work/hoogoven.ckpt") | awk '/^dense/ {print $7}')
    record dense "$p" hoogoven "$v"
    peer lmp in.bed_dense "$p" d_hm.log -var model hm
    record dense "$p" lammps-hm "$(mps "$work/d_hm.log" 1)"
    peer lmp in.bed_dense "$p" d_hh.log -var model hh
    record dense "$p" lammps-hh "$(mps "$work/d_hh.log" 1)"
    peer liggghts in.dense_liggghts "$p" d_lig.log -var model hm
    record dense "$p" liggghts "$(mps "$work/d_lig.log" 1)"
  done
done

echo "# summary (million particle-steps/s: median [min-max] over the runs)"
python3 - "$results" <<'EOF'
import sys, statistics as st
rows = [l.split() for l in open(sys.argv[1]) if l.strip()]
runs = {}
for phase, procs, code, v in rows:
    runs.setdefault((phase, int(procs), code), []).append(float(v))
def med(k): return st.median(runs[k])
for (phase, procs, code), v in sorted(runs.items()):
    print(f"{phase:7} {procs}  {code:12} {st.median(v):6.2f}  [{min(v):.2f}-{max(v):.2f}]  n={len(v)}")
for procs in (1, 2):
    peers = {c: med(("dense", procs, c)) for c in ("lammps-hm", "lammps-hh", "liggghts")
             if ("dense", procs, c) in runs}
    hg = med(("dense", procs, "hoogoven"))
    fastest = max(peers, key=peers.get)
    ratios = ", ".join(f"/{c} {hg / v:.2f}" for c, v in peers.items())
    print(f"dense {procs} proc(s): hoogoven {hg:.2f}; {ratios}; fastest peer {fastest}: {hg / peers[fastest]:.2f}x")
if ("dense", 2, "hoogoven") in runs:
    print(f"hoogoven 2 threads / 1 thread: {med(('dense', 2, 'hoogoven')) / med(('dense', 1, 'hoogoven')):.2f}x")
for phase in ("fall", "settle"):
    if (phase, 1, "lammps-hm") in runs:
        print(f"{phase} 1 proc: hoogoven / lammps-hm {med((phase, 1, 'hoogoven')) / med((phase, 1, 'lammps-hm')):.2f}x")
EOF
