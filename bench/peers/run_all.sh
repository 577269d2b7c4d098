#!/bin/sh
# Peer comparison of the Fig. 3 loop: installs the peers, runs every tool at several tolerances
# and solvers, and writes results/<tool>_<tol>.csv, results/timings.jsonl, results/summary.csv,
# results/summary.md and results/work_precision.svg; then blocksim's scaling (scaling.sh,
# results/scaling.md).
# Usage: sh bench/peers/run_all.sh [RUNS]   (from anywhere; RUNS = timed repetitions, default 5)
# Needs: python3 with venv, network for pip and apt (Scilab 6.1.1 from Debian), a Rust toolchain.
set -e
cd "$(dirname "$0")"; RUNS=${1:-5}; MAIN=$(cd ../.. && pwd)
BS=${BLOCKSIM:-${CARGO_TARGET_DIR:-$MAIN/target}/release/blocksim}
(cd "$MAIN" && cargo build --release --quiet)
SUDO=$(command -v sudo >/dev/null && [ "$(id -u)" != 0 ] && echo sudo || true)
apt_get() { $SUDO apt-get update -qq && $SUDO apt-get install -y -qq --no-install-recommends "$@"; }
[ -x /usr/bin/time ] || apt_get time
python3 -c "import venv, ensurepip" 2>/dev/null || apt_get python3-venv
[ -d .venv ] || python3 -m venv .venv
.venv/bin/pip install -q numpy scipy matplotlib bdsim pathsim
# scilab-cli alone lacks libsciscicos-cli.so, which xcos_simulate needs: scilab-full-bin has it.
command -v scilab-cli >/dev/null || apt_get scilab-cli
dpkg -s scilab-full-bin >/dev/null 2>&1 || apt_get scilab-full-bin
mkdir -p results; PY=.venv/bin/python; rm -f results/*.csv
$BS run fig03_peers.yaml --out results/blocksim_ref.csv --rtol 1e-12 --atol 1e-14 --output-step 0.01
: > results/timings.jsonl
rec() { # tool tol csv cmd...
  tool=$1; tol=$2; csv=$3; shift 3
  j=$($PY timerun.py "$RUNS" "$@") || j='{"rc":1}'
  echo "{\"tool\":\"$tool\",\"tol\":\"$tol\",\"csv\":\"$csv\",\"t\":$j}" >> results/timings.jsonl; echo "$tool $tol $j"
}
atol() { python3 -c "print('%g' % ($1*1e-3))"; }
# The floor of a whole-process time: fork, exec and /usr/bin/time around a process that does nothing.
rec "harness floor (/bin/true)" - results/none.csv /bin/true
for r in 1e-3 1e-4 1e-5 1e-6 1e-7 1e-8 1e-9 1e-10; do a=$(atol $r)
  rec "blocksim dopri5" $r results/blocksim_$r.csv $BS run fig03_peers.yaml --out results/blocksim_$r.csv --rtol $r --atol $a --output-step 0.01 --stats
done
for h in 0.01 0.001; do
  rec "blocksim rk4" "h=$h" results/blocksim_rk4_$h.csv $BS run fig03_peers.yaml --solver rk4 --step $h --out results/blocksim_rk4_$h.csv --output-step 0.01 --stats
done
for r in 1e-3 1e-4 1e-6 1e-9; do a=$(atol $r)
  rec "scipy RK45 (solve_ivp default)" $r results/scipy_RK45_$r.csv $PY scipy_fig03.py --method RK45 --rtol $r --atol $a --out results/scipy_RK45_$r.csv
done
for r in 1e-6 1e-9; do a=$(atol $r)
  rec "scipy DOP853" $r results/scipy_DOP853_$r.csv $PY scipy_fig03.py --method DOP853 --rtol $r --atol $a --out results/scipy_DOP853_$r.csv
done
rec "PathSim SSPRK22 (default), dt 0.01" default results/pathsim_SSPRK22.csv $PY pathsim_fig03.py --solver SSPRK22 --out results/pathsim_SSPRK22.csv
for r in 1e-3 1e-6; do a=$(atol $r)
  rec "PathSim RKDP54" $r results/pathsim_RKDP54_$r.csv $PY pathsim_fig03.py --solver RKDP54 --rtol $r --atol $a --out results/pathsim_RKDP54_$r.csv
done
$PY bdsim_fig03.py > results/bdsim.txt 2>&1 || true
for r in 1e-3 1e-6 1e-9; do a=$(atol $r)
  rec "Xcos CVODE BDF/Newton (default)" $r results/xcos_$r.csv env RTOL=$r ATOL=$a OUT=results/xcos_$r.csv SOLVER=-1 timeout 600 scilab-cli -nwni -quit -f xcos_fig03.sce
done
for r in 1e-6 1e-9; do a=$(atol $r)
  rec "Xcos LSodar" $r results/xcos_lsodar_$r.csv env RTOL=$r ATOL=$a OUT=results/xcos_lsodar_$r.csv SOLVER=0 timeout 600 scilab-cli -nwni -quit -f xcos_fig03.sce
done
$PY summarize.py
sh scaling.sh "$RUNS"
