"""Fixtures shared by the cotracker3 tests (pytest loads this file for every test here)."""

import pytest


@pytest.fixture(scope="module")
def active_network():
    """A random CoTracker3 network (seed 1, 2 threads) whose update heads move the tracks.

    The published initialisation (std 1e-3) barely moves the tracks; larger heads make
    comparisons between two computations sensitive (several px of motion and visibly changing
    logits). Much larger ones (0.05) make this random network chaotic: any rounding is
    amplified.
    """
    import torch
    from point_tracking.cotracker3_model import CoTrackerThreeOnline
    torch.manual_seed(1)
    torch.set_num_threads(2)
    model = CoTrackerThreeOnline().eval()
    with torch.no_grad():
        model.updateformer.flow_head.weight.normal_(std=0.02)
        model.updateformer.vis_conf_head.weight.normal_(std=0.02)
    return model


# /proc/cpuinfo excerpts (the first processor; flags trimmed to those that matter here).
CPUINFO_SAMPLES = {
    # This project's build machine: AVX2, no AVX-512, no bfloat16 units.
    "amd_epyc_avx2": "processor\t: 0\nvendor_id\t: AuthenticAMD\nmodel name\t: AMD EPYC\n"
                     "flags\t\t: fpu sse sse2 ssse3 fma sse4_1 sse4_2 avx f16c avx2 bmi2 "
                     "sha_ni vaes vpclmulqdq\n\nprocessor\t: 1\nmodel name\t: AMD EPYC\n",
    # Sapphire Rapids: AVX512-BF16 and AMX.
    "xeon_sapphire_rapids": "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Platinum 8480+\n"
                            "flags\t\t: fpu sse4_2 avx avx2 fma avx512f avx512_vnni "
                            "avx512_bf16 amx_bf16 avx512_fp16 amx_tile amx_int8\n",
    # Cooper Lake: AVX512-BF16 without AMX.
    "xeon_cooper_lake": "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Platinum 8380H\n"
                        "flags\t\t: fpu sse4_2 avx avx2 fma avx512f avx512_vnni avx512_bf16\n",
    # Ice Lake: AVX-512 without any bfloat16 unit.
    "xeon_ice_lake": "processor\t: 0\nmodel name\t: Intel(R) Xeon(R) Gold 6338\n"
                     "flags\t\t: fpu sse4_2 avx avx2 fma avx512f avx512_vnni\n",
    # A kernel that lists amx_bf16 but not amx_tile (no usable tiles).
    "amx_without_tiles": "model name\t: Intel(R) Xeon(R) test\nflags\t\t: avx2 amx_bf16\n",
    # Arm Neoverse V1 (Graviton3): 'Features', no model name.
    "arm_neoverse_v1": "processor\t: 0\nBogoMIPS\t: 2100.00\nFeatures\t: fp asimd aes crc32 "
                       "atomics fphp asimdhp sve asimdbf16 bf16 i8mm\nCPU part\t: 0xd40\n",
    "empty": "",
}


@pytest.fixture
def cpuinfo(monkeypatch, tmp_path):
    """use(name): this test sees CPUINFO_SAMPLES[name] as /proc/cpuinfo; returns its text."""
    from point_tracking import cpu_features

    def use(name):
        path = tmp_path / ("cpuinfo_" + name)
        path.write_text(CPUINFO_SAMPLES[name])
        monkeypatch.setattr(cpu_features, "CPUINFO_PATH", str(path))
        return CPUINFO_SAMPLES[name]
    return use
