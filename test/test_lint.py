"""The tree passes ``ruff check`` with the rules in ``ruff.toml`` (so its ``noqa`` markers mean something)."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def ruff_command() -> list[str]:
    beside = Path(sys.executable).with_name("ruff")
    if beside.is_file():
        return [str(beside)]
    if shutil.which("ruff"):
        return ["ruff"]
    pytest.fail("ruff is not installed (it is a declared test dependency)")


def test_ruff_finds_nothing():
    proc = subprocess.run(ruff_command() + ["check", "--no-cache", "--output-format", "concise", "crossmodal_ros", "test"],
                          cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr


def test_an_unused_noqa_is_a_finding(tmp_path):
    bad = tmp_path / "bad.py"
    bad.write_text("import os  # noqa: BLE001\n\nprint(os.sep)\n")
    proc = subprocess.run(ruff_command() + ["check", "--no-cache", "--config", str(REPO / "ruff.toml"), str(bad)],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1 and "RUF100" in proc.stdout
