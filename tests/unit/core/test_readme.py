"""The README's test command is exactly what CI runs."""

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[3]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"Run the tests:\s*```bash\n(.+?)\n```", readme, re.S)
    assert blocks, "README has no 'Run the tests:' block"
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert blocks[0].strip() in ci
