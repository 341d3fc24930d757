#!/usr/bin/env bash
# Memory check of the FMU's shared library as a C master uses it (issue 6): a small C driver
# (written out and compiled with gcc below) dlopens the .so that is in the FMU (valgrind; the
# --asan mode builds a library of its own) and runs CYCLES cycles of
# instantiate / setup / initialise / step / free, with the error paths mixed in (every 10
# cycles: a malformed transmission file failing initialisation, an input-angle jump ending in
# fmi2Discard and a roll-back through a saved FMU state, a serialise/deserialise round trip,
# an fmi2Reset and a second initialisation, NULL and unknown-value-reference calls). It passes
# when every status is the expected one and
#   valgrind memcheck (default): no invalid read/write, no use of uninitialised values, no
#                                definitely/indirectly/possibly lost block;
#   --asan:                      the library built with AddressSanitizer (nightly
#                                -Zsanitizer=address; the driver links the ASan runtime of
#                                that nightly) reports no error and LeakSanitizer no leak.
#
# Usage:  scripts/memcheck.sh [--asan] [CYCLES]     (default CYCLES 1000)
#   valgrind, 1000 cycles: ~100 s on the 2-core CI machine (104 s in session 19's CI) (scripts/test.sh runs this);
#   --asan needs the nightly toolchain (rustup toolchain list); it builds the library into
#   target/asan (a few minutes the first time) and is run by hand.
# Environment: MEMCHECK_VERBOSE=1 prints every message the FMU logs; MEMCHECK_INJECT_LEAK=1
# makes the driver leak one FMU state (a self-test: the check must then fail);
# MEMCHECK_KEEP_LOADED=1 skips the final dlclose, so that leak reports can name functions;
# MEMCHECK_SKIP_BUILD=1 checks the FMU's binary as packaged (target/fmu/IdleRattle.so) instead
# of building and packaging it first (scripts/test.sh, which runs this beside pytest).
# Without valgrind on PATH (and without --asan) it fails, saying how to install it
# (SETUP_VALGRIND=1 bash scripts/setup.sh, which scripts/test.sh does).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "${ROOT}"

mode=valgrind
cycles=1000
for arg in "$@"; do
    case "${arg}" in
    --asan) mode=asan ;;
    [0-9]*) cycles="${arg}" ;;
    *)
        echo "memcheck.sh: unknown argument '${arg}' (use [--asan] [CYCLES])" >&2
        exit 2
        ;;
    esac
done

TARGET_DIR="${CARGO_TARGET_DIR:-${ROOT}/target}"
WORK="${TARGET_DIR}/memcheck"
mkdir -p "${WORK}"

guid="$(grep -o 'guid="[^"]*"' modelDescription/modelDescription.xml | head -1 | cut -d'"' -f2)"
[[ -n "${guid}" ]] || { echo "memcheck.sh: no guid in modelDescription/modelDescription.xml" >&2; exit 1; }
resources_uri="file://${ROOT}/resources"
bad_file="${WORK}/malformed transmission.toml"
sed '0,/backlash_um = /s//backlash_um = -/' resources/reference-transaxle.toml >"${bad_file}"

# --------------------------------------------------------------------------------------------
# The C driver
cat >"${WORK}/driver.c" <<'C_SOURCE'
/* A C master for the memory check: dlopen the FMU binary, run N cycles, check statuses. */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
typedef void (*logger_t)(void *, const char *, int, const char *, const char *, ...);
typedef struct {
    logger_t logger;
    void *allocate;
    void *free_memory;
    void *step_finished;
    void *environment;
} fmi2CallbackFunctions;

enum { OK = 0, WARNING = 1, DISCARD = 2, ERROR = 3 };

static long messages = 0;
static int verbose = 0;
static char last_message[4096];

static void logger(void *env, const char *instance, int status, const char *category,
                   const char *format, ...) {
    char text[4096];
    va_list args;
    (void)env;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    messages++;
    snprintf(last_message, sizeof last_message, "%s", text);
    if (verbose) printf("[%s|%d|%s] %s\n", instance, status, category, text);
}

#define FN(name, ret, ...) typedef ret (*name##_t)(__VA_ARGS__); static name##_t name;
FN(fmi2Instantiate, fmi2Component, const char *, int, const char *, const char *,
   const fmi2CallbackFunctions *, int, int)
FN(fmi2FreeInstance, void, fmi2Component)
FN(fmi2SetupExperiment, fmi2Status, fmi2Component, int, double, double, int, double)
FN(fmi2EnterInitializationMode, fmi2Status, fmi2Component)
FN(fmi2ExitInitializationMode, fmi2Status, fmi2Component)
FN(fmi2Reset, fmi2Status, fmi2Component)
FN(fmi2Terminate, fmi2Status, fmi2Component)
FN(fmi2SetReal, fmi2Status, fmi2Component, const fmi2ValueReference *, size_t, const double *)
FN(fmi2GetReal, fmi2Status, fmi2Component, const fmi2ValueReference *, size_t, double *)
FN(fmi2SetString, fmi2Status, fmi2Component, const fmi2ValueReference *, size_t,
   const char *const *)
FN(fmi2GetString, fmi2Status, fmi2Component, const fmi2ValueReference *, size_t,
   const char **)
FN(fmi2DoStep, fmi2Status, fmi2Component, double, double, int)
FN(fmi2GetFMUstate, fmi2Status, fmi2Component, fmi2FMUstate *)
FN(fmi2SetFMUstate, fmi2Status, fmi2Component, fmi2FMUstate)
FN(fmi2FreeFMUstate, fmi2Status, fmi2Component, fmi2FMUstate *)
FN(fmi2SerializedFMUstateSize, fmi2Status, fmi2Component, fmi2FMUstate, size_t *)
FN(fmi2SerializeFMUstate, fmi2Status, fmi2Component, fmi2FMUstate, char *, size_t)
FN(fmi2DeSerializeFMUstate, fmi2Status, fmi2Component, const char *, size_t, fmi2FMUstate *)

static int failures = 0;
#define EXPECT(call, want)                                                              \
    do {                                                                                \
        fmi2Status got_ = (call);                                                       \
        if (got_ != (want)) {                                                           \
            fprintf(stderr, "cycle %d: %s returned %d, expected %d\n", cycle, #call, got_, \
                    (want));                                                            \
            failures++;                                                                 \
        }                                                                               \
    } while (0)

static void *symbol(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing symbol %s\n", name);
        exit(2);
    }
    return p;
}

/* Value references, looked up by the script from the model description. */
static fmi2ValueReference VR_ANGLE, VR_SPEED, VR_FILE, VR_FILM;

int main(int argc, char **argv) {
    if (argc != 9) {
        fprintf(stderr, "usage: driver LIB GUID RESOURCES_URI BAD_FILE CYCLES VR_ANGLE "
                        "VR_SPEED VR_FILE_AND_FILM\n");
        return 2;
    }
    const char *guid = argv[2], *uri = argv[3], *bad_file = argv[4];
    int cycles = atoi(argv[5]);
    VR_ANGLE = (fmi2ValueReference)atoi(argv[6]);
    VR_SPEED = (fmi2ValueReference)atoi(argv[7]);
    if (sscanf(argv[8], "%u,%u", &VR_FILE, &VR_FILM) != 2) return 2;
    verbose = getenv("MEMCHECK_VERBOSE") != NULL;
    int inject_leak = getenv("MEMCHECK_INJECT_LEAK") != NULL;
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
#define LOAD(name) name = (name##_t)symbol(lib, #name)
    LOAD(fmi2Instantiate); LOAD(fmi2FreeInstance); LOAD(fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationMode); LOAD(fmi2ExitInitializationMode); LOAD(fmi2Reset);
    LOAD(fmi2Terminate); LOAD(fmi2SetReal); LOAD(fmi2GetReal); LOAD(fmi2SetString);
    LOAD(fmi2GetString); LOAD(fmi2DoStep); LOAD(fmi2GetFMUstate); LOAD(fmi2SetFMUstate);
    LOAD(fmi2FreeFMUstate); LOAD(fmi2SerializedFMUstateSize); LOAD(fmi2SerializeFMUstate);
    LOAD(fmi2DeSerializeFMUstate);

    fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
    const double speed = 810.0 * M_PI / 30.0, h = 1e-4;
    const fmi2ValueReference kinematics[2] = {VR_ANGLE, VR_SPEED};
    for (int cycle = 0; cycle < cycles; cycle++) {
        char name[32];
        snprintf(name, sizeof name, "memcheck-%d", cycle);
        fmi2Component c = fmi2Instantiate(name, 1, guid, uri, &callbacks, 0, cycle % 2);
        if (!c) {
            fprintf(stderr, "cycle %d: fmi2Instantiate returned NULL: %s\n", cycle, last_message);
            if (++failures > 3) break;
            continue;
        }
        int kind = cycle % 10;
        if (kind == 3) { /* a malformed file: initialisation fails, then reset and go on */
            EXPECT(fmi2SetString(c, &VR_FILE, 1, &bad_file), OK);
            EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            EXPECT(fmi2EnterInitializationMode(c), OK);
            EXPECT(fmi2ExitInitializationMode(c), ERROR);
            EXPECT(fmi2Reset(c), OK);
        }
        if (kind == 4) { /* NULL and unknown-value-reference calls */
            double x;
            fmi2ValueReference unknown = 999999;
            EXPECT(fmi2GetReal(c, NULL, 1, &x), ERROR);
            EXPECT(fmi2Reset(c), OK);
            EXPECT(fmi2SetReal(c, &unknown, 1, &x), ERROR);
            EXPECT(fmi2Reset(c), OK);
            EXPECT(fmi2SetString(c, &VR_FILE, 1, NULL), ERROR);
            EXPECT(fmi2Reset(c), OK);
        }
        EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        EXPECT(fmi2EnterInitializationMode(c), OK);
        double start[2] = {0.0, speed};
        EXPECT(fmi2SetReal(c, kinematics, 2, start), OK);
        EXPECT(fmi2ExitInitializationMode(c), OK);
        fmi2FMUstate saved = NULL;
        for (int k = 0; k < 5; k++) {
            double t = k * h;
            double in[2] = {speed * t, speed};
            if (kind == 5 && k == 2) {
                EXPECT(fmi2GetFMUstate(c, &saved), OK);
                in[0] += 0.05; /* far beyond the backlash: the films close */
                EXPECT(fmi2SetReal(c, kinematics, 2, in), OK);
                EXPECT(fmi2DoStep(c, t, h, 0), DISCARD);
                EXPECT(fmi2SetFMUstate(c, saved), OK);
                in[0] -= 0.05;
            }
            EXPECT(fmi2SetReal(c, kinematics, 2, in), OK);
            EXPECT(fmi2DoStep(c, t, h, 0), OK);
        }
        double film = 0.0;
        EXPECT(fmi2GetReal(c, &VR_FILM, 1, &film), OK);
        if (!(film > 0.0 && film < 1e-3)) {
            fprintf(stderr, "cycle %d: film %g m\n", cycle, film);
            failures++;
        }
        const char *file = NULL;
        EXPECT(fmi2GetString(c, &VR_FILE, 1, &file), OK);
        if (kind == 7) { /* serialise / deserialise round trip */
            fmi2FMUstate state = NULL, copy = NULL;
            size_t size = 0;
            EXPECT(fmi2GetFMUstate(c, &state), OK);
            EXPECT(fmi2SerializedFMUstateSize(c, state, &size), OK);
            char *bytes = malloc(size);
            EXPECT(fmi2SerializeFMUstate(c, state, bytes, size), OK);
            EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &copy), OK);
            bytes[size / 2] ^= 0x55;
            fmi2FMUstate rejected = NULL;
            EXPECT(fmi2DeSerializeFMUstate(c, bytes, size, &rejected), ERROR);
            free(bytes);
            EXPECT(fmi2Reset(c), OK);
            EXPECT(fmi2SetFMUstate(c, copy), OK);
            EXPECT(fmi2FreeFMUstate(c, &copy), OK);
            EXPECT(fmi2FreeFMUstate(c, &state), OK);
        }
        if (kind == 9) { /* reset and a second run */
            EXPECT(fmi2Reset(c), OK);
            EXPECT(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            EXPECT(fmi2EnterInitializationMode(c), OK);
            EXPECT(fmi2ExitInitializationMode(c), OK);
            EXPECT(fmi2DoStep(c, 0.0, h, 0), OK);
        }
        if (saved) EXPECT(fmi2FreeFMUstate(c, &saved), OK);
        if (inject_leak && cycle == 0) { /* self-test of the checker: a state never freed */
            fmi2FMUstate leaked = NULL;
            EXPECT(fmi2GetFMUstate(c, &leaked), OK);
        }
        if (kind != 7) EXPECT(fmi2Terminate(c), OK);
        fmi2FreeInstance(c);
    }
    printf("driver: %d cycles, %ld log messages, %d failures\n", cycles, messages, failures);
    if (!getenv("MEMCHECK_KEEP_LOADED")) dlclose(lib); /* unloading is part of the test */
    return failures == 0 ? 0 : 1;
}
C_SOURCE

# Value references from the model description (the one table generates it).
vr_of() {
    grep -o "name=\"$1\" valueReference=\"[0-9]*\"" modelDescription/modelDescription.xml |
        head -1 | grep -o '[0-9]*"$' | tr -d '"'
}
vr_angle="$(vr_of 'input_shaft.angle')"
vr_speed="$(vr_of 'input_shaft.speed')"
vr_file="$(vr_of 'transmission_file')"
vr_film="$(vr_of 'mesh\[1\].film_thickness')"
for v in vr_angle vr_speed vr_file vr_film; do
    [[ -n "${!v}" ]] || { echo "memcheck.sh: no value reference for ${v}" >&2; exit 1; }
done
driver_args=("${guid}" "${resources_uri}" "${bad_file}" "${cycles}" "${vr_angle}" "${vr_speed}" "${vr_file},${vr_film}")

start=${SECONDS}
if [[ "${mode}" == "valgrind" ]]; then
    if ! command -v valgrind >/dev/null 2>&1; then
        echo "memcheck.sh: valgrind not found: install it with SETUP_VALGRIND=1 bash scripts/setup.sh" >&2
        exit 1
    fi
    if [[ "${MEMCHECK_SKIP_BUILD:-0}" == "1" ]]; then
        # The binary of the FMU as packaged already (scripts/test.sh: by its set-up, while
        # pytest tests that same FMU beside this check, which must not re-package it under
        # pytest's feet): fmu-build's copy of it, target/fmu/<modelIdentifier>.so.
        model_identifier="$(grep -o 'modelIdentifier="[^"]*"' modelDescription/modelDescription.xml | head -1 | cut -d'"' -f2)"
        lib="${TARGET_DIR}/fmu/${model_identifier}.so"
        [[ -f "${lib}" ]] || {
            echo "memcheck.sh: MEMCHECK_SKIP_BUILD=1 but no packaged binary ${lib} (build it: cargo run --release -p fmu-build)" >&2
            exit 1
        }
    else
        # The binary that ships: fmu-build builds and packages it (for glibc 2.17 when
        # cargo-zigbuild is installed; IDLE_RATTLE_GLIBC chooses) and says where its copy is.
        echo "memcheck.sh: building and packaging the FMU (cargo run --release -p fmu-build)"
        cargo run --release -p fmu-build
        lib="$(cargo run -q --release -p fmu-build -- --print-library-path)"
        [[ -f "${lib}" ]] || { echo "memcheck.sh: fmu-build wrote no ${lib}" >&2; exit 1; }
    fi
    echo "memcheck.sh: checking ${lib} (the FMU's binary)"
    gcc -std=c11 -D_GNU_SOURCE -O1 -g -Wall -Wextra -o "${WORK}/driver" "${WORK}/driver.c" -ldl -lm
    echo "memcheck.sh: valgrind memcheck over ${cycles} cycles"
    status=0
    valgrind --tool=memcheck --leak-check=full --show-leak-kinds=definite,indirect,possible \
        --errors-for-leak-kinds=definite,indirect,possible --track-origins=yes \
        --error-exitcode=42 --log-file="${WORK}/valgrind.log" \
        "${WORK}/driver" "${lib}" "${driver_args[@]}" || status=$?
    grep -E "ERROR SUMMARY|definitely lost|indirectly lost|possibly lost|still reachable|total heap usage" "${WORK}/valgrind.log" || true
else
    toolchain=nightly
    rustup toolchain list | grep -q "^${toolchain}" ||
        { echo "memcheck.sh: --asan needs the ${toolchain} toolchain (rustup toolchain install ${toolchain})" >&2; exit 1; }
    host="$(rustc +${toolchain} -vV | sed -n 's/^host: //p')"
    sysroot="$(rustc +${toolchain} --print sysroot)"
    runtime="$(ls "${sysroot}/lib/rustlib/${host}/lib/"librustc-*_rt.asan.a 2>/dev/null | head -1)"
    [[ -f "${runtime}" ]] || { echo "memcheck.sh: no ASan runtime in ${sysroot}" >&2; exit 1; }
    echo "memcheck.sh: building the library with AddressSanitizer (${toolchain}, target/asan)"
    RUSTFLAGS="-Zsanitizer=address" cargo +${toolchain} build --release --lib \
        --target "${host}" --target-dir "${TARGET_DIR}/asan"
    lib="${TARGET_DIR}/asan/${host}/release/libidle_rattle.so"
    # The driver carries the ASan runtime of the same compiler (the .so expects it in the
    # executable), linked whole so that its interceptors are exported.
    gcc -std=c11 -D_GNU_SOURCE -O1 -g -Wall -o "${WORK}/driver-asan" "${WORK}/driver.c" \
        -Wl,--whole-archive "${runtime}" -Wl,--no-whole-archive -rdynamic \
        -ldl -lm -lpthread -lrt -lstdc++ -lgcc_s
    echo "memcheck.sh: AddressSanitizer + LeakSanitizer over ${cycles} cycles"
    status=0
    ASAN_OPTIONS="detect_leaks=1:abort_on_error=0:exitcode=42" \
        "${WORK}/driver-asan" "${lib}" "${driver_args[@]}" || status=$?
fi
echo "memcheck.sh (${mode}, ${cycles} cycles): exit ${status} in $((SECONDS - start)) s"
exit "${status}"
