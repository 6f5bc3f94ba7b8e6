"""MPI from Python (docs/python.md "MPI"): under `mpirun -n 2 python3 script.py` montecarlo and
sweep split their work across the ranks through the on-demand MPI module, and rank 0 gets the
CLI's bytes; without a launcher nothing of MPI is loaded."""

import os
import shutil
import subprocess
import sys

import pytest

import formpursuit as fp
from conftest import read_csv, same

MODULE = os.path.join(os.path.dirname(fp.__file__), "libformpursuit_mpi.so")

SCRIPT = r'''
import sys
import formpursuit as fp
out = sys.argv[1]
mc = fp.montecarlo(None, 700, seed=5, w_dist="uniform:-2:5", out=out + "/mc.csv")
sw = fp.sweep(None, "w_3", [-3.0, 0.5, 6.0, 1.25], simulate=True, out=out + "/sweep.csv")
print(f"rank {mc.rank} of {mc.ranks} root {mc.root} rows {len(mc.values)} sweep {len(sw.values)}")
if mc.root:
    import numpy as np
    np.save(out + "/mc.npy", mc.values)
    np.save(out + "/sweep.npy", sw.values)
    print("p_stable", mc.summary["p_stable"].hex(), "ranks", mc.summary["ranks"])
'''


def launch_env():
    # mpirun as root (CI, containers) needs these; --oversubscribe: 2 ranks on any core count.
    return {**os.environ, "OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1"}


@pytest.mark.skipif(shutil.which("mpirun") is None, reason="mpirun not installed")
@pytest.mark.skipif(not os.path.exists(MODULE), reason="built without MPI (no libformpursuit_mpi.so)")
def test_two_ranks_from_python_give_the_cli_bytes(cli, tmp_path):
    script = tmp_path / "script.py"
    script.write_text(SCRIPT)
    r = subprocess.run(["timeout", "-k", "10", "300", "mpirun", "--allow-run-as-root", "--oversubscribe", "-n", "2",
                        sys.executable, str(script), str(tmp_path)],
                       capture_output=True, text=True, env=launch_env())
    assert r.returncode == 0, r.stdout + r.stderr
    assert "rank 0 of 2 root True rows 700 sweep 4" in r.stdout, r.stdout
    assert "rank 1 of 2 root False rows 0 sweep 0" in r.stdout, r.stdout
    assert "ranks 2" in r.stdout
    # The files rank 0 wrote are the CLI's (one process) byte for byte, and so are the arrays.
    cli("montecarlo", "--samples", 700, "--seed", 5, "--w-dist", "uniform:-2:5", "--out", tmp_path / "cli-mc.csv")
    cli("sweep", "--param", "w_3", "--values=-3,0.5,6,1.25", "--simulate", "--out", tmp_path / "cli-sweep.csv")
    assert (tmp_path / "mc.csv").read_bytes() == (tmp_path / "cli-mc.csv").read_bytes()
    assert (tmp_path / "sweep.csv").read_bytes() == (tmp_path / "cli-sweep.csv").read_bytes()
    import numpy as np
    assert same(np.load(tmp_path / "mc.npy"), read_csv(tmp_path / "cli-mc.csv")[1])
    assert same(np.load(tmp_path / "sweep.npy"), read_csv(tmp_path / "cli-sweep.csv")[1])


def loaded_libraries(code, env):
    r = subprocess.run([sys.executable, "-c", code + "\nprint(open('/proc/self/maps').read())"],
                       capture_output=True, text=True, env={**os.environ, **env})
    return r


def test_without_a_batch_under_a_launcher_nothing_of_mpi_is_loaded():
    # Even with a launcher's variable set, analyze and simulate never load the MPI module.
    r = loaded_libraries("import formpursuit as fp; fp.analyze(); fp.simulate(t_end=0.1)",
                         {"OMPI_COMM_WORLD_SIZE": "2"})
    assert r.returncode == 0, r.stderr
    assert "libmpi" not in r.stdout and "libformpursuit_mpi" not in r.stdout


def test_a_missing_module_under_a_launcher_is_a_clear_error():
    r = loaded_libraries("import formpursuit as fp; fp.montecarlo(None, 10)",
                         {"OMPI_COMM_WORLD_SIZE": "2", "FORMPURSUIT_MPI_MODULE": "/nonexistent/libformpursuit_mpi.so"})
    assert r.returncode != 0
    assert "runs under an MPI launcher (OMPI_COMM_WORLD_SIZE is set) but the MPI module cannot be loaded" in r.stderr
    assert "FORMPURSUIT_MPI=0" in r.stderr
    # FORMPURSUIT_MPI=0: one process, whatever the environment says.
    ok = loaded_libraries("import formpursuit as fp; print(fp.montecarlo(None, 10).ranks)",
                          {"OMPI_COMM_WORLD_SIZE": "2", "FORMPURSUIT_MPI": "0",
                           "FORMPURSUIT_MPI_MODULE": "/nonexistent/libformpursuit_mpi.so"})
    assert ok.returncode == 0, ok.stderr
    assert "libmpi" not in ok.stdout
