"""The CPU's model name and instruction-set features, from /proc/cpuinfo (no ROS, no torch).

Why: the opt-in bfloat16 encoder (cotracker3/encoder_precision) is fast only where the CPU
computes in bfloat16 (AVX512-BF16 dot products, Intel AMX tiles, Arm BF16). Elsewhere oneDNN
emulates it: on an AVX2-only AMD EPYC the encoder took 44.2 s per frame in bfloat16 against
0.78 s in float32. The tracker refuses bfloat16 on such a CPU (cotracker3.py,
check_encoder_precision) and the benchmark prints the CPU with its figures.
"""

from dataclasses import dataclass

CPUINFO_PATH = "/proc/cpuinfo"

# Flags that give bfloat16 arithmetic, with the flags each one needs besides itself.
BFLOAT16_UNITS = {
    "avx512_bf16": (),  # x86 AVX512-BF16 dot products (Cooper Lake, Sapphire Rapids, Zen 4)
    "amx_bf16": ("amx_tile",),  # x86 AMX bfloat16 tiles (Sapphire Rapids and later)
    "bf16": (),  # Arm BF16 (Armv8.6, e.g. Neoverse V1/V2)
}
# The vector features shown in a summary (of dozens of flags, those that decide the speed).
SIMD_FLAGS = ("sse4_2", "avx", "avx2", "fma", "avx512f", "avx512_vnni", "avx512_bf16",
              "amx_tile", "amx_bf16", "amx_int8", "asimd", "sve", "bf16")


@dataclass(frozen=True)
class CpuInfo:
    """Model name and feature flags of the first processor listed in /proc/cpuinfo."""

    model: str
    flags: frozenset

    @property
    def bfloat16_units(self):
        """Sorted names of the bfloat16 units present (empty: bfloat16 would be emulated)."""
        return sorted(unit for unit, needs in BFLOAT16_UNITS.items()
                      if unit in self.flags and all(n in self.flags for n in needs))

    def summary(self):
        """One line, e.g. 'AMD EPYC (avx avx2 fma; no bfloat16 units)'."""
        simd = " ".join(f for f in SIMD_FLAGS if f in self.flags) or "no SIMD flags read"
        units = self.bfloat16_units
        return "%s (%s; %s)" % (self.model, simd, "bfloat16 units: " + " ".join(units)
                                if units else "no bfloat16 units")


def parse_cpuinfo(text):
    """CpuInfo of /proc/cpuinfo's text (x86 'model name'/'flags', Arm 'Features')."""
    model, flags = "", None
    for line in text.splitlines():
        key, sep, value = line.partition(":")
        if not sep:
            continue
        key, value = key.strip().lower(), value.strip()
        if key in ("model name", "cpu model", "hardware") and not model:
            model = value
        elif key in ("flags", "features") and flags is None:
            flags = frozenset(value.split())
    return CpuInfo(model or "unknown CPU", flags or frozenset())


def read_cpu_info(path=None):
    """CpuInfo of this machine; model 'unknown CPU (...)' and no flags when unreadable."""
    path = path or CPUINFO_PATH
    try:
        with open(path) as f:
            return parse_cpuinfo(f.read())
    except OSError as err:
        return CpuInfo("unknown CPU (%s unreadable: %s)" % (path, err.strerror), frozenset())
