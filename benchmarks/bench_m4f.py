"""Benchmark (not a test): ``--trig poly`` against newlib's sinf/cosf on a Cortex-M4F.

    python benchmarks/bench_m4f.py [--robot puma560] [--calls 200]

Needs arm-none-eabi-gcc with newlib and qemu-system-arm (Debian: gcc-arm-none-eabi
libnewlib-arm-none-eabi qemu-system-arm); prints what is missing and exits 0 without them.

The float C of one robot, emitted twice (``--trig libm`` and ``--trig poly``), is compiled with
``-mcpu=cortex-m4 -mthumb -mfloat-abi=hard -mfpu=fpv4-sp-d16 -O2`` against newlib (libm's
sinf/cosf) into a bare-metal program for QEMU's mps2-an386 board (Cortex-M4 with FPU), which
exits through semihosting. QEMU runs it one instruction per translation block and logs each
block executed (``-singlestep -d exec,nochain``), so the log's line count is the number of
instructions executed; a run of C calls is subtracted from one of 2C (start-up and set-up
cancel), and the difference divided by C. Counted per call: one angle's sin and cos (newlib's sinf and cosf, or the
emitted sincos) and the whole ``<robot>_jacobian``, less the loop's own instructions. Angles are uniform in [-3, 3] rad.
Instruction counts are exact and repeatable; cycles differ by instruction (VFP divides and
square roots take 14 cycles), which a count does not show.
"""
from __future__ import annotations

import argparse
import pathlib
import shutil
import subprocess
import sys
import tempfile

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from derive.codegen.build import build_unit  # noqa: E402
from derive.codegen.emit import emit  # noqa: E402
from derive.codegen.options import Options  # noqa: E402
from derive.spec.load import load_spec  # noqa: E402

CC = "arm-none-eabi-gcc"
QEMU = "qemu-system-arm"
CFLAGS = ["-mcpu=cortex-m4", "-mthumb", "-mfloat-abi=hard", "-mfpu=fpv4-sp-d16", "-O2",
          "-std=c99", "-Wall", "-Wextra", "-Werror", "-Wdouble-promotion", "-ffunction-sections"]
ANGLES = 64

LINKER_SCRIPT = """
MEMORY {
    FLASH (rx) : ORIGIN = 0x00000000, LENGTH = 0x00400000
    RAM (rwx)  : ORIGIN = 0x20000000, LENGTH = 0x00400000
}
SECTIONS {
    .text : { KEEP(*(.vectors)) *(.text*) *(.rodata*) . = ALIGN(4); } > FLASH
    .ARM.exidx : { *(.ARM.exidx*) } > FLASH
    _sidata = LOADADDR(.data);
    .data : { _sdata = .; *(.data*) . = ALIGN(4); _edata = .; } > RAM AT > FLASH
    .bss : { _sbss = .; *(.bss*) *(COMMON) . = ALIGN(4); _ebss = .; } > RAM
    _estack = ORIGIN(RAM) + LENGTH(RAM);
}
"""

# reset: FPU on, .data copied, .bss zeroed, main, semihosting exit
STARTUP = r"""
extern unsigned int _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void reset(void);

__attribute__((section(".vectors"), used))
static void *const vectors[2] = {&_estack, (void *)reset};

static void semihosting_exit(int code)
{
    static unsigned int block[2];
    block[0] = code == 0 ? 0x20026u : 0x20023u;      /* ADP_Stopped_ApplicationExit */
    block[1] = (unsigned int)code;
    register unsigned int r0 __asm__("r0") = 0x20u;  /* SYS_EXIT_EXTENDED */
    register unsigned int *r1 __asm__("r1") = block;
    __asm__ volatile("bkpt 0xab" : : "r"(r0), "r"(r1) : "memory");
    for (;;) {
    }
}

void reset(void)
{
    unsigned int *src = &_sidata, *dst = &_sdata;
    *(volatile unsigned int *)0xE000ED88u |= 0xFu << 20;   /* CPACR: CP10, CP11 full access */
    __asm__ volatile("dsb\n\tisb");
    while (dst < &_edata) *dst++ = *src++;
    for (dst = &_sbss; dst < &_ebss; ) *dst++ = 0u;
    semihosting_exit(main());
}
"""

MAIN = r"""
#include <math.h>
#include "%(name)s.c"

static float qs[%(angles)d][%(n)d];
volatile float sink;

int main(void)
{
    unsigned int s = 2463534242u;
    int i, k, r;
    float J[6 * %(n)d];
    for (i = 0; i < %(angles)d; ++i)
        for (k = 0; k < %(n)d; ++k) {
            s ^= s << 13; s ^= s >> 17; s ^= s << 5;
            qs[i][k] = -3.0F + 6.0F * (float)(s >> 8) / 16777216.0F;
        }
    for (r = 0; r < CALLS; ++r) {
        const float *q = qs[r %% %(angles)d];
#if MEASURE_LOOP
        sink = q[r %% %(n)d];
#elif MEASURE_JACOBIAN
        %(name)s_jacobian(q, J);
        sink = J[r %% (6 * %(n)d)];
#elif TRIG_POLY
        const %(name)s_sincos_pair p = %(name)s_sincos(q[r %% %(n)d]);
        sink = p.s + p.c;
#else
        sink = sinf(q[r %% %(n)d]) + cosf(q[r %% %(n)d]);
#endif
    }
    (void)J;
    return 0;
}
"""


def build(tmp: pathlib.Path, tag: str, defines: list[str]) -> pathlib.Path:
    elf = tmp / f"{tag}.elf"
    subprocess.run([CC, *CFLAGS, *defines, "-I", str(tmp / "src"), "-nostartfiles",
                    "--specs=nosys.specs", "-Wl,--gc-sections", "-T", str(tmp / "m4f.ld"),
                    str(tmp / "startup.c"), str(tmp / "main.c"), "-o", str(elf), "-lm"],
                   check=True, capture_output=True, text=True)
    return elf


def instructions(elf: pathlib.Path) -> int:
    log = elf.with_suffix(".log")
    subprocess.run([QEMU, "-M", "mps2-an386", "-nographic", "-monitor", "none", "-serial",
                    "none", "-semihosting-config", "enable=on,target=native", "-singlestep",
                    "-d", "exec,nochain", "-D", str(log), "-kernel", str(elf)],
                   check=True, capture_output=True, timeout=600)
    with open(log, "rb") as fh:
        count = sum(1 for line in fh if line.startswith(b"Trace"))
    log.unlink()
    return count


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--robot", default="puma560")
    ap.add_argument("--calls", type=int, default=200)
    args = ap.parse_args()
    missing = [t for t in (CC, QEMU) if not shutil.which(t)]
    if missing:
        print(f"bench_m4f: skipped, not on PATH: {', '.join(missing)}")
        return 0
    spec = load_spec(str(ROOT / "robots" / f"{args.robot}.yaml"))
    unit = build_unit(spec)
    cache: dict = {}
    per_call: dict[str, float] = {}
    with tempfile.TemporaryDirectory(prefix="derive-m4f-") as tmpdir:
        tmp = pathlib.Path(tmpdir)
        (tmp / "m4f.ld").write_text(LINKER_SCRIPT)
        (tmp / "startup.c").write_text(STARTUP)
        (tmp / "main.c").write_text(MAIN % {"name": unit.name, "n": spec.n, "angles": ANGLES})
        for trig in ("libm", "poly"):
            src = tmp / "src"
            if src.exists():
                shutil.rmtree(src)
            src.mkdir()
            for fname, text in emit(unit, Options(scalar="float", trig=trig), ("c",),
                                    cache=cache).items():
                (src / fname).write_text(text)
            for what, flag in (("loop", "2"), ("sin+cos of one angle", "0"),
                               (f"{unit.name}_jacobian", "1")):
                counts = []
                for calls in (args.calls, 2 * args.calls):
                    defines = [f"-DCALLS={calls}", f"-DMEASURE_JACOBIAN={int(flag == '1')}",
                               f"-DMEASURE_LOOP={int(flag == '2')}",
                               f"-DTRIG_POLY={int(trig == 'poly')}"]
                    counts.append(instructions(build(tmp, f"{trig}_{flag}_{calls}", defines)))
                per_call[f"{what}, {trig}"] = (counts[1] - counts[0]) / args.calls
    loop = per_call["loop, libm"]
    version = subprocess.run([CC, "--version"], capture_output=True, text=True).stdout
    print(f"## Cortex-M4F instructions per call ({version.splitlines()[0]}, newlib libm, "
          f"{' '.join(CFLAGS[:5])}; qemu mps2-an386, {args.calls} calls)")
    print(f"(the benchmark loop's own {loop:.0f} instructions per call subtracted)")
    for what in ("sin+cos of one angle", f"{unit.name}_jacobian"):
        libm, poly = per_call[f"{what}, libm"] - loop, per_call[f"{what}, poly"] - loop
        print(f"{what}: newlib sinf/cosf {libm:.0f}, --trig poly {poly:.0f} "
              f"(poly/newlib = {poly / libm:.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
