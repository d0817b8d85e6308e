"""Every ```python block of README.md and docs/guide/python.md runs, from the repository's root."""

import os
import re

import pytest

PAGES = ["README.md", "docs/guide/python.md"]


def blocks(text):
    return re.findall(r"^```python\n(.*?)^```", text, flags=re.S | re.M)


@pytest.mark.parametrize("page", PAGES)
def test_the_python_blocks_run(page, root, monkeypatch):
    found = blocks((root / page).read_text())
    assert found, f"{page} has no python block"
    monkeypatch.chdir(root)
    for code in found:
        exec(compile(code, page, "exec"), {"__name__": "__doc__"})
