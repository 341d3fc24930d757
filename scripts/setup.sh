#!/usr/bin/env bash
# Set-up for IdleRattle on a Debian 12 machine with a Rust toolchain and python3 (>= 3.11):
#   1. system packages (only the missing ones; apt-get update first),
#   2. the Python virtual environment .venv with the pinned requirements.txt, their
#      dependencies pinned by constraints.txt (pip runs only when either file or the Python
#      version changed); among them zig and cargo-zigbuild, which fmu-build finds in .venv/bin,
#   3. the Rust standard library for x86_64-pc-windows-gnu (rustup target add), so that the
#      FMU carries a Windows binary too (linked with MinGW-w64, a Debian package of step 1),
#   4. the FMU: `cargo run --release -p fmu-build` -> target/fmu/IdleRattle.fmu, its Linux
#      binary linked against glibc 2.17 (cargo zigbuild), and binaries/win64/IdleRattle.dll.
# Idempotent, and quick when everything is in place.
#
# Use:  bash scripts/setup.sh         (prints where the venv python and the FMU are)
#       source scripts/setup.sh       (the same, then exports IDLE_RATTLE_ROOT,
#                                      IDLE_RATTLE_PYTHON and IDLE_RATTLE_FMU to the caller)
# Environment:
#   SETUP_VALGRIND=1   also install valgrind (optional; for memory checks of the cdylib)
#   SETUP_SKIP_APT=1   do not touch system packages (e.g. a machine without apt)
#   SETUP_SKIP_FMU=1   do not build the FMU
#   SETUP_WIN64=0      no Windows binary: neither MinGW-w64 nor the Rust target are installed
#                      and the FMU is built with `--win64 no`
#   SETUP_WINE=1       also install Wine (wine64), which tests/python/test_fmu_win64.py runs
#                      the Windows binary under
#   SETUP_REQUIRE_WIN64=1  fail when the Windows target cannot be installed
#                      instead of building the FMU without the Windows binary, with a warning

# --- sourced: run the set-up in a child bash (so `set -e` applies fully and the caller's
# shell options stay untouched), then export the paths.
if [[ "${BASH_SOURCE[0]}" != "${0}" ]]; then
    _ir_setup_script="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)/$(basename "${BASH_SOURCE[0]}")"
    bash "${_ir_setup_script}" || return $?
    IDLE_RATTLE_ROOT="$(cd "$(dirname "${_ir_setup_script}")/.." && pwd)"
    IDLE_RATTLE_PYTHON="${IDLE_RATTLE_ROOT}/.venv/bin/python"
    IDLE_RATTLE_FMU="${IDLE_RATTLE_FMU:-${CARGO_TARGET_DIR:-${IDLE_RATTLE_ROOT}/target}/fmu/IdleRattle.fmu}"
    export IDLE_RATTLE_ROOT IDLE_RATTLE_PYTHON IDLE_RATTLE_FMU
    unset _ir_setup_script
    return 0
fi

set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"

VENV="${ROOT}/.venv"
VENV_PYTHON="${VENV}/bin/python"
REQUIREMENTS="${ROOT}/requirements.txt"
CONSTRAINTS="${ROOT}/constraints.txt"
STAMP="${VENV}/.requirements.sha256"
TARGET_DIR="${CARGO_TARGET_DIR:-${ROOT}/target}"
FMU="${TARGET_DIR}/fmu/IdleRattle.fmu"

# Keep in step with `rust-version` in Cargo.toml.
RUST_MINIMUM=1.89

# Debian packages: libclang-dev for bindgen (fmi-sys), binutils for nm/objdump (export-table
# checks), gcc and libc6-dev for the C masters of scripts/memcheck.sh and
# fmu-build/tests/panic_guard.rs. python3-venv only when this python3 cannot create a venv by
# itself.
REQUIRED_DEBS=(libclang-dev binutils gcc libc6-dev)
# The Windows binary of the FMU: MinGW-w64's linker (and C compiler, for the Windows C master
# of tests/python/test_fmu_win64.py); Wine to run that master, only with SETUP_WINE=1.
WIN64=${SETUP_WIN64:-1}
WIN64_TARGET=x86_64-pc-windows-gnu
if [[ "${WIN64}" == "1" ]]; then
    REQUIRED_DEBS+=(gcc-mingw-w64-x86-64)
fi

phase() { printf '\n==> setup: %s\n' "$*"; }
fail() {
    printf 'setup: ERROR: %s\n' "$*" >&2
    exit 1
}

# Tools installed per user (rustup) may be missing from PATH in a non-login shell.
if ! command -v cargo >/dev/null 2>&1 && [[ -x "${HOME}/.cargo/bin/cargo" ]]; then
    export PATH="${HOME}/.cargo/bin:${PATH}"
fi
command -v cargo >/dev/null 2>&1 ||
    fail "cargo not found on PATH: install a Rust toolchain >= ${RUST_MINIMUM} with rustup (https://rustup.rs; Debian's own rustc is too old)"
# The oldest Rust the dependencies accept (Cargo.toml `rust-version`); Debian 12's packaged
# rustc 1.63 cannot read this Cargo.lock.
rust_version="$(rustc --version 2>/dev/null | awk '{print $2}')"
if ! printf '%s\n%s\n' "${RUST_MINIMUM}" "${rust_version%%-*}" | sort -V -C; then
    fail "rustc ${rust_version:-(none)} is older than ${RUST_MINIMUM}, the oldest the dependencies accept: install a current toolchain with rustup (https://rustup.rs), e.g. \`rustup default stable\`"
fi
command -v python3 >/dev/null 2>&1 || fail "python3 not found on PATH (Python >= 3.11 is required)"
python3 -c 'import sys; sys.exit(0 if sys.version_info >= (3, 11) else 1)' ||
    fail "python3 is $(python3 --version 2>&1); Python >= 3.11 is required (numpy 2.4)"

# ---------------------------------------------------------------------------------------------
phase "system packages"
debs=("${REQUIRED_DEBS[@]}")
if [[ "${SETUP_VALGRIND:-0}" == "1" ]]; then
    debs+=(valgrind)
fi
if [[ "${SETUP_WINE:-0}" == "1" ]]; then
    debs+=(wine64)
fi
if ! python3 -c 'import ensurepip, venv' >/dev/null 2>&1; then
    debs+=(python3-venv)
fi
if [[ "${SETUP_SKIP_APT:-0}" == "1" ]]; then
    echo "SETUP_SKIP_APT=1: not checking ${debs[*]}"
elif ! command -v dpkg >/dev/null 2>&1; then
    echo "no dpkg on this machine: not checking ${debs[*]} (install the equivalents by hand)"
else
    missing=()
    for deb in "${debs[@]}"; do
        # The status alone (`dpkg -s | grep -q` would end the pipe early on a long entry,
        # and with pipefail dpkg's SIGPIPE made an installed package read as missing).
        if [[ "$(dpkg-query -W -f='${Status}' "${deb}" 2>/dev/null)" != "install ok installed" ]]; then
            missing+=("${deb}")
        fi
    done
    if [[ ${#missing[@]} -eq 0 ]]; then
        echo "already installed: ${debs[*]}"
    else
        echo "installing: ${missing[*]}"
        sudo_cmd=()
        if [[ "$(id -u)" != "0" ]]; then
            command -v sudo >/dev/null 2>&1 || fail "not root and no sudo: apt-get install ${missing[*]} by hand"
            sudo_cmd=(sudo)
        fi
        export DEBIAN_FRONTEND=noninteractive
        "${sudo_cmd[@]}" apt-get update -q
        "${sudo_cmd[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
    fi
fi

# ---------------------------------------------------------------------------------------------
phase "python virtual environment (${VENV})"
if [[ -x "${VENV_PYTHON}" ]] && ! "${VENV_PYTHON}" -c 'import sys' >/dev/null 2>&1; then
    echo "existing .venv is broken (its python does not run): recreating it"
    rm -rf "${VENV}"
fi
if [[ ! -x "${VENV_PYTHON}" ]]; then
    echo "creating .venv with $(python3 --version 2>&1)"
    python3 -m venv "${VENV}"
fi
# The stamp covers the requirements and the interpreter, so a new python re-runs pip.
wanted_hash="$({
    cat "${REQUIREMENTS}" "${CONSTRAINTS}"
    "${VENV_PYTHON}" -c 'import sys; print(sys.version)'
} | sha256sum | cut -d' ' -f1)"
if [[ -f "${STAMP}" && "$(cat "${STAMP}")" == "${wanted_hash}" ]]; then
    echo "requirements unchanged since the last install (stamp ${STAMP}): skipping pip"
else
    echo "installing requirements.txt (constraints.txt pins their dependencies)"
    rm -f "${STAMP}"
    # pip in a temporary directory of its own, removed afterwards: pip 23.2 leaves one
    # pip-unpack-* directory per downloaded wheel in TMPDIR (56 here, 230 MB per set-up).
    pip_tmp="$(mktemp -d "${TMPDIR:-/tmp}/idlerattle-pip.XXXXXX")"
    status=0
    TMPDIR="${pip_tmp}" "${VENV_PYTHON}" -m pip install --disable-pip-version-check --no-input -q \
        -r "${REQUIREMENTS}" -c "${CONSTRAINTS}" || status=$?
    rm -rf "${pip_tmp}"
    (( status == 0 )) || { echo "setup: pip install failed (exit ${status})" >&2; exit "${status}"; }
    printf '%s\n' "${wanted_hash}" >"${STAMP}"
fi

# ---------------------------------------------------------------------------------------------
win64_flag=(--win64 no)
if [[ "${WIN64}" != "1" ]]; then
    phase "Windows target: skipped (SETUP_WIN64=0)"
else
    phase "Windows target (${WIN64_TARGET}) for the FMU's Windows binary"
    if rustc --print target-libdir --target "${WIN64_TARGET}" 2>/dev/null | xargs -r ls 2>/dev/null | grep -q '^libstd-'; then
        echo "already installed: the Rust standard library for ${WIN64_TARGET}"
        win64_flag=(--win64 yes)
    elif command -v rustup >/dev/null 2>&1 && rustup target add "${WIN64_TARGET}"; then
        win64_flag=(--win64 yes)
    elif [[ "${SETUP_REQUIRE_WIN64:-0}" == "1" ]]; then
        fail "could not install the Rust target ${WIN64_TARGET} (\`rustup target add ${WIN64_TARGET}\`; SETUP_REQUIRE_WIN64=1)"
    else
        echo "setup: WARNING: could not install the Rust target ${WIN64_TARGET} (rustup target add ${WIN64_TARGET}): the FMU is built without its Windows binary" >&2
    fi
fi

# ---------------------------------------------------------------------------------------------
if [[ "${SETUP_SKIP_FMU:-0}" == "1" ]]; then
    phase "FMU: skipped (SETUP_SKIP_FMU=1)"
else
    phase "FMU (cargo run --release -p fmu-build -- ${win64_flag[*]})"
    cargo run --release -p fmu-build -- "${win64_flag[@]}"
    [[ -f "${FMU}" ]] || fail "fmu-build finished but ${FMU} does not exist"
fi

phase "done"
echo "venv python: ${VENV_PYTHON}"
echo "FMU:         ${FMU}"
