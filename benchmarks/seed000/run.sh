#!/bin/sh
# Runs the seed 000 cases into OUT (default: ./out). RUNOUT: the runout binary (default: ../../runout).
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=${1:-out}
runout=${RUNOUT:-$here/../../runout}
mkdir -p "$out"
for c in shocks dambreak_interaction dambreak_no_interaction limit; do
  "$runout" -q run "$here/$c.ini" -o "$out/$c.nc"
  echo "$out/$c.nc"
done
