"""examples/dask_denoise.py on a two-worker LocalCluster: every recording of a folder denoised, the
outputs identical to the single-process run (the same script with --no-cluster) and to
`evdenoise filter` of each file."""

import os
import subprocess
import sys

import numpy as np

import evdenoise

CLI = os.environ.get("EVD_CLI", "evdenoise")
EXAMPLE = os.path.join(os.environ.get("EVD_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "../..")), "examples/dask_denoise.py")


def test_dask_run_equals_the_single_process_run_and_the_program(tmp_path):
    recordings = tmp_path / "in"
    recordings.mkdir()
    for seed, geometry in [(1, "120x90"), (2, "64x48"), (3, "160x120"), (4, "120x90")]:
        subprocess.run([CLI, "generate", str(recordings / f"bar-{seed}.aedat4"), "--geometry", geometry, "--duration", "0.4",
                        "--noise-rate", "4", "--seed", str(seed)], check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)

    said = subprocess.run([sys.executable, EXAMPLE, str(recordings), str(tmp_path / "dask"), "--workers", "2"],
                          check=True, capture_output=True, text=True, timeout=300)
    assert "4 recordings on 2 workers" in said.stderr, said.stderr
    subprocess.run([sys.executable, EXAMPLE, str(recordings), str(tmp_path / "alone"), "--no-cluster"],
                   check=True, capture_output=True, timeout=300)

    total_kept = 0
    for name in sorted(os.listdir(recordings)):
        subprocess.run([CLI, "filter", str(recordings / name), str(tmp_path / f"cli-{name}")], check=True,
                       stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        dask, alone, cli = (evdenoise.read(p) for p in (tmp_path / "dask" / name, tmp_path / "alone" / name, tmp_path / f"cli-{name}"))
        assert 0 < len(dask) < len(evdenoise.read(recordings / name))
        for field in "txyp":
            np.testing.assert_array_equal(dask[field], alone[field])
            np.testing.assert_array_equal(dask[field], cli[field])
        total_kept += len(dask)
    assert f"4 recordings" in said.stdout and f"{total_kept} kept" in said.stdout, said.stdout
