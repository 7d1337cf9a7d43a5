"""The oracle: a short reference run gives the pinned files, bit for bit (experiments.diagnostics.oracle)."""

import pytest

from experiments.diagnostics import oracle


def test_the_reference_run_gives_the_pinned_files():
    expected = oracle.pinned()
    if expected is None:
        pytest.skip(f"no oracle is pinned for {oracle.key()} (the digests hold for one MuJoCo version and C "
                    f"library maths build); pin one with: {oracle.REGENERATE}")
    digests = oracle.run_digests()
    differ = [name for name in expected if digests.get(name) != expected[name]]
    assert not differ, (f"{', '.join(differ)} moved: if the change is meant to move trajectories, run the "
                        f"fidelity guard (pytest -m slow), then: {oracle.REGENERATE}")


def test_a_machine_with_another_maths_build_finds_no_oracle(tmp_path, monkeypatch):
    path = tmp_path / "oracle.json"
    oracle.write({"poses": "0" * 64}, path)
    assert oracle.pinned(path) == {"poses": "0" * 64}
    here = oracle.key()
    monkeypatch.setenv("GLIBC_TUNABLES", "glibc.cpu.hwcaps=-AVX2,-FMA,-FMA4,-AVX")
    if oracle.key() == here:
        pytest.skip(f"this machine's maths build ({here['maths_variant']}) has no other to fall back to")
    assert oracle.pinned(path) is None
