#!/usr/bin/env bash
# The randomised call-sequence test of the FMU's C ABI (tests/robustness_fuzz.rs), run long,
# by hand: random orders of every fmi2 function with random arguments (NULL pointers, wrong
# value references, NaN/huge/negative values, states of other instances, corrupted serialised
# states, ...) over several instances; it passes when every call returned a status code (no
# crash, abort or fmi2Fatal) and every interesting outcome was reached.
#
# Usage:  scripts/fuzz.sh [--asan] [CASES]
#   CASES    default 100000 (~3 million calls, ~8 min in release on 2 cores); CI runs 5000
#            (~22 s) through `cargo test --release`.
#   --asan   the same test binary built with AddressSanitizer + LeakSanitizer (nightly
#            toolchain, -Zsanitizer=address, into target/asan: ~5 min the first time), so
#            that an invalid access or a leak in the FFI layer fails the run; default 3000
#            cases (~45 s).
# Environment: PROPTEST_RNG_SEED=n fixes the seed (the default seed is random).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"

asan=0
CASES=""
for arg in "$@"; do
    case "${arg}" in
    --asan) asan=1 ;;
    *) CASES="${arg}" ;;
    esac
done
if [[ -z "${CASES}" ]]; then
    if [[ ${asan} -eq 1 ]]; then CASES="${PROPTEST_CASES:-3000}"; else CASES="${PROPTEST_CASES:-100000}"; fi
fi
[[ "${CASES}" =~ ^[0-9]+$ ]] || { echo "fuzz.sh: CASES must be a number, got '${CASES}'" >&2; exit 2; }
start=${SECONDS}
if [[ ${asan} -eq 1 ]]; then
    rustup toolchain list | grep -q '^nightly' ||
        { echo "fuzz.sh: --asan needs the nightly toolchain (rustup toolchain install nightly)" >&2; exit 1; }
    host="$(rustc +nightly -vV | sed -n 's/^host: //p')"
    echo "fuzz.sh: ${CASES} random call sequences under AddressSanitizer (${host})"
    TARGET_DIR="${CARGO_TARGET_DIR:-${ROOT}/target}"
    RUSTFLAGS="-Zsanitizer=address" PROPTEST_CASES="${CASES}" \
        cargo +nightly test --release --target "${host}" --target-dir "${TARGET_DIR}/asan" \
        --test robustness_fuzz -- --nocapture
else
    echo "fuzz.sh: ${CASES} random call sequences (tests/robustness_fuzz.rs, release)"
    PROPTEST_CASES="${CASES}" cargo test --release --test robustness_fuzz -- --nocapture
fi
echo "fuzz.sh: passed in $((SECONDS - start)) s"
