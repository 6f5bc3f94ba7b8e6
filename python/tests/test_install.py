"""The install step: `export PYTHONPATH=build/python` is enough, also for an interpreter
without Debian's package folders (a pyenv python3 of the same version)."""

import os
import subprocess
import sys

import formpursuit as fp


def test_an_interpreter_without_the_debian_folders_borrows_them():
    # -S: no site module, so Debian's dist-packages (where NumPy is) are not on sys.path: the
    # situation of a pyenv python3 first on PATH. PYTHONPATH still finds the package.
    package_dir = os.path.dirname(os.path.dirname(fp.__file__))
    code = ("import sys; assert not any('dist-packages' in p for p in sys.path); "
            "import formpursuit as fp, numpy; "
            "print(numpy.__file__); print(fp.simulate(t_end=1).summary['final_error'].hex())")
    r = subprocess.run([sys.executable, "-S", "-c", code], capture_output=True, text=True,
                       env={**os.environ, "PYTHONPATH": package_dir})
    assert r.returncode == 0, r.stderr
    numpy_file, final_error = r.stdout.split()
    assert "dist-packages" in numpy_file
    # The same library, the same numbers: bit for bit what this interpreter computes.
    assert final_error == fp.simulate(t_end=1).summary["final_error"].hex()
