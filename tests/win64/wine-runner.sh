#!/usr/bin/env bash
# Cargo runner for the x86_64-pc-windows-gnu target: runs a Windows test executable under Wine,
# so that `cargo test --lib --target x86_64-pc-windows-gnu` runs the library's unit tests as a
# Windows program (scripts/test.sh, check `win64-unit`). Cargo calls it as
#   wine-runner.sh EXE [ARGS...]
# (CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUNNER). It puts the bcryptprimitives.dll stand-in that
# Wine 8 lacks (tests/win64/bcryptprimitives_shim.c) beside EXE, uses the Wine prefix
# <target>/wine-prefix, and silences Wine's own diagnostics.
set -euo pipefail
ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
exe="$1"
shift
wine="${IDLE_RATTLE_WINE:-$(command -v wine64 || echo /usr/lib/wine/wine64)}"
[[ -x "${wine}" ]] || { echo "wine-runner.sh: Wine (wine64) not found; scripts/setup.sh installs it with SETUP_WINE=1" >&2; exit 127; }
shim="$(dirname "${exe}")/bcryptprimitives.dll"
if [[ ! -f "${shim}" || "${shim}" -ot "${ROOT}/tests/win64/bcryptprimitives_shim.c" ]]; then
    x86_64-w64-mingw32-gcc -std=c99 -O2 -Wall -Wextra -Werror -shared -o "${shim}" \
        "${ROOT}/tests/win64/bcryptprimitives_shim.c" -ladvapi32
fi
export WINEPREFIX="${WINEPREFIX:-${CARGO_TARGET_DIR:-${ROOT}/target}/wine-prefix}"
export WINEDEBUG="${WINEDEBUG:--all}"
exec "${wine}" "${exe}" "$@"
