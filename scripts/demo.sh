#!/usr/bin/env bash
# The main job of IdleRattle (issue 4): build and package the FMU, then run the thesis's
# first vehicle case (reference transaxle, 810 rpm idle, oil 39.4 °C, 11 DOF, 1.0 s) through
# fmpy with a progress bar, and write the figures, out/summary.csv and out/report.html.
#
# Use:  bash scripts/demo.sh [ARGS...]      ARGS go to examples/idle_case.py, e.g.
#       bash scripts/demo.sh --duration 2   (a longer run)
#       bash scripts/demo.sh --quick        (0.4 s, for a smoke test)
# Environment:
#   OUT=DIR          output directory (default out/ in the repository; `--out DIR` among the
#                    ARGS does the same; a relative DIR is taken from the directory the
#                    script was called from)
#   DEMO_SKIP_SETUP=1  do not run scripts/setup.sh (the venv and the FMU exist already)
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CALLER_DIR="${PWD}"
cd "${ROOT}"
OUT="${OUT:-${ROOT}/out}"
# An --out among the arguments sets the output directory too (so that the check at the end
# looks where the run wrote); the others go to idle_case.py as they are.
args=()
while [[ $# -gt 0 ]]; do
    case "$1" in
        --out)
            [[ $# -ge 2 ]] || { echo "demo: --out needs a directory" >&2; exit 2; }
            OUT="$2"
            shift 2
            ;;
        --out=*)
            OUT="${1#--out=}"
            shift
            ;;
        *)
            args+=("$1")
            shift
            ;;
    esac
done
[[ "${OUT}" == /* ]] || OUT="${CALLER_DIR}/${OUT}"
started=${SECONDS}

phase() { printf '\n==> demo: %s\n' "$*"; }

if [[ "${DEMO_SKIP_SETUP:-0}" == "1" ]]; then
    phase "set-up skipped (DEMO_SKIP_SETUP=1)"
else
    phase "set-up: venv and FMU (scripts/setup.sh)"
    bash scripts/setup.sh
fi
PYTHON="${IDLE_RATTLE_PYTHON:-${ROOT}/.venv/bin/python}"
[[ -x "${PYTHON}" ]] || { echo "demo: ${PYTHON} not found (run scripts/setup.sh)" >&2; exit 1; }

# The CLI marks the meshing/rolling frequencies on the spectra (idle-rattle inspect --json).
phase "command-line tool (cargo build --release --bin idle-rattle)"
cargo build --release --bin idle-rattle

phase "case 1: reference transaxle, 810 rpm, 39.4 °C, 11 DOF -> ${OUT}"
"${PYTHON}" examples/idle_case.py --out "${OUT}" "${args[@]}"

for f in summary.csv report.html; do
    [[ -f "${OUT}/${f}" ]] || { echo "demo: ${OUT}/${f} was not written" >&2; exit 1; }
done
phase "done in $((SECONDS - started)) s: open ${OUT}/report.html in a browser"
