"""CPU model and bfloat16 units from /proc/cpuinfo texts (no ROS, no torch)."""

import pytest

from point_tracking import cpu_features
from point_tracking.cpu_features import parse_cpuinfo, read_cpu_info


@pytest.mark.parametrize("name, model, units", [
    ("amd_epyc_avx2", "AMD EPYC", []),
    ("xeon_sapphire_rapids", "Intel(R) Xeon(R) Platinum 8480+", ["amx_bf16", "avx512_bf16"]),
    ("xeon_cooper_lake", "Intel(R) Xeon(R) Platinum 8380H", ["avx512_bf16"]),
    ("xeon_ice_lake", "Intel(R) Xeon(R) Gold 6338", []),
    ("amx_without_tiles", "Intel(R) Xeon(R) test", []),
    ("arm_neoverse_v1", "unknown CPU", ["bf16"]),
    ("empty", "unknown CPU", []),
])
def test_model_and_bfloat16_units_of_sample_cpuinfo_texts(cpuinfo, name, model, units):
    info = parse_cpuinfo(cpuinfo(name))
    assert info.model == model
    assert info.bfloat16_units == units
    # Reading the file gives the same as parsing its text.
    assert read_cpu_info() == info


def test_summary_names_the_model_the_vector_features_and_the_bfloat16_units(cpuinfo):
    assert (parse_cpuinfo(cpuinfo("amd_epyc_avx2")).summary()
            == "AMD EPYC (sse4_2 avx avx2 fma; no bfloat16 units)")
    assert parse_cpuinfo(cpuinfo("xeon_sapphire_rapids")).summary().endswith(
        "amx_tile amx_bf16 amx_int8; bfloat16 units: amx_bf16 avx512_bf16)")


def test_only_the_first_processor_is_read():
    text = "model name : A\nflags : avx2\n\nmodel name : B\nflags : avx512_bf16\n"
    info = parse_cpuinfo(text)
    assert info.model == "A" and info.flags == frozenset({"avx2"})


def test_an_unreadable_cpuinfo_gives_an_unknown_cpu_without_features(tmp_path, monkeypatch):
    monkeypatch.setattr(cpu_features, "CPUINFO_PATH", str(tmp_path / "missing"))
    info = read_cpu_info()
    assert info.model.startswith("unknown CPU (") and "missing" in info.model
    assert info.flags == frozenset() and info.bfloat16_units == []
