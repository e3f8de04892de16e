"""What every command pays before it flies: the modules a run imports.

scipy (about 0.3 s of imports here) is needed only by the escape bound's reports and the
airframe tools; a plain run must not import it. Checked on the modules loaded, not on time.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

PROBE = """
import sys
from uavform.cli import main
code = main(["run", sys.argv[1], "--model", sys.argv[3], "--no-plots", "--force", "--out", sys.argv[2]])
print(code, sorted({name.split(".")[0] for name in sys.modules} & {"scipy", "matplotlib", "dask"}))
"""


@pytest.mark.parametrize("level", ["double-integrator", "jsbsim"])
def test_a_run_without_figures_imports_no_scipy_matplotlib_or_dask(tmp_path, level):
    out = subprocess.run([sys.executable, "-c", PROBE, str(ROOT / "scenarios" / "paper_b.yaml"), str(tmp_path / "run"), level],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout.splitlines()[-1].split()
    assert out[0] == "0"
    assert " ".join(out[1:]) == "[]"
