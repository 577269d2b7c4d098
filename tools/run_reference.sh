#!/usr/bin/env bash
# Record, or compare against, a reference of every shipped diagram's run: the CSV (`--out`) and
# the run statistics (`--stats`, without its wall-clock lines) with the file's own solver and
# with dopri5, rodas4 and auto, with dopri5 at loose tolerances and with euler. A refactor of
# the run loop that must not change a bit runs
#   tools/run_reference.sh record DIR    (before)
#   tools/run_reference.sh compare DIR   (after)
# and compare exits non-zero naming every file that differs. A run that fails is recorded as
# its error message, so a diagram that cannot run with a solver is compared too.
set -uo pipefail
cd "$(dirname "$0")/.."
mode=${1:?record or compare}
dir=${2:?a directory for the reference}
bin=target/release/blocksim
case "$mode" in
record) out="$dir" ;;
compare) out=$(mktemp -d) ; trap 'rm -rf "$out"' EXIT ;;
*) echo "usage: $0 record|compare DIR" >&2 ; exit 2 ;;
esac
mkdir -p "$out"
runs=0
for file in diagrams/*.yaml diagrams/*/*.yaml tests/fixtures/linear/*.yaml; do
  for solver in file dopri5 rodas4 auto loose euler; do
    name=$(echo "$file" | tr '/' '_')_$solver
    case "$solver" in
    file) args=() ;;
    # Loose tolerances: more rejected steps and coarser event location.
    loose) args=(--solver dopri5 --rtol 1e-3 --atol 1e-5) ;;
    euler) args=(--solver euler --step 0.01) ;;
    *) args=(--solver "$solver") ;;
    esac
    # The rig diagrams run their model in-process (the sim backend); a long run is cut short.
    "$bin" run "$file" "${args[@]}" --stats --out "$out/$name.csv" 2>"$out/$name.err.raw"
    echo "exit $?" >>"$out/$name.err.raw"
    grep -v -i 'wall\|elapsed\| ms\b\|µs\|compile.*s$\|simulate.*s$' "$out/$name.err.raw" >"$out/$name.err"
    rm -f "$out/$name.err.raw"
    runs=$((runs + 1))
  done
done
echo "$runs runs"
if [ "$mode" = compare ]; then
  differ=0
  for f in "$dir"/*; do
    b=$(basename "$f")
    if ! cmp -s "$f" "$out/$b"; then
      echo "differs: $b"
      differ=$((differ + 1))
    fi
  done
  files=$(ls "$dir" | wc -l)
  echo "$files files compared, $differ differ"
  [ "$differ" -eq 0 ]
fi
