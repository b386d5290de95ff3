#!/bin/bash
# Usage, from the repository root: sweep.sh JOBS OUT SECONDS TREE
# JOBS lines: instance path <TAB> seed <TAB> TabuParams overrides as JSON. Two runs at a
# time; each prints one JSON line (benchmarks/results/restart-interval/run_params.py) into
# OUT, with the hqts of TREE (the tree under test, not necessarily this checkout).
jobs=$1; out=$2; secs=$3; tree=$4
runner=$(pwd)/benchmarks/results/restart-interval/run_params.py
while IFS=$'\t' read -r p s c; do printf "%s\0%s\0%s\0" "$p" "$s" "$c"; done < "$jobs" |
  xargs -0 -n 3 -P 2 sh -c 'PYTHONPATH='"$tree"' python '"$runner"' "$0" '"$secs"' "$1" "$2"' >> "$out" 2>>"$out.err"
