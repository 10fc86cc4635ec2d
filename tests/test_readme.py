"""The README's Python blocks run verbatim, in order, in a fresh interpreter (so they cannot drift)."""

from __future__ import annotations

import re
import subprocess
import sys
import textwrap
from pathlib import Path

README = Path(__file__).resolve().parents[1] / "README.md"
BLOCKS = re.findall(r"^```python\n(.*?)^```", README.read_text(), re.M | re.S)

RUNNER = textwrap.dedent('''
    import sys
    blocks = {blocks!r}
    for k, code in enumerate(blocks):
        try:
            exec(compile(code, f"README block {{k + 1}}", "exec"), globals())
        except Exception:
            print(f"README block {{k + 1}} of {{len(blocks)}} failed:\\n{{code}}", file=sys.stderr)
            raise
    print("ran", len(blocks), "blocks")
''')


def test_readme_has_python_blocks():
    assert len(BLOCKS) >= 5


def test_readme_python_blocks_run_in_order(tmp_path):
    script = tmp_path / "readme_blocks.py"
    script.write_text(RUNNER.format(blocks=BLOCKS))
    out = subprocess.run([sys.executable, str(script)], cwd=tmp_path, capture_output=True,
                         text=True, timeout=900, env={"MPLBACKEND": "Agg", **_env()})
    assert out.returncode == 0, out.stderr[-4000:]
    assert f"ran {len(BLOCKS)} blocks" in out.stdout


def _env() -> dict[str, str]:
    import os

    return {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
