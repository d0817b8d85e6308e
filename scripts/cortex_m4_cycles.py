#!/usr/bin/env python3
"""What one compensator call executes on a Cortex-M4F: the firmware's C ABI run on an emulated M4.

examples/cortex-m4 links the compensator's C ABI (examples/c, `no_std`, `panic = "abort"`) for
`thumbv7em-none-eabihf` with the C math functions from the `libm` crate (musl's algorithms; a
firmware's newlib differs in its tanhf). This script loads that program into Unicorn (QEMU's
Cortex-M4 model), initialises a compensator from an exported blob, calls `armsim_comp32_step`
(f32, the M4's FPU) and `armsim_comp_step` (f64, software doubles) on a sweep of inputs, and counts
every instruction each call executes, with Capstone naming them. It prints the instructions per
call and a cycle estimate from the Cortex-M4's published timings (the table below), at zero flash
wait states.

The count is exact for this build: the emulator runs the instructions a Cortex-M4 would. The cycles
are an estimate: QEMU is not cycle-accurate, so each executed instruction is charged its cost from
the Cortex-M4 Technical Reference Manual (ARM DDI 0439, "Instruction set summary" and the FPU's
"Instruction set" table), with the worst case where the manual gives a range (a division 12,
a pipeline refill after a taken branch 3). Memory wait states, interrupts and the core's
load pipelining (N+1 cycles for N consecutive loads) are not modelled.

The outputs are checked against the same C ABI built for this host and called through ctypes, as
a check that the emulation computes what the library does: f64 within 1e-12 N·m and f32 within
1e-6 N·m. These are margins, not derived bounds, over what was measured (6.7e-16 and 2.4e-7 N·m):
only the math libraries' last-bit rounding of tanh, hypot and log1p differs, glibc's here and
musl's there, where a wrong emulation would be off by far more.

    python3 -m venv /tmp/m4 && /tmp/m4/bin/pip install unicorn capstone pyelftools
    rustup target add thumbv7em-none-eabihf
    armsim export-compensator assets/experiments/default.toml --joint elbow_joint --format bin --out elbow.bin
    /tmp/m4/bin/python scripts/cortex_m4_cycles.py elbow.bin [--json]

It builds examples/cortex-m4 (for the M4) and examples/c (for this host) with cargo first.
"""

import argparse
import bisect
import ctypes
import json
import math
import os
import re
import struct
import subprocess
import sys
import tempfile

from capstone import CS_ARCH_ARM, CS_MODE_MCLASS, CS_MODE_THUMB, Cs
from elftools.elf.elffile import ELFFile
from unicorn import UC_ARCH_ARM, UC_HOOK_CODE, UC_MODE_MCLASS, UC_MODE_THUMB, Uc
from unicorn import arm_const as A

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TARGET = "thumbv7em-none-eabihf"
FLASH, FLASH_LEN = 0x0800_0000, 0x0010_0000
RAM, RAM_LEN = 0x2000_0000, 0x0004_0000
RETURN = FLASH + FLASH_LEN - 0x100  # a `b .` the calls return to
STATE, BLOB, OUT = RAM + 0x1000, RAM + 0x3000, RAM + 0x3800
STACK_TOP = RAM + RAM_LEN - 0x10

# Cortex-M4 cycles per instruction (TRM r0p1, Table 3-1; FPU Table 7-1), worst case of a range.
REFILL = 3  # pipeline refill after a taken branch: 1-3
COST = {
    "sdiv": 12, "udiv": 12,
    "mla": 2, "mls": 2,
    "ldrd": 3, "strd": 3,
    "vmla": 3, "vmls": 3, "vnmla": 3, "vnmls": 3, "vfma": 3, "vfms": 3, "vfnma": 3, "vfnms": 3,
    "vdiv": 14, "vsqrt": 14,
    "vldr": 2, "vstr": 2,
    "tbb": 2, "tbh": 2,
}
LOADS = ("ldr", "str")  # single loads and stores: 2
MULTI = ("push", "pop", "ldm", "stm", "vpush", "vpop", "vldm", "vstm")
BRANCHES = ("b", "bl", "bx", "blx", "cbz", "cbnz", "tbb", "tbh")


def cost(mnemonic, op_str, taken):
    """Cycles of one executed instruction (`taken`: the next one executed is not the next in line)."""
    base = mnemonic.split(".")[0]  # vadd.f32 -> vadd, ldr.w -> ldr
    for cond in ("eq", "ne", "cs", "hs", "cc", "lo", "mi", "pl", "vs", "vc", "hi", "ls", "ge",
                 "lt", "gt", "le", "al"):
        if base.endswith(cond) and base[: -len(cond)] == "b":  # bne -> b
            base = "b"
    if base.startswith("it"):  # it, ite, ittt: one cycle (often folded)
        return 1
    if base.startswith(MULTI):
        if "-" in op_str:  # a register range, {d8-d11}
            lo, hi = op_str.strip("{}").split("-")
            regs = int(hi.strip()[1:]) - int(lo.strip()[1:]) + 1
        else:
            regs = op_str.count(",") + 1 if "{" in op_str else 1
            if base in ("ldm", "stm", "vldm", "vstm"):  # the base register is not moved
                regs -= 1
        return 1 + regs + (REFILL if "pc" in op_str and base in ("pop", "ldm") else 0)
    if base in COST:
        return COST[base] + (REFILL if taken and base in BRANCHES else 0)
    if base.startswith(LOADS) and not base.startswith(("ldrex", "strex")):
        return 2 + (REFILL if op_str.startswith("pc") else 0)
    if base in BRANCHES:
        return 1 + (REFILL if taken else 0)
    return 1


def demangle(symbols):
    """Readable names of `symbols` (binutils' c++filt reads Rust's manglings), without the hashes
    and crate disambiguators."""
    out = subprocess.run(["c++filt"], input="\n".join(symbols), capture_output=True, text=True,
                         check=True).stdout.splitlines()
    return [re.sub(r"::h[0-9a-f]{16}$", "", re.sub(r"\[[0-9a-f]+\]", "", name)) for name in out]


class M4:
    """The program loaded into an emulated Cortex-M4 with the FPU on."""

    def __init__(self, elf_path):
        self.uc = Uc(UC_ARCH_ARM, UC_MODE_THUMB | UC_MODE_MCLASS)
        self.uc.ctl_set_cpu_model(A.UC_CPU_ARM_CORTEX_M4)
        self.uc.mem_map(FLASH, FLASH_LEN)
        self.uc.mem_map(RAM, RAM_LEN)
        self.symbols = {}
        with open(elf_path, "rb") as f:
            elf = ELFFile(f)
            for seg in elf.iter_segments():
                if seg["p_type"] == "PT_LOAD" and seg["p_filesz"]:
                    self.uc.mem_write(seg["p_paddr"], seg.data())
            for sym in elf.get_section_by_name(".symtab").iter_symbols():
                if sym["st_info"]["type"] == "STT_FUNC":
                    self.symbols[sym.name] = sym["st_value"] & ~1
        names = list(self.symbols)
        readable = dict(zip(names, demangle(names)))
        self.starts = sorted((a, readable[n]) for n, a in self.symbols.items())
        self.uc.mem_write(RETURN, b"\xfe\xe7")  # b .
        # CPACR: full access to CP10 and CP11, the FPU (as a firmware's start-up code sets it).
        self.uc.reg_write(A.UC_ARM_REG_C1_C0_2, 0xF << 20)
        self.uc.reg_write(A.UC_ARM_REG_FPEXC, 1 << 30)
        self.cs = Cs(CS_ARCH_ARM, CS_MODE_THUMB | CS_MODE_MCLASS)
        self.decoded = {}
        self.trace = []
        self.uc.hook_add(UC_HOOK_CODE, self._hook)

    def _hook(self, uc, address, size, _):
        self.trace.append((address, size))

    def call(self, name, ints=(), floats=(), doubles=()):
        """Calls `name` (AAPCS-VFP), returns r0 and the instructions it executed."""
        uc = self.uc
        for reg, v in zip((A.UC_ARM_REG_R0, A.UC_ARM_REG_R1, A.UC_ARM_REG_R2, A.UC_ARM_REG_R3), ints):
            uc.reg_write(reg, v & 0xFFFF_FFFF)
        for k, v in enumerate(floats):
            uc.reg_write(getattr(A, f"UC_ARM_REG_S{k}"), struct.unpack("<I", struct.pack("<f", v))[0])
        for k, v in enumerate(doubles):
            uc.reg_write(getattr(A, f"UC_ARM_REG_D{k}"), struct.unpack("<Q", struct.pack("<d", v))[0])
        uc.reg_write(A.UC_ARM_REG_SP, STACK_TOP)
        uc.reg_write(A.UC_ARM_REG_LR, RETURN | 1)
        self.trace = []
        uc.emu_start(self.symbols[name] | 1, RETURN, count=2_000_000)
        r0 = uc.reg_read(A.UC_ARM_REG_R0)
        return (r0 - (1 << 32) if r0 >= 1 << 31 else r0), self.trace

    def function_at(self, address):
        k = bisect.bisect_right(self.starts, (address, "\uffff")) - 1
        return self.starts[k][1] if k >= 0 else "?"

    def account(self, trace):
        """(instructions, estimated cycles, cycles by function) of one call's trace."""
        cycles, by_function = 0, {}
        for k, (address, size) in enumerate(trace):
            if address not in self.decoded:
                insn = next(self.cs.disasm(bytes(self.uc.mem_read(address, size)), address), None)
                self.decoded[address] = (
                    (insn.mnemonic, insn.op_str) if insn else ("?", ""),
                    self.function_at(address),
                )
            (mnemonic, op_str), function = self.decoded[address]
            taken = k + 1 < len(trace) and trace[k + 1][0] != address + size
            c = cost(mnemonic, op_str, taken)
            cycles += c
            by_function[function] = by_function.get(function, 0) + c
        return len(trace), cycles, by_function


def inputs():
    """The criterion bench's 256 instants (crates/armsim-compensator/benches/step.rs): rest to
    2 rad/s in both senses, a third of them holding."""
    for i in range(256):
        x = i / 256
        v = 2.0 * math.sin(x * 12.0) * x * x
        yield 0.6 * math.cos(x * 7.0), v, 0.2 - 0.1 * x, int(i % 3 == 0), 1 if v >= 0 else -1


def build(manifest, target=None):
    args = ["cargo", "build", "--release", "--quiet", "--manifest-path", manifest]
    if target:
        args += ["--target", target]
    env = dict(os.environ)
    env.pop("RUSTFLAGS", None)
    subprocess.run(args, check=True, env=env)


def host_library():
    """The C ABI built for this host, as a shared library for ctypes."""
    build(os.path.join(REPO, "examples/c/Cargo.toml"))
    lib = os.path.join(REPO, "examples/c/target/release/libarmsim_comp_c.a")
    tmp = tempfile.mkdtemp()
    so = os.path.join(tmp, "libarmsim_comp_c.so")
    # The archive's unwind tables name Rust's personality routine; with panic = "abort" nothing
    # unwinds, so a shared library (which must resolve every symbol) gets an empty one.
    stub = os.path.join(tmp, "personality.c")
    with open(stub, "w") as f:
        f.write("void rust_eh_personality(void) {}\n")
    entries = ["armsim_comp_init", "armsim_comp_step", "armsim_comp32_init", "armsim_comp32_step"]
    subprocess.run(["cc", "-shared", "-fPIC", "-o", so, stub] + [f"-Wl,-u,{e}" for e in entries] + [lib, "-lm"],
                   check=True)
    return ctypes.CDLL(so)


def run(blob_path):
    blob = open(blob_path, "rb").read()
    build(os.path.join(REPO, "examples/cortex-m4/Cargo.toml"), TARGET)
    m4 = M4(os.path.join(REPO, f"examples/cortex-m4/target/{TARGET}/release/armsim-comp-m4"))
    host = host_library()
    state = ctypes.create_string_buffer(160 * 8)
    out = {}
    for precision, init, step, ctype in (("f32", "armsim_comp32_init", "armsim_comp32_step", ctypes.c_float),
                                         ("f64", "armsim_comp_init", "armsim_comp_step", ctypes.c_double)):
        m4.uc.mem_write(BLOB, blob)
        m4.uc.mem_write(STATE, bytes(160 * 8))
        rc, _ = m4.call(init, ints=(STATE, BLOB, len(blob)))
        assert rc == 0, f"{init} on the M4: {rc}"
        getattr(host, init).restype = ctypes.c_int32
        rc = getattr(host, init)(state, blob, ctypes.c_size_t(len(blob)))
        assert rc == 0, f"{init} on the host: {rc}"
        fn = getattr(host, step)
        fn.restype = ctypes.c_int32
        fn.argtypes = [ctypes.c_void_p, ctype, ctype, ctype, ctypes.c_int32, ctypes.c_int32, ctypes.c_void_p]
        counts, cycles, by_function, worst = [], [], {}, 0.0
        for tc, v, load, holding, sense in inputs():
            if precision == "f32":
                rc, trace = m4.call(step, ints=(STATE, holding, sense, OUT), floats=(tc, v, load))
                t_m4 = struct.unpack("<f", bytes(m4.uc.mem_read(OUT, 4)))[0]
            else:
                rc, trace = m4.call(step, ints=(STATE, holding, sense, OUT), doubles=(tc, v, load))
                t_m4 = struct.unpack("<d", bytes(m4.uc.mem_read(OUT, 8)))[0]
            assert rc == 0, f"{step} on the M4: {rc}"
            t_host = ctype()
            assert fn(state, tc, v, load, holding, sense, ctypes.addressof(t_host)) == 0
            worst = max(worst, abs(t_m4 - t_host.value))
            n, c, k = m4.account(trace)
            counts.append(n)
            cycles.append(c)
            for key, val in k.items():
                by_function[key] = by_function.get(key, 0) + val
        bound = 1e-6 if precision == "f32" else 1e-12
        assert worst <= bound, f"{precision}: the M4's motor torques differ from the host's by {worst:g} N·m"
        counts.sort()
        cycles.sort()
        calls = len(cycles)
        out[precision] = {
            "calls": calls,
            "instructions": {"min": counts[0], "median": counts[calls // 2], "max": counts[-1]},
            "cycles": {"min": cycles[0], "median": cycles[calls // 2], "max": cycles[-1],
                       "mean": sum(cycles) / calls},
            "cycles_by_function_mean": dict(
                sorted(((k, v / calls) for k, v in by_function.items()), key=lambda kv: -kv[1])
            ),
            "max_abs_difference_from_host_Nm": worst,
            "us_at_100MHz_max": cycles[-1] / 100.0,
            "percent_of_a_1kHz_loop_at_100MHz_max": cycles[-1] / 100.0 / 1000.0 * 100.0,
        }
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("blob", help="a blob from `armsim export-compensator ... --format bin`")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    result = run(a.blob)
    if a.json:
        print(json.dumps(result))
        return
    for precision, r in result.items():
        i, c = r["instructions"], r["cycles"]
        print(f"{precision}: {r['calls']} calls; instructions {i['min']}-{i['max']} (median {i['median']}); "
              f"estimated cycles {c['min']}-{c['max']} (median {c['median']}), "
              f"{r['us_at_100MHz_max']:.1f} µs at 100 MHz, {r['percent_of_a_1kHz_loop_at_100MHz_max']:.2f}% "
              f"of a 1 kHz loop at the most; |T_m(M4) - T_m(host)| <= {r['max_abs_difference_from_host_Nm']:.3g} N·m")
        for name, c in list(r["cycles_by_function_mean"].items())[:8]:
            print(f"  {c:8.1f} cycles a call  {name}")


if __name__ == "__main__":
    sys.exit(main())
