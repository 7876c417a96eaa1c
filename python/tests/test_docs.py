"""Every ```python block of README.md and docs/*.md runs, each in a fresh interpreter, from a
folder holding a copy of examples/ (as the pages' console blocks run), with the validation
layer on: a page's example that stopped working fails here."""

import os
import re
import shutil
import subprocess
import sys

import pytest

from conftest import ROOT

BLOCK = re.compile(r"^```python\n(.*?)^```", re.S | re.M)


def blocks():
    for page in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        text = page.read_text()
        for m in BLOCK.finditer(text):
            line = text[: m.start()].count("\n") + 1
            yield pytest.param(m.group(1), id=f"{page.relative_to(ROOT)}:{line}")


def test_the_pages_have_python_examples():
    ids = [p.id for p in blocks()]
    assert any(i.startswith("README.md") for i in ids) and any(i.startswith("docs/python.md") for i in ids), ids


@pytest.mark.parametrize("code", list(blocks()))
def test_a_pages_python_example_runs(baker, code, tmp_path):
    shutil.copytree(ROOT / "examples", tmp_path / "examples")
    env = dict(os.environ, BUMPBAKE_VALIDATION="1")
    p = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, env=env, timeout=300)
    assert p.returncode == 0, p.stderr
