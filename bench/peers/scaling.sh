#!/bin/sh
# blocksim alone: time and max RSS against the simulated horizon and against the diagram's size
# (N copies of the Fig. 3 loop), and sweep throughput on 1 and 2 threads. Markdown tables on
# stdout (and results/scaling.md). Run after run_all.sh (it uses its venv).
# The rows go to stdout, which timerun.py sends to /dev/null: never `--out /dev/null`, which an
# older blocksim (or any tool that writes atomically) would replace by a regular file as root.
# Usage: sh bench/peers/scaling.sh [RUNS]
set -e
cd "$(dirname "$0")"; RUNS=${1:-5}; MAIN=$(cd ../.. && pwd)
BS=${BLOCKSIM:-${CARGO_TARGET_DIR:-$MAIN/target}/release/blocksim}
(cd "$MAIN" && cargo build --release --quiet)
PY=.venv/bin/python; mkdir -p results
row() { # label json -> | label | compile ms | simulate ms | process ms | RSS MiB |
  echo "$2" | python3 -c "import json,sys; j=json.load(sys.stdin); print('| $1 | %.2f | %.2f | %.2f | %.1f |' % (j['compile']*1e3, j['sim']*1e3, j['wall']*1e3, j['rss_kb']/1024))"
}
{
echo "Horizon (Fig. 3 loop, rtol 1e-6, atol 1e-9, rows every 0.01 s written to /dev/null; medians of $RUNS):"; echo
echo "| stop s | compile ms | simulate ms | process ms | max RSS MiB |"; echo "|---|---|---|---|---|"
for T in 30 300 3000 30000; do
  row $T "$($PY timerun.py --discard-stdout $RUNS $BS run fig03_peers.yaml --stop $T --rtol 1e-6 --atol 1e-9 --output-step 0.01 --stats)"
done
echo; echo "Size (N copies of the loop, 26 blocks and 13 states each, 30 s, rtol 1e-6, rows every 0.01 s to /dev/null):"; echo
echo "| copies (blocks) | compile ms | simulate ms | process ms | max RSS MiB |"; echo "|---|---|---|---|---|"
for N in 1 10 100 1000; do
  $PY gen_copies.py $N copies_$N.yaml
  row "$N ($((N * 26)))" "$($PY timerun.py --discard-stdout $RUNS $BS run copies_$N.yaml --output-step 0.01 --stats)"
  rm -f copies_$N.yaml
done
echo; echo "Sweep (200 runs of the 30 s loop over Tc, metric max(y); medians of $RUNS):"; echo
echo "| threads | process s | runs/s |"; echo "|---|---|---|"
for N in 1 2; do
  j=$($PY timerun.py $RUNS $BS sweep fig03_peers.yaml --grid Tc=0.5:0.005:1.495 --metric 'max(y)' --threads $N --out /tmp/peers_sweep.csv)
  echo "$j" | python3 -c "import json,sys; j=json.load(sys.stdin); print('| $N | %.3f | %.0f |' % (j['wall'], 200/j['wall']))"
done
} | tee results/scaling.md
