"""Where things are: the repository, the packaged FMU, the ``idle-rattle`` CLI, the data.

Every location can be overridden by an environment variable (the same ones that
``source scripts/setup.sh`` exports): ``IDLE_RATTLE_ROOT``, ``IDLE_RATTLE_FMU``,
``IDLE_RATTLE_CLI``; ``CARGO_TARGET_DIR`` moves the default FMU and CLI locations.
"""

from __future__ import annotations

import os
from pathlib import Path

#: The examples directory (this package's parent).
EXAMPLES_DIR = Path(__file__).resolve().parent.parent
#: Shipped input data (the sample trace).
DATA_DIR = EXAMPLES_DIR / "data"
#: The synthetic sample trace (time + speed in rpm).
SAMPLE_TRACE = DATA_DIR / "sample_trace.csv"


def repo_root() -> Path:
    """The repository root (``IDLE_RATTLE_ROOT`` or the parent of examples/)."""
    env = os.environ.get("IDLE_RATTLE_ROOT")
    return Path(env).resolve() if env else EXAMPLES_DIR.parent


def target_dir() -> Path:
    """Cargo's target directory (``CARGO_TARGET_DIR`` or ``<root>/target``)."""
    env = os.environ.get("CARGO_TARGET_DIR")
    if env:
        path = Path(env)
        return path if path.is_absolute() else repo_root() / path
    return repo_root() / "target"


def fmu_path() -> Path:
    """The packaged FMU (``IDLE_RATTLE_FMU`` or ``<target>/fmu/IdleRattle.fmu``)."""
    env = os.environ.get("IDLE_RATTLE_FMU")
    return Path(env).resolve() if env else target_dir() / "fmu" / "IdleRattle.fmu"


def cli_path() -> Path:
    """The ``idle-rattle`` command-line tool (``IDLE_RATTLE_CLI`` or the release build)."""
    env = os.environ.get("IDLE_RATTLE_CLI")
    return Path(env).resolve() if env else target_dir() / "release" / "idle-rattle"


def reference_transmission() -> Path:
    """The reference transaxle definition shipped in the repository's resources/."""
    return repo_root() / "resources" / "reference-transaxle.toml"


def require_fmu(path: Path | None = None) -> Path:
    """The FMU path, or a FileNotFoundError that says how to build it."""
    path = Path(path) if path is not None else fmu_path()
    if not path.is_file():
        raise FileNotFoundError(
            f"FMU not found at {path}: build it with `bash scripts/setup.sh` "
            "(or `cargo run --release -p fmu-build`), or set IDLE_RATTLE_FMU"
        )
    return path
