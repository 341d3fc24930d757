#!/usr/bin/env bash
# Full check of IdleRattle, as CI runs it (.ci/run):
#   set-up (scripts/setup.sh: system packages, .venv, the FMU), then
#   cargo fmt --check, cargo clippy -D warnings, cargo test --release --workspace (all test
#   binaries even when one fails: --no-fail-fast),
#   and the fmpy-driven pytest suite on target/fmu/IdleRattle.fmu.
# Every check runs even when an earlier one failed; the exit status is non-zero when any
# failed, and the last line summarises.
# Environment:
#   SKIP_CLIPPY=1   skip clippy (local speed)
#   PYTEST_ARGS     extra pytest arguments, e.g. PYTEST_ARGS='-m "not physics"' or '-k rollback'
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"

phase() { printf '\n==> test: %s\n' "$*"; }

# Set-up failing means nothing else can run meaningfully: stop here.
phase "set-up (scripts/setup.sh)"
bash scripts/setup.sh

results=()
failed=0
run_check() {
    local name="$1"
    shift
    phase "${name}: $*"
    local start=${SECONDS}
    if "$@"; then
        results+=("${name}=ok($((SECONDS - start))s)")
    else
        results+=("${name}=FAILED($((SECONDS - start))s)")
        failed=1
    fi
}

run_check fmt cargo fmt --all -- --check
if [[ "${SKIP_CLIPPY:-0}" == "1" ]]; then
    results+=("clippy=skipped")
else
    run_check clippy cargo clippy --all-targets -- -D warnings
fi
run_check cargo-test cargo test --release --workspace --no-fail-fast
# shellcheck disable=SC2086  # PYTEST_ARGS is deliberately word-split
eval "pytest_extra=(${PYTEST_ARGS:-})"
run_check pytest "${ROOT}/.venv/bin/python" -m pytest tests/python -q "${pytest_extra[@]}"

printf '\n'
if [[ ${failed} -eq 0 ]]; then
    echo "scripts/test.sh: ALL CHECKS PASSED: ${results[*]}"
else
    echo "scripts/test.sh: SOME CHECKS FAILED: ${results[*]}"
fi
exit "${failed}"
