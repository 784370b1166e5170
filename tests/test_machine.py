"""The machine record: CPU model, precision flags and kind parsed from /proc/cpuinfo text."""

from roboagent_study.machine import cpu_flags, cpu_kind, cpu_model, machine_info

XEON = """processor\t: 0
model name\t: Intel(R) Xeon(R) Platinum 8488C
flags\t\t: fpu avx2 fma avx512f avx512_bf16 amx_bf16 amx_tile
"""
ZEN3 = """model name\t: AMD EPYC 7R13 Processor
flags\t\t: fpu avx2 fma
"""


def test_model_flags_and_kind_from_cpuinfo():
    assert cpu_model(XEON) == "Intel(R) Xeon(R) Platinum 8488C"
    assert cpu_flags(XEON) == ["avx2", "fma", "avx512f", "avx512_bf16", "amx_tile", "amx_bf16"]
    assert cpu_kind(XEON) == "Intel Xeon Platinum (AMX)"
    assert cpu_flags(ZEN3) == ["avx2", "fma"]
    assert cpu_kind(ZEN3) == "AMD EPYC 7R13 (no AVX-512)"
    assert cpu_model("") != ""


def test_machine_info_of_this_machine():
    info = machine_info()
    assert set(info) == {"cpu_model", "cpu_kind", "cpu_flags", "cores", "machine", "python"}
    assert info["cores"] >= 1 and isinstance(info["cpu_flags"], list)
