"""The README's Python example runs as written (in a folder of its own, where it writes its .lanim)."""

from __future__ import annotations

import os
import re

from conftest import ROOT


def test_the_readme_python_example_runs_as_written(tmp_path, capsys):
    (example,) = re.findall(r"```python\n(.*?)```", (ROOT / "README.md").read_text(), flags=re.S)[:1]
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(example, "README.md", "exec"), {})
    finally:
        os.chdir(cwd)
    printed = capsys.readouterr().out.splitlines()
    assert printed[0].startswith("CompressedClip('127_14' from '127_14.acl.sjson' (acl, 0.01 m per unit)")
    assert printed[1].startswith("ErrorReport(max ") and (tmp_path / "walk.lanim").is_file()
