"""``import cdpr`` loads no plotting, scipy or QP backend: they are imported where they are used."""

from __future__ import annotations

import subprocess
import sys


def test_import_cdpr_is_lean():
    code = ("import sys, cdpr; "
            "print(sorted(m for m in ('matplotlib', 'matplotlib.pyplot', 'scipy', 'scipy.stats',"
            " 'scipy.optimize', 'qpsolvers') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_plt_proxy_is_pyplot():
    import matplotlib.pyplot

    from cdpr.figures import plt, pyplot

    assert pyplot() is matplotlib.pyplot
    fig, _ = plt.subplots()
    assert isinstance(fig, matplotlib.pyplot.Figure)
    plt.close(fig)
