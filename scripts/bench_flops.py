#!/usr/bin/env python3
"""Floating-point operations actually executed per call, from callgrind's
per-instruction counts (`--dump-instr=yes`) joined with the binary's
disassembly (`objdump -d`): every executed x86 FP arithmetic instruction is
counted with its lanes (scalar sd = 1, packed pd = 2 per 128 bits, FMA = 2
flops per lane). Comparisons, moves, sign flips by xorpd/andpd and
conversions are not flops and are not counted.

    scripts/bench_flops.py BINARY CALLGRIND_OUT CALLS

Prints flops per call and the per-mnemonic breakdown as JSON.
"""

import json
import re
import subprocess
import sys
from collections import Counter

ARITH = re.compile(r"^v?(add|sub|mul|div|sqrt|min|max|fmadd\d*|fmsub\d*|fnmadd\d*|fnmsub\d*)(s|p)d$")


def lanes(mnemonic, operands):
    m = ARITH.match(mnemonic)
    if not m:
        return 0
    op, kind = m.group(1), m.group(2)
    width = 1
    if kind == "p":
        width = 8 if "zmm" in operands else 4 if "ymm" in operands else 2
    return width * (2 if op.startswith(("fmadd", "fmsub", "fnmadd", "fnmsub")) else 1)


def disassembly(binary):
    out = subprocess.run(["objdump", "-d", "--no-show-raw-insn", binary], capture_output=True, text=True, check=True)
    table = {}
    for line in out.stdout.splitlines():
        m = re.match(r"^\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m:
            table[int(m.group(1), 16)] = (m.group(2), m.group(3))
    return table


def executed(cg_out):
    """{address: Ir} summed over the file (self cost only: the line after a
    `calls=` line is the callee's inclusive cost and is skipped)."""
    counts = Counter()
    addr = 0
    skip = False
    for line in open(cg_out):
        line = line.strip()
        if line.startswith("calls="):
            skip = True
            continue
        if not line or not (line[0].isdigit() or line[0] in "+-*"):
            continue
        parts = line.split()
        pos = parts[0]
        if pos.startswith("0x"):
            addr = int(pos, 16)
        elif pos.startswith("+"):
            addr += int(pos[1:], 0)
        elif pos.startswith("-"):
            addr -= int(pos[1:], 0)
        if skip:
            skip = False
            continue
        counts[addr] += int(parts[-1])
    return counts


def main():
    binary, cg_out, calls = sys.argv[1], sys.argv[2], int(sys.argv[3])
    table = disassembly(binary)
    flops = Counter()
    instructions = 0
    for addr, n in executed(cg_out).items():
        instructions += n
        if addr in table:
            mnemonic, operands = table[addr]
            w = lanes(mnemonic, operands)
            if w:
                flops[mnemonic] += w * n
    total = sum(flops.values())
    print(json.dumps({"calls": calls, "instructions_per_call": instructions / calls,
                      "flops_per_call": total / calls,
                      "by_mnemonic_per_call": {k: v / calls for k, v in flops.most_common()}}))


if __name__ == "__main__":
    main()
