"""The manifest scripts/test.sh builds the Windows unit tests from
(`tests/win64/unit_manifest.py`): the root package's library, features, dependencies and
profiles, and none of its dev-dependencies, binaries or benches. Checked against the root
Cargo.toml as parsed by tomllib, not against a copy of the generated text, so that a
dependency added to the root shows up here or fails this test.
"""

from __future__ import annotations

import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
sys.path.insert(0, str(ROOT / "tests" / "win64"))
import unit_manifest  # noqa: E402


def root_manifest() -> dict:
    with (ROOT / "Cargo.toml").open("rb") as f:
        return tomllib.load(f)


def test_the_library_keeps_what_it_is_built_with_and_loses_the_dev_dependencies(tmp_path):
    written = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "win64" / "unit_manifest.py"),
         str(ROOT / "Cargo.toml"), str(tmp_path / "crate")],
        capture_output=True, text=True, check=True)
    assert written.stdout.strip() == str(tmp_path / "crate" / "Cargo.toml")
    root = root_manifest()
    with (tmp_path / "crate" / "Cargo.toml").open("rb") as f:
        unit = tomllib.load(f)
    for key in ("name", "version", "edition", "rust-version"):
        assert unit["package"][key] == root["package"][key], key
    assert "default-run" not in unit["package"]  # its binary is not in this package
    assert unit["lib"] == {**root["lib"], "path": str(ROOT / "src" / "lib.rs")}
    assert unit["dependencies"] == root["dependencies"]
    assert unit["features"] == root["features"]
    assert unit["profile"] == root["profile"]
    assert unit["workspace"] == {}
    assert root["dev-dependencies"], "the root has dev-dependencies, so dropping them is tested"
    for dropped in ("dev-dependencies", "bin", "bench"):
        assert dropped not in unit, dropped
    assert (tmp_path / "crate" / "Cargo.lock").read_bytes() == (ROOT / "Cargo.lock").read_bytes()


def test_a_section_it_does_not_know_is_refused_by_name():
    root = root_manifest()
    root["build-dependencies"] = {"cc": "1"}
    with pytest.raises(ValueError, match=r"\['build-dependencies'\] are neither carried nor dropped"):
        unit_manifest.unit_manifest(root, ROOT / "src" / "lib.rs")


def test_a_manifest_without_dependencies_is_refused():
    root = root_manifest()
    del root["dependencies"]
    with pytest.raises(ValueError, match=r"no \[dependencies\] section"):
        unit_manifest.unit_manifest(root, ROOT / "src" / "lib.rs")


def test_a_missing_root_manifest_exits_2_with_its_path(tmp_path):
    missing = tmp_path / "Cargo.toml"
    run = subprocess.run(
        [sys.executable, str(ROOT / "tests" / "win64" / "unit_manifest.py"), str(missing),
         str(tmp_path / "out")],
        capture_output=True, text=True)
    assert run.returncode == 2
    assert str(missing) in run.stderr
