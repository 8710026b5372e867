"""The longest dependency chain through a few steps of the paper preset, from a real trace.

The step is latency-bound: its time is set by the longest chain of dependent instructions,
not by how many instructions it runs, so instruction counts (callgrind) do not predict it.
This script measures that chain without hardware counters:

1. builds `examples/profile.rs` in release mode with line tables (into target/critical-path);
2. runs it for a few steps under valgrind's lackey tool, which records every executed
   instruction with the addresses of the memory it reads and writes;
3. replays the trace with a simple latency model (unlimited execution units, so only data
   dependencies count): registers carry values from writer to reader; a load waits for the
   last stores to its bytes, 5 cycles after them if a single store covers it (store
   forwarding), 19 cycles if it straddles several (forwarding fails), 5 cycles if nothing in
   the trace wrote it; FP add 3, multiply 4, divide 13, shuffles and logic 1, moves 0;
4. prints the chain's length per step and where its cycles go, by source line.

It is a model: absolute cycles are approximate, but the chain and its memory round trips
(stores reloaded on the critical path, loads that straddle stores) are real, and a change that
shortens the chain shortens the step.

    python benches/critical_path.py [--steps 20] [--top 25]

Needs cargo, valgrind, objdump and addr2line (binutils), on x86-64 Linux (it reads AT&T
disassembly, and assumes valgrind maps the position-independent binary at 0x108000). The
trace is cut to the run loop itself (`sim::Run::over` and what it calls), so setup and the
final report do not count. Instructions with a rep or lock prefix are not modelled.
"""

import argparse
import collections
import os
import re
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = os.path.join(ROOT, "target", "critical-path")
BINARY = os.path.join(TARGET, "release", "examples", "profile")
# where valgrind maps a position-independent executable
BASE = 0x108000

GPR = {}
for _r in ["ax", "bx", "cx", "dx", "si", "di", "bp", "sp"]:
    for _n in ["r" + _r, "e" + _r, _r]:
        GPR[_n] = "r" + _r
for _n, _b in [("al", "rax"), ("ah", "rax"), ("bl", "rbx"), ("bh", "rbx"), ("cl", "rcx"),
               ("ch", "rcx"), ("dl", "rdx"), ("dh", "rdx"), ("sil", "rsi"), ("dil", "rdi"),
               ("bpl", "rbp"), ("spl", "rsp")]:
    GPR[_n] = _b
for _i in range(8, 16):
    for _s in ["", "d", "w", "b"]:
        GPR[f"r{_i}{_s}"] = f"r{_i}"

WRITE_ONLY = re.compile(r"^(v?mov(?!hpd|lpd|hps|lps|lhps|hlps)\w*|lea\w*|cvt\w*|set\w+|v?p?broadcast\w*|vcvt\w*)$")
NO_DEST = re.compile(r"^(cmp\w*|test\w*|v?u?comis[sd]|bt\w*)$")
IGNORED = re.compile(r"^(j\w+|call\w*|ret\w*|nop\w*|endbr64|push\w*|pop\w*|cs|data16|ud2|int3|hlt|"
                     r"xchg\w*|rep\w*|lock|notrack|bnd)$")
READS_FLAGS = re.compile(r"^(cmov\w+|set\w+|adc\w*|sbb\w*)$")
ZERO_IDIOMS = {"xorpd", "xorps", "pxor", "xor", "sub", "vxorpd", "vxorps", "vpxor"}
# legacy three-operand forms (immediate, source, destination) that do not read the destination
IMMEDIATE_DEST_ONLY = {"pshufd", "pshuflw", "pshufhw", "imul"}


def register(name):
    name = name.lstrip("%")
    m = re.match(r"[xyz]mm(\d+)", name)
    return "v" + m.group(1) if m else GPR.get(name, name)


def operands(text):
    out, depth, cur = [], 0, ""
    for ch in text:
        depth += ch == "("
        depth -= ch == ")"
        if ch == "," and depth == 0:
            out.append(cur.strip())
            cur = ""
        else:
            cur += ch
    return out + ([cur.strip()] if cur.strip() else [])


def latency(mnemonic):
    m = mnemonic[1:] if mnemonic.startswith("v") else mnemonic
    if m.startswith(("div", "sqrt")):
        return 13
    if m.startswith(("mul", "fmadd", "fmsub", "fnmadd", "fnmsub", "pmul")) or m.startswith("imul"):
        return 4 if not m.startswith("imul") else 3
    if m.startswith(("add", "sub")) and m.endswith(("sd", "pd", "ss", "ps")):
        return 3
    if m.startswith(("min", "max", "cmp")) and m.endswith(("sd", "pd")):
        return 4
    if m.startswith(("blendv", "perm", "extractf", "insertf")) or "broadcast" in m:
        return 3
    if m.startswith("cvt"):
        return 5
    if m.startswith(("mov", "lea")):
        return 0
    return 1


def disassemble():
    text = subprocess.run(["objdump", "-d", "--no-show-raw-insn", BINARY],
                          capture_output=True, text=True, check=True).stdout
    code, entry, symbols = {}, None, []
    for line in text.splitlines():
        if re.match(r"^[0-9a-f]+ <.*>:$", line):
            symbols.append(int(line.split()[0], 16))
            if entry is None and re.search(r"Run\$LT\$I\$GT\$4over.*>:$", line):
                entry = symbols[-1]
        m = re.match(r"\s*([0-9a-f]+):\s+(\S+)\s*(.*)$", line)
        if m:
            ops = re.sub(r"<[^>]*>", "", m.group(3).split("#")[0]).strip()
            code[int(m.group(1), 16)] = (m.group(2), ops)
    if entry is None:
        sys.exit("the run loop (sim::Run::over) was not found in the binary")
    end = min((a for a in symbols if a > entry), default=max(code) + 1)
    return code, entry, end


def trace(path):
    steps, current = [], None
    with open(path) as f:
        for line in f:
            if line.startswith("I"):
                current = (int(line.split()[1].split(",")[0], 16) - BASE, [])
                steps.append(current)
            elif line.startswith(" ") and current is not None:
                addr, size = line.split()[1].split(",")
                current[1].append((line[1], int(addr, 16), int(size)))
    return steps


def replay(code, instructions):
    ready, producer, memory = collections.defaultdict(int), {}, {}
    done, before = [], []
    for index, (addr, accesses) in enumerate(instructions):
        mnemonic, text = code.get(addr, ("?", ""))
        ops = operands(text)
        if IGNORED.match(mnemonic) or mnemonic == "?":
            for kind, a, size in accesses:
                if kind in "SM":
                    for b in range(a, a + size):
                        memory[b] = (0, -1, index)
            done.append(0)
            before.append(-1)
            continue
        reads, writes = [], []
        for i, o in enumerate(ops):
            if "(" in o:
                reads += [register(r.strip()) for r in o[o.index("(") + 1:o.rindex(")")].split(",")
                          if r.strip().startswith("%")]
            elif o.startswith("%"):
                last = i == len(ops) - 1
                if last and len(ops) > 1 and not NO_DEST.match(mnemonic):
                    writes.append(register(o))
                    three = len(ops) >= 3 and (mnemonic.startswith("v")
                                               or mnemonic in IMMEDIATE_DEST_ONLY)
                    if not WRITE_ONLY.match(mnemonic) and not three:
                        reads.append(register(o))
                    if mnemonic == "movsd" and ops[0].startswith("%"):
                        reads.append(register(o))
                elif last and len(ops) == 1:
                    reads.append(register(o))
                    writes.append(register(o))
                else:
                    reads.append(register(o))
        if mnemonic in ZERO_IDIOMS and len(ops) >= 2 and len(set(ops)) == 1:
            reads = []
        if READS_FLAGS.match(mnemonic):
            reads.append("flags")
        if NO_DEST.match(mnemonic) or (
                mnemonic.startswith(("add", "sub", "and", "or", "xor", "inc", "dec", "neg", "shl",
                                     "shr", "sar", "imul"))
                and not mnemonic.endswith(("sd", "pd", "ps", "ss"))):
            writes.append("flags")
        start, via = 0, -1
        for r in reads:
            if r not in ("rsp", "rip") and ready[r] > start:
                start, via = ready[r], producer.get(r, -1)
        for kind, a, size in accesses:
            if kind not in "LM":
                continue
            stores = {memory[b][2] for b in range(a, a + size) if b in memory}
            newest = max((memory[b] for b in range(a, a + size) if b in memory), default=(0, -1, -1))
            if not stores:
                t = 5
            elif len(stores) == 1 and all(b in memory for b in range(a, a + size)):
                t = newest[0] + 5
            else:
                t = newest[0] + 19
            if t > start:
                start, via = t, newest[1]
        finish = start + latency(mnemonic)
        for r in writes:
            ready[r], producer[r] = finish, index
        for kind, a, size in accesses:
            if kind in "SM":
                for b in range(a, a + size):
                    memory[b] = (finish, index, index)
        done.append(finish)
        before.append(via)
    return done, before


def source_lines(addresses):
    out = subprocess.run(["addr2line", "-a", "-i", "-e", BINARY] + [hex(a) for a in addresses],
                         capture_output=True, text=True, check=True).stdout.splitlines()
    where, current = {}, None
    for line in out:
        if line.startswith("0x"):
            current = int(line, 16)
            where[current] = []
        else:
            where[current].append("/".join(line.split(" ")[0].split("/")[-2:]))
    return where


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--steps", type=int, default=20, help="RK4 steps to trace (default 20)")
    parser.add_argument("--top", type=int, default=25, help="source lines to list")
    args = parser.parse_args()
    if args.steps < 2:
        sys.exit("--steps must be at least 2")
    missing = [t for t in ("cargo", "valgrind", "objdump", "addr2line") if shutil.which(t) is None]
    if missing:
        sys.exit(f"needs {', '.join(missing)} on PATH")
    env = dict(os.environ, CARGO_TARGET_DIR=TARGET,
               CARGO_PROFILE_RELEASE_DEBUG="line-tables-only")
    subprocess.run(["cargo", "build", "--release", "--example", "profile"], cwd=ROOT, env=env,
                   check=True)
    with tempfile.TemporaryDirectory() as tmp:
        log = os.path.join(tmp, "lackey.txt")
        subprocess.run(["valgrind", "--tool=lackey", "--trace-mem=yes", f"--log-file={log}",
                        BINARY, str(args.steps * 1e-3)], check=True, stdout=subprocess.DEVNULL)
        code, entry, end = disassemble()
        instructions = trace(log)
    inside = [i for i, (a, _) in enumerate(instructions) if entry <= a < end]
    if not inside:
        sys.exit("the trace never entered the run loop")
    # from the loop's entry to its last instruction: what it calls is in, setup and report out
    instructions = instructions[inside[0]:inside[-1] + 1]
    done, before = replay(code, instructions)
    end = max(range(len(done)), key=done.__getitem__)
    chain = []
    while end >= 0:
        chain.append(end)
        end = before[end]
    where = source_lines(sorted({instructions[i][0] for i in chain}))
    cost = collections.Counter()
    for i in chain:
        step = done[i] - (done[before[i]] if before[i] >= 0 else 0)
        cost[(where.get(instructions[i][0]) or ["?"])[0]] += step
    total = done[chain[0]]
    print(f"{len(instructions)} instructions traced over {args.steps} steps")
    print(f"critical path: {total} cycles, {total / args.steps:.0f} per step (latency model)")
    print(f"\nwhere the chain's cycles go (innermost source line, top {args.top}):")
    for line, c in cost.most_common(args.top):
        print(f"  {c:7d}  {100 * c / total:5.1f}%  {line}")


if __name__ == "__main__":
    main()
