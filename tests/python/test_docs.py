"""docs/python.md's worked example, run as written (in a fresh folder), so it cannot rot."""
import os
import re

from conftest import SCENES, SOURCE


def test_every_python_block_of_the_python_docs_runs(tmp_path, monkeypatch):
    text = open(os.path.join(SOURCE, "docs", "python.md")).read()
    blocks = re.findall(r"```python\n(.*?)```", text, re.S)
    assert blocks, "docs/python.md has no python block"
    monkeypatch.chdir(tmp_path)
    for block in blocks:
        exec(compile(block, "docs/python.md", "exec"), {"SCENES": SCENES, "__name__": "__docs__"})
    assert (tmp_path / "convergence.png").stat().st_size > 0
    assert (tmp_path / "fitted-mitsuba" / "material.xml").exists()
