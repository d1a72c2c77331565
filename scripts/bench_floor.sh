#!/usr/bin/env bash
# Instructions per control-loop step, counted by callgrind (repeatable on a
# shared machine, unlike wall time). For every controller and Case 1/3:
# instructions inside floor_steps (N whole Simulation::steps),
# floor_updates (N controller updates) and floor_rk4 (N RK4 steps),
# divided by N, and the floating-point operations among them
# (scripts/bench_flops.py: callgrind's per-instruction counts joined with
# objdump's disassembly). Writes floor.json to $QTRA_BENCH_OUT (default target/qtra-bench).
#
#   scripts/bench_floor.sh [N=10000]
set -euo pipefail
cd "$(dirname "$0")/.."
N=${1:-10000}
OUT=${QTRA_BENCH_OUT:-target/qtra-bench}
mkdir -p "$OUT"
BIN=$(cargo bench -q --bench floor --no-run --message-format=json 2>/dev/null \
  | python3 -c 'import sys, json
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "floor" and m.get("executable"):
        print(m["executable"])')
CONTROLLERS=$("$BIN" --list)
[ -n "$CONTROLLERS" ] || { echo "no controllers listed by $BIN --list" >&2; exit 1; }
TMP=$(mktemp -d)
echo "[" > "$OUT/floor.json"
first=1
for c in $CONTROLLERS; do
  for s in step disturbance; do
    for f in floor_steps floor_updates floor_rk4; do
      valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file="$TMP/cg" --toggle-collect="*$f*" \
        "$BIN" --controller "$c" --scenario "$s" --steps "$N" > /dev/null 2> "$TMP/log"
      ir=$(grep -oP 'Collected : \K[0-9]+' "$TMP/log")
      per=$(python3 -c "print(round($ir / $N, 1))")
      flops=$(scripts/bench_flops.py "$BIN" "$TMP/cg" "$N" | python3 -c 'import json, sys; print(json.load(sys.stdin)["flops_per_call"])')
      printf '%-8s %-12s %-14s %8s instructions %7s flops per call\n' "$c" "$s" "$f" "$per" "$flops"
      [ $first -eq 1 ] || echo "," >> "$OUT/floor.json"
      first=0
      printf '{"controller": "%s", "scenario": "%s", "what": "%s", "calls": %s, "instructions": %s, "per_call": %s, "flops_per_call": %s}' \
        "$c" "$s" "${f#floor_}" "$N" "$ir" "$per" "$flops" >> "$OUT/floor.json"
    done
  done
done
echo "]" >> "$OUT/floor.json"
rm -rf "$TMP"
echo "wrote $OUT/floor.json"
