#!/usr/bin/env python3
"""The instructions one function ran, by mnemonic, from a callgrind profile.

    valgrind --tool=callgrind --dump-instr=yes --callgrind-out-file=cg.out \
        target/release/sandbag --threads 1 bench --bed bed_H8.data --steps 200 --threads-list 1
    python3 tools/instruction_mix.py cg.out target/release/sandbag 'dem::pipeline::forces::Forces::block'

Prints each mnemonic's count and share, and the share of instructions that address the stack
(spills, and the lanes' arrays of the portable kernel). `--hot N` also lists the N most run
instructions in address order, to find the loop they belong to.

callgrind_annotate gives costs per source line, but the pair kernel is inlined through `wide`
and `glam`, so its lines land in those crates' files; the mix per instruction is what says
where a kernel's instructions go (bounds checks, spills, arithmetic). No tool we have prints
it, so this reads callgrind's format (the `positions: instr line` form) itself.
"""

import argparse
import collections
import re
import subprocess
import sys


def position(tok, cur):
    """One position of a cost line: absolute (decimal or 0x hex), relative (+/-), or `*`."""
    if tok == "*":
        return cur
    if tok[0] in "+-":
        n = tok[1:]
        step = int(n, 16) if n.startswith("0x") else int(n)
        return cur + step if tok[0] == "+" else cur - step
    return int(tok, 16) if tok.startswith("0x") else int(tok)


def costs(path):
    """Ir per instruction address, self cost only (a call's inclusive cost line is skipped)."""
    cost = collections.Counter()
    addr = 0
    columns = None
    after_call = False
    with open(path) as f:
        for raw in f:
            if raw.startswith("positions:"):
                columns = raw.split()[1:]
                if columns[:1] != ["instr"]:
                    sys.exit("instruction_mix: the profile has no instruction addresses "
                             "(record it with --dump-instr=yes)")
                continue
            if raw.startswith("calls="):
                after_call = True
                continue
            c = raw[:1]
            if columns is None or not (c.isdigit() or c in "+-*"):
                continue
            parts = raw.split()
            addr = position(parts[0], addr)
            if after_call:
                after_call = False
                continue
            # The other positions (the source line) are not needed; the first event is Ir.
            if len(parts) > len(columns):
                cost[addr] += int(parts[len(columns)])
    return cost


def disassembly(binary, function):
    """Address -> (mnemonic, operands) of `function`'s instructions (objdump, demangled)."""
    out = subprocess.run(
        ["objdump", "-d", "--no-show-raw-insn", "-C", binary],
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    inside = False
    ins = {}
    head = re.compile(r"^[0-9a-f]+ <(.*)>:$")
    row = re.compile(r"\s+([0-9a-f]+):\s+(\S+)\s*(.*)")
    for l in out.splitlines():
        h = head.match(l)
        if h:
            inside = h.group(1) == function
            continue
        if inside:
            m = row.match(l)
            if m:
                ins[int(m.group(1), 16)] = (m.group(2), m.group(3))
    if not ins:
        sys.exit(f"instruction_mix: no function named {function!r} in {binary}")
    return ins


def form(mnemonic, operands):
    """`store` where the destination (AT&T syntax: the last operand) is memory, `load` where
    another operand is, `reg` otherwise. A `lea` computes an address and reads nothing: `reg`;
    a prefetch reads: `load`."""
    if mnemonic == "lea":
        return "reg"
    if mnemonic.startswith("prefetch"):
        return "load"
    ops = re.split(r",(?![^(]*\))", operands)
    if not operands or operands.startswith(("0x", "<")) and "(" not in operands:
        return "reg"
    if "(" in ops[-1]:
        return "store"
    return "load" if any("(" in o for o in ops[:-1]) else "reg"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("profile", help="callgrind output, recorded with --dump-instr=yes")
    p.add_argument("binary", help="the profiled executable")
    p.add_argument("function", help="the demangled name, as objdump -C prints it")
    p.add_argument("--top", type=int, default=30, help="mnemonics to list")
    p.add_argument("--hot", type=int, default=0, help="also list the N most run instructions")
    p.add_argument("--forms", action="store_true",
                   help="split each mnemonic by form: a load, a store or registers only")
    a = p.parse_args()
    ins = disassembly(a.binary, a.function)
    cost = {k: v for k, v in costs(a.profile).items() if k in ins}
    total = sum(cost.values())
    if total == 0:
        sys.exit("instruction_mix: the profile has no cost in that function (was it recorded "
                 "with --dump-instr=yes, from this binary?)")
    by = collections.Counter()
    stack = 0
    for k, v in cost.items():
        by[ins[k][0] + (f" {form(*ins[k])}" if a.forms else "")] += v
        if "(%rsp" in ins[k][1] or ",%rsp" in ins[k][1]:
            stack += v
    print(f"{a.function}: {total:,} instructions")
    for m, v in by.most_common(a.top):
        print(f"  {m:14s} {v:15,d} {100 * v / total:5.1f} %")
    print(f"  addressing the stack: {100 * stack / total:.1f} %")
    if a.hot:
        print("most run:")
        for k in sorted(sorted(cost, key=cost.get, reverse=True)[: a.hot]):
            print(f"  {k:x} {cost[k]:13,d}  {ins[k][0]} {ins[k][1]}")


if __name__ == "__main__":
    main()
