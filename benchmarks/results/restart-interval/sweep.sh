#!/bin/bash
# usage: sweep.sh JOBFILE OUT SECONDS ; JOBFILE lines: path<TAB>seed<TAB>json
jobs=$1; out=$2; secs=$3
cd "$(dirname "$0")/../../.."
while IFS=$'\t' read -r p s c; do
  printf '%s\0%s\0%s\0' "$p" "$s" "$c"
done < "$jobs" | xargs -0 -n 3 -P 2 sh -c 'PYTHONPATH=$PWD python benchmarks/results/restart-interval/run_params.py "$0" '"$secs"' "$1" "$2"' >> "$out" 2>>"$out.err"
