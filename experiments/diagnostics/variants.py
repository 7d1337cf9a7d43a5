"""Whether a run's files depend on the machine: the same short run under each library variant, compared.

A numerical library may pick its code by what the CPU offers: OpenBLAS its kernel (``OPENBLAS_CORETYPE``),
numpy its SIMD loops (``NPY_DISABLE_CPU_FEATURES``), numba the instructions it compiles for
(``NUMBA_CPU_NAME``), glibc's maths functions their FMA or AVX2 builds (``GLIBC_TUNABLES``). Each may give
another last bit, and a chaotic system such as robots pushing seeds turns that bit into another trajectory.
This command runs the same replication (the reference setting's first, ``--duration`` simulated seconds)
once per variant, each in a fresh process with that variable set, and compares with the first, as found:

- **run**: the replication's records as the oracle digests them (``timeseries.csv``, ``encounters.csv`` and
  the recorded poses, ``experiments.diagnostics.oracle``);
- **MuJoCo alone**: the same world stepped with seeded random wheel and gripper controls and no
  controller, IR or measure of the project's; it tells what MuJoCo's own maths calls do under a variant;
- **IR**: the IR model's precomputed weights and a set of readings, the project's own maths before it
  reaches MuJoCo.

Runs on two cores in about as many minutes as there are variants (the numba variant compiles anew)::

    python -m experiments.diagnostics.variants [--duration 300] [--json out/variants.json]

Exits non-zero when a variant that the README says leaves the files alone changed them.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

# (name, environment overrides, whether the project promises the same files under it)
VARIANTS: tuple[tuple[str, dict[str, str], bool], ...] = (
    ("as found", {}, True),
    ("OpenBLAS kernel Prescott", {"OPENBLAS_CORETYPE": "Prescott"}, True),
    ("OpenBLAS kernel Haswell", {"OPENBLAS_CORETYPE": "Haswell"}, True),
    ("OpenBLAS kernel SkylakeX", {"OPENBLAS_CORETYPE": "SkylakeX"}, True),
    ("OpenBLAS on 1 thread", {"OPENBLAS_NUM_THREADS": "1"}, True),
    ("numpy without AVX-512", {"NPY_DISABLE_CPU_FEATURES": "X86_V4 AVX512_ICL AVX512_SPR"}, True),
    ("numpy at its baseline (SSE4.2)", {"NPY_DISABLE_CPU_FEATURES": "X86_V3 X86_V4 AVX512_ICL AVX512_SPR"},
     True),
    ("numba for a generic x86-64", {"NUMBA_CPU_NAME": "generic"}, True),
    ("glibc without AVX-512", {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX512F"}, True),
    ("glibc without FMA and AVX2 (its avx build)", {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F"},
     False),
    ("glibc at its baseline (its sse2 build)", {"GLIBC_TUNABLES": "glibc.cpu.hwcaps=-AVX2,-FMA,-AVX512F,-AVX"},
     False),
)

def _digest(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for array in arrays:
        h.update(np.ascontiguousarray(array).tobytes())
    return h.hexdigest()[:16]


def probe(duration: float) -> dict[str, str]:
    """This process's maths variant and the digests of its run, MuJoCo-alone stepping and IR lobe and fit (in
    a fresh process)."""
    import mujoco

    from experiments.diagnostics import oracle
    from experiments.runner.replication import replication_world
    from mjsim.ir import IRParameters, Lobe, WallResponse

    experiment = oracle.reference_experiment(duration)
    digests = {"run": hashlib.sha256("".join(oracle.run_digests(duration).values()).encode()).hexdigest()[:16]}

    world, _, _ = replication_world(experiment, 0)
    model, data = world.model, world.data
    rng = np.random.default_rng(0)
    low, high = model.actuator_ctrlrange[:, 0], model.actuator_ctrlrange[:, 1]
    for _ in range(round(duration / 0.02)):
        data.ctrl[:] = low + (high - low) * rng.random(model.nu)
        mujoco.mj_step(model, data, nstep=round(0.02 / model.opt.timestep))
    digests["MuJoCo alone"] = _digest(data.qpos, data.qvel)

    lobe = Lobe.from_camera(model, model.camera(f"{world.robot_prefixes[0]}ir_2").id,
                            IRParameters().lobe_sigma_deg)
    response = WallResponse.fit(lobe)
    digests["IR"] = _digest(lobe.weights, np.array([response.scale, response.threshold, response.offset_mm,
                                                    response.gain_log_sd]))
    from mjsim.numerics import maths_variant

    return {"maths variant": maths_variant(), **digests}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--duration", type=float, default=300.0, help="simulated seconds (default 300)")
    parser.add_argument("--json", type=Path, help="also write the table here")
    parser.add_argument("--probe", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.probe:
        print(json.dumps(probe(args.duration)))
        return 0

    results, broken = [], []
    for name, overrides, promised in VARIANTS:
        env = {**os.environ, **overrides}
        done = subprocess.run([sys.executable, "-m", "experiments.diagnostics.variants", "--probe",
                               "--duration", str(args.duration)], env=env, capture_output=True, text=True, check=False)
        if done.returncode:
            print(f"{name}: the probe failed: {done.stderr.strip().splitlines()[-1:]}", file=sys.stderr)
            return 1
        digests = json.loads(done.stdout.strip().splitlines()[-1])
        variant = digests.pop("maths variant")
        same = {part: digests[part] == results[0]["digests"][part] for part in digests} if results else \
            {part: True for part in digests}
        results.append({"variant": name, "environment": overrides, "maths_variant": variant, "promised": promised,
                        "digests": digests, "same": same})
        print(f"{name:44s} ({variant}) " + "  ".join(f"{part}: {'same' if ok else 'DIFFERS'}"
                                                    for part, ok in same.items()), flush=True)
        if promised and not same["run"]:
            broken.append(name)
    if args.json:
        args.json.parent.mkdir(parents=True, exist_ok=True)
        args.json.write_text(json.dumps({"duration_s": args.duration, "variants": results}, indent=1))
    groups: dict[str, list[str]] = {}
    for result in results:
        groups.setdefault(result["digests"]["run"], []).append(result["variant"])
    print(f"{len(groups)} different records among {len(results)} variants:")
    for digest, names in groups.items():
        print(f"  {digest}: {', '.join(names)}")
    if broken:
        print("the records changed under: " + ", ".join(broken), file=sys.stderr)
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
