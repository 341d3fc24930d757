#!/usr/bin/env bash
# The performance benchmark of issue 5, in one run, printed as one table:
#   1. cargo bench --bench hot_path   (criterion: one evaluation, one substep per mode, wall
#                                      time per simulated second per mode)
#   2. cargo bench --bench accuracy   (wall time per simulated second with the accuracy of
#                                      each mode against a converged reference)
#   3. the FMU through fmpy           (scripts/bench_fmu.py: 1e-4 s and 1e-3 s communication
#                                      steps, share of the time outside fmi2DoStep, accuracy)
#      and through a compiled master  (cargo bench --bench fmu_master: the same loop from Rust
#                                      with the `fmi` importer crate, which separates the FMU's
#                                      own cost outside doStep from Python's)
#   4. the SciPy peer                 (scripts/scipy_peer.py: same equations with solve_ivp,
#                                      accuracy against the same reference, FMU/peer ratio)
#   5. linear cost and allocations    (cargo test --release --test no_alloc -- --include-ignored:
#                                      1, 10, 60 s simulated, resident memory, the counting
#                                      allocator's tests of advance and fmi2DoStep)
# Every timing is a median of several runs; the machine (nproc, lscpu), its load and the
# core's clock at the start and after each part (clocks.txt) are printed with the table
# (scripts/bench_table.py), and after it the targets of issue 5, each
# judged "met" or "MISSED" on this run's figures alone. Results also go to target/bench/.
#
# Use: bash scripts/bench.sh            (about 5–8 minutes on 2 cores, with the builds)
#      BENCH_QUICK=1 bash scripts/bench.sh   (shorter windows, fewer repeats: a smoke run)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"
TARGET_DIR="${CARGO_TARGET_DIR:-${ROOT}/target}"
OUT="${TARGET_DIR}/bench"
mkdir -p "${OUT}"
PYTHON="${IDLE_RATTLE_PYTHON:-${ROOT}/.venv/bin/python}"
[[ -x "${PYTHON}" ]] || { echo "bench: no Python venv at ${PYTHON} (run scripts/setup.sh)" >&2; exit 1; }

if [[ "${BENCH_QUICK:-0}" == 1 ]]; then
    ACC_ARGS=(--quick --repeats 1); FMU_ARGS=(--settle 0.05 --window 0.1 --repeats 1)
    MASTER_ARGS=(--quick --repeats 1)
    PEER_ARGS=(--settle 0.01 --window 0.01 --tolerances 1e-9 --repeats 1 --peer-repeats 1)
else
    ACC_ARGS=(--repeats 3); FMU_ARGS=(--settle 0.2 --window 0.5 --repeats 5)
    MASTER_ARGS=(--repeats 5)
    PEER_ARGS=(--settle 0.05 --window 0.05 --tolerances 1e-8,1e-9,1e-10 --repeats 5 --peer-repeats 3)
fi

phase() { printf '\n==> bench: %s\n' "$*" >&2; }

# The core's clock under load (substep_timing's chain of dependent additions, about 0.1 s) at
# a boundary between two parts, appended to clocks.txt as `at=LABEL mode=clock clock=GHz`: on
# a shared host the clock moves within a run, so each part is read at the clocks around it.
probe_clock() {
    local line
    line=$(cargo bench --quiet --bench substep_timing -- clock 2> /dev/null) || line="mode=clock clock=nan"
    echo "at=$1 ${line}" | tee -a "${OUT}/clocks.txt" >&2
}

phase "machine"
{
    echo "nproc: $(nproc)"
    lscpu | grep -E '^(Model name|CPU\(s\)|Thread\(s\) per core|CPU max MHz|L2 cache|L3 cache)' || true
    echo "load average before: $(cut -d' ' -f1-3 /proc/loadavg)"
    echo "rustc: $(rustc --version)"
    echo "git: $(git rev-parse --short HEAD 2>/dev/null || echo '?')$(git diff --quiet 2>/dev/null || echo ' (with uncommitted changes)')"
} | tee "${OUT}/machine.txt" >&2

: > "${OUT}/clocks.txt"
probe_clock start

phase "criterion (cargo bench --bench hot_path)"
cargo bench --bench hot_path >&2
probe_clock after-criterion

phase "short samples (cargo bench --bench substep_timing)"
# The substep again as the low percentiles of many short samples (robust to bursts of load
# from elsewhere), and the core's clock under load (a chain of dependent additions).
: > "${OUT}/substep_timing.txt"
for mode in production thesis; do
    cargo bench --bench substep_timing -- "${mode}" | tee -a "${OUT}/substep_timing.txt" >&2
done

phase "accuracy (cargo bench --bench accuracy)"
cargo bench --bench accuracy -- "${ACC_ARGS[@]}" --json "${OUT}/accuracy.json" >&2
probe_clock after-accuracy

phase "FMU (cargo run --release -p fmu-build)"
cargo run --release -p fmu-build >&2
FMU="${IDLE_RATTLE_FMU:-${TARGET_DIR}/fmu/IdleRattle.fmu}"

phase "FMU through a compiled master (cargo bench --bench fmu_master)"
IDLE_RATTLE_FMU="${FMU}" cargo bench --bench fmu_master -- "${MASTER_ARGS[@]}" --json "${OUT}/fmu_master.json" >&2
probe_clock after-fmu-master

phase "FMU through fmpy (scripts/bench_fmu.py)"
"${PYTHON}" scripts/bench_fmu.py --fmu "${FMU}" "${FMU_ARGS[@]}" --json "${OUT}/fmu.json" >&2
probe_clock after-fmpy

phase "SciPy peer (scripts/scipy_peer.py)"
"${PYTHON}" scripts/scipy_peer.py --fmu "${FMU}" "${PEER_ARGS[@]}" --json "${OUT}/peer.json" >&2
probe_clock after-peer

phase "linear cost, flat memory, no allocation (cargo test --release --test no_alloc -- --include-ignored)"
# 1, 10 and 60 s simulated (thread CPU time, each span beside fresh 1 s runs), the resident
# memory's growth, and the counting allocator's tests of Simulation::advance and fmi2DoStep.
# A failure is reported in the targets table rather than stopping the run.
if cargo test --release --test no_alloc -- --include-ignored --nocapture --test-threads 1 \
    > "${OUT}/no_alloc.txt" 2>&1; then
    echo "no_alloc status: passed" >> "${OUT}/no_alloc.txt"
else
    echo "no_alloc status: FAILED" >> "${OUT}/no_alloc.txt"
fi
grep -E "^test |spans |test result|no_alloc status" "${OUT}/no_alloc.txt" >&2 || true
probe_clock after-linear-cost

echo "load average after: $(cut -d' ' -f1-3 /proc/loadavg)" >> "${OUT}/machine.txt"

phase "table"
"${PYTHON}" scripts/bench_table.py "${OUT}" "${TARGET_DIR}/criterion"
