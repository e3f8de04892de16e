"""What every command pays before it flies: the modules a run imports.

scipy (about 0.3 s of imports here, scipy.integrate half a second) is needed only by the
airframe tools and the escape bound's closed forms; a plain run must not import it, nor a
comparison, whose escape bounds are integrated without it. Checked on the modules loaded, not
on time.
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


COMPARE_PROBE = """
import sys
from uavform.cli import main
code = main(["compare", sys.argv[1], "--no-plots", "--force", "--out", sys.argv[2]])
print(code, sorted({name.split(".")[0] for name in sys.modules} & {"scipy", "dask"}))
"""


def test_a_comparison_with_its_escape_bounds_imports_no_scipy(tmp_path):
    out = subprocess.run([sys.executable, "-c", COMPARE_PROBE, str(ROOT / "scenarios" / "paper_b.yaml"),
                          str(tmp_path / "compare")], capture_output=True, text=True, check=True, cwd=ROOT)
    code, *modules = out.stdout.splitlines()[-1].split()
    assert code == "0" and " ".join(modules) == "[]"
    assert "the escape bound" in (tmp_path / "compare" / "report.md").read_text()
