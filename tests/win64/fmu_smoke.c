/*
 * fmu_smoke: a minimal FMI 2.0 co-simulation master in plain C, compiled for Linux (against
 * binaries/linux64/IdleRattle.so) and with MinGW-w64 for Windows (against
 * binaries/win64/IdleRattle.dll, run under Wine), so that tests/python/test_fmu_win64.py can
 * check that the Windows binary computes what the Linux one does.
 *
 * It declares the few FMI 2.0 types it needs itself (fmi2TypesPlatform.h: fmi2Real is double,
 * fmi2Boolean and fmi2Status are int, value references are unsigned int), so it builds with
 * nothing but a C compiler.
 *
 * usage: fmu_smoke LIBRARY RESOURCE_URI GUID INPUT_FILE [panic]
 *
 * INPUT_FILE (text): "n_inputs n_outputs n_rows", then the n_inputs input value references,
 * the n_outputs Real output value references, then n_rows rows "t u_1 ... u_n_inputs": the
 * communication points and the inputs applied from each (the call sequence of
 * tests/python/conftest.py's Slave: setupExperiment(t_0), enterInitializationMode, the
 * inputs of row 0, exitInitializationMode, then per k: the inputs of row k and
 * doStep(t_k, t_{k+1} - t_k)).
 *
 * Standard output: n_rows rows of the outputs (%.17g, exact), the first after initialisation.
 * Then, on standard error, two further checks, each a line starting with "CHECK":
 *  - the FMU state serialised after step n_rows/2 (fmi2SerializeFMUstate), deserialised after
 *    the last step into the same instance: the remaining steps repeated give the same bits;
 *  - a second instance with logging on: doStep with a negative step size returns fmi2Error
 *    and the logger (a variadic C function) receives the message.
 * With `panic` (for a library built with the `fault-injection` feature, run with
 * IDLE_RATTLE_INJECT_PANIC=fmi2DoStep) it only checks that the panic inside fmi2DoStep comes
 * back as fmi2Fatal with a logStatusFatal message naming it, that the instance then refuses to
 * step, and that freeing it and the process go on (a "CHECK panic" line).
 * Exit status: 0 when everything passed, 2 usage or input error, 3 an FMI call failed, 4 the
 * state round trip differs, 5 the error/logging check failed, 6 the panic check failed.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
static void *load_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name) {
    return (void *)GetProcAddress((HMODULE)lib, name);
}
#else
#include <dlfcn.h>
static void *load_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
#endif

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef int fmi2Status; /* fmi2OK 0, fmi2Warning 1, fmi2Discard 2, fmi2Error 3, fmi2Fatal 4 */

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String,
                   ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef fmi2Component (*Instantiate)(fmi2String, int, fmi2String, fmi2String,
                                     const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                      fmi2Boolean, fmi2Real);
typedef fmi2Status (*Simple)(fmi2Component);
typedef void (*FreeInstance)(fmi2Component);
typedef fmi2Status (*RealIo)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*SetRealFn)(fmi2Component, const fmi2ValueReference *, size_t,
                                const fmi2Real *);
typedef fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*GetState)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*FreeState)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*SetState)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*StateSize)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*Serialize)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
typedef fmi2Status (*Deserialize)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);

static struct {
    Instantiate instantiate;
    SetupExperiment setup_experiment;
    Simple enter_initialization_mode, exit_initialization_mode, terminate;
    FreeInstance free_instance;
    SetRealFn set_real;
    RealIo get_real;
    DoStep do_step;
    GetState get_state;
    SetState set_state;
    FreeState free_state;
    StateSize state_size;
    Serialize serialize;
    Deserialize deserialize;
} fmi;

static int logged_messages = 0;
static int logged_errors = 0;
static char last_fatal[2048] = "";

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[2048];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    logged_messages++;
    if (status >= 3) logged_errors++;
    if (status == 4 && category && strcmp(category, "logStatusFatal") == 0)
        snprintf(last_fatal, sizeof last_fatal, "%s", text);
    fprintf(stderr, "LOG [%s] status %d %s: %s\n", instance ? instance : "?", status,
            category ? category : "?", text);
}

static void *allocate(size_t n, size_t size) { return calloc(n, size); }

#define CALL(expr)                                                                           \
    do {                                                                                     \
        fmi2Status s_ = (expr);                                                              \
        if (s_ != 0) {                                                                       \
            fprintf(stderr, "fmu_smoke: %s returned status %d\n", #expr, s_);                \
            return 3;                                                                        \
        }                                                                                    \
    } while (0)

static int resolve(void *lib) {
#define RESOLVE(field, name)                                                                 \
    do {                                                                                     \
        *(void **)&fmi.field = symbol(lib, name);                                            \
        if (!fmi.field) {                                                                    \
            fprintf(stderr, "fmu_smoke: the library does not export %s\n", name);           \
            return 0;                                                                        \
        }                                                                                    \
    } while (0)
    RESOLVE(instantiate, "fmi2Instantiate");
    RESOLVE(setup_experiment, "fmi2SetupExperiment");
    RESOLVE(enter_initialization_mode, "fmi2EnterInitializationMode");
    RESOLVE(exit_initialization_mode, "fmi2ExitInitializationMode");
    RESOLVE(terminate, "fmi2Terminate");
    RESOLVE(free_instance, "fmi2FreeInstance");
    RESOLVE(set_real, "fmi2SetReal");
    RESOLVE(get_real, "fmi2GetReal");
    RESOLVE(do_step, "fmi2DoStep");
    RESOLVE(get_state, "fmi2GetFMUstate");
    RESOLVE(set_state, "fmi2SetFMUstate");
    RESOLVE(free_state, "fmi2FreeFMUstate");
    RESOLVE(state_size, "fmi2SerializedFMUstateSize");
    RESOLVE(serialize, "fmi2SerializeFMUstate");
    RESOLVE(deserialize, "fmi2DeSerializeFMUstate");
#undef RESOLVE
    return 1;
}

typedef struct {
    size_t n_in, n_out, n_rows;
    fmi2ValueReference *vr_in, *vr_out;
    double *rows; /* n_rows × (1 + n_in) */
} Inputs;

static int read_inputs(const char *path, Inputs *in) {
    FILE *f = fopen(path, "r");
    size_t i;
    if (!f) {
        fprintf(stderr, "fmu_smoke: cannot open %s\n", path);
        return 0;
    }
    if (fscanf(f, "%zu %zu %zu", &in->n_in, &in->n_out, &in->n_rows) != 3 || in->n_rows < 2) {
        fprintf(stderr, "fmu_smoke: %s: bad header (n_inputs n_outputs n_rows >= 2)\n", path);
        fclose(f);
        return 0;
    }
    in->vr_in = calloc(in->n_in, sizeof *in->vr_in);
    in->vr_out = calloc(in->n_out, sizeof *in->vr_out);
    in->rows = calloc(in->n_rows * (1 + in->n_in), sizeof *in->rows);
    for (i = 0; i < in->n_in; i++)
        if (fscanf(f, "%u", &in->vr_in[i]) != 1) goto bad;
    for (i = 0; i < in->n_out; i++)
        if (fscanf(f, "%u", &in->vr_out[i]) != 1) goto bad;
    for (i = 0; i < in->n_rows * (1 + in->n_in); i++)
        if (fscanf(f, "%lf", &in->rows[i]) != 1) goto bad;
    fclose(f);
    return 1;
bad:
    fprintf(stderr, "fmu_smoke: %s: truncated or malformed\n", path);
    fclose(f);
    return 0;
}

static const double *row(const Inputs *in, size_t k) { return in->rows + k * (1 + in->n_in); }

/* Instantiate, set up at t_0 and initialise with row 0's inputs. */
static int start(fmi2Component *c, const char *name, const char *guid, const char *uri,
                 const fmi2CallbackFunctions *callbacks, int logging_on, const Inputs *in) {
    *c = fmi.instantiate(name, 1 /* fmi2CoSimulation */, guid, uri, callbacks, 0, logging_on);
    if (!*c) {
        fprintf(stderr, "fmu_smoke: fmi2Instantiate returned NULL\n");
        return 3;
    }
    CALL(fmi.setup_experiment(*c, 0, 0.0, row(in, 0)[0], 0, 0.0));
    CALL(fmi.enter_initialization_mode(*c));
    CALL(fmi.set_real(*c, in->vr_in, in->n_in, row(in, 0) + 1));
    CALL(fmi.exit_initialization_mode(*c));
    return 0;
}

/* Steps first→first+1, …, n_rows−2→n_rows−1; the outputs after step k go to out row k+1. */
static int steps(fmi2Component c, const Inputs *in, size_t first, double *out) {
    size_t k;
    for (k = first; k + 1 < in->n_rows; k++) {
        CALL(fmi.set_real(c, in->vr_in, in->n_in, row(in, k) + 1));
        CALL(fmi.do_step(c, row(in, k)[0], row(in, k + 1)[0] - row(in, k)[0], 1));
        CALL(fmi.get_real(c, in->vr_out, in->n_out, out + (k + 1) * in->n_out));
    }
    return 0;
}

/* A panic injected into fmi2DoStep: fmi2Fatal, its message, and the process goes on. */
static int panic_check(const char *guid, const char *uri, const fmi2CallbackFunctions *callbacks,
                       const Inputs *in) {
    fmi2Component c;
    int rc, again;
    if ((rc = start(&c, "smoke-panic", guid, uri, callbacks, 1, in)) != 0) return rc;
    rc = fmi.do_step(c, row(in, 0)[0], row(in, 1)[0] - row(in, 0)[0], 1);
    again = fmi.do_step(c, row(in, 0)[0], row(in, 1)[0] - row(in, 0)[0], 1);
    fmi.free_instance(c);
    fprintf(stderr, "CHECK panic: doStep returned %d, then %d; fatal message: %s\n", rc, again,
            last_fatal);
    if (rc != 4 || again == 0 || !strstr(last_fatal, "injected fault in fmi2DoStep")) return 6;
    return 0;
}

int main(int argc, char **argv) {
    fmi2CallbackFunctions callbacks = {logger, allocate, free, NULL, NULL};
    Inputs in;
    fmi2Component c, c2;
    fmi2FMUstate state = NULL, restored = NULL;
    fmi2Byte *bytes;
    size_t size = 0, k, j, half, differing = 0;
    double *out, *again;
    void *lib;
    int rc;

    if (argc != 5 && !(argc == 6 && strcmp(argv[5], "panic") == 0)) {
        fprintf(stderr, "usage: fmu_smoke LIBRARY RESOURCE_URI GUID INPUT_FILE [panic]\n");
        return 2;
    }
    if (!read_inputs(argv[4], &in)) return 2;
    lib = load_library(argv[1]);
    if (!lib) {
        fprintf(stderr, "fmu_smoke: cannot load %s\n", argv[1]);
        return 3;
    }
    if (!resolve(lib)) return 3;
    if (argc == 6) return panic_check(argv[3], argv[2], &callbacks, &in);

    out = calloc(in.n_rows * in.n_out, sizeof *out);
    again = calloc(in.n_rows * in.n_out, sizeof *again);
    if ((rc = start(&c, "smoke", argv[3], argv[2], &callbacks, 0, &in)) != 0) return rc;
    CALL(fmi.get_real(c, in.vr_out, in.n_out, out));

    /* The first half, the state after it serialised, the second half. */
    half = in.n_rows / 2;
    {
        Inputs first = in;
        first.n_rows = half + 1;
        if ((rc = steps(c, &first, 0, out)) != 0) return rc;
    }
    CALL(fmi.get_state(c, &state));
    CALL(fmi.state_size(c, state, &size));
    bytes = malloc(size);
    CALL(fmi.serialize(c, state, bytes, size));
    CALL(fmi.free_state(c, &state));
    if ((rc = steps(c, &in, half, out)) != 0) return rc;
    for (k = 0; k < in.n_rows; k++) {
        for (j = 0; j < in.n_out; j++) printf(j ? " %.17g" : "%.17g", out[k * in.n_out + j]);
        printf("\n");
    }
    fflush(stdout);

    /* Back to the middle from the bytes, the second half again: the same bits. */
    CALL(fmi.deserialize(c, bytes, size, &restored));
    CALL(fmi.set_state(c, restored));
    CALL(fmi.free_state(c, &restored));
    if ((rc = steps(c, &in, half, again)) != 0) return rc;
    for (k = half + 1; k < in.n_rows; k++)
        for (j = 0; j < in.n_out; j++)
            if (memcmp(&out[k * in.n_out + j], &again[k * in.n_out + j], sizeof(double)) != 0)
                differing++;
    CALL(fmi.terminate(c));
    fmi.free_instance(c);
    fprintf(stderr, "CHECK state round trip (%zu bytes, from step %zu): %zu values differ\n",
            size, half, differing);
    if (differing) return 4;

    /* Errors come back as fmi2Error with a message through the variadic logger. */
    if ((rc = start(&c2, "smoke-errors", argv[3], argv[2], &callbacks, 1, &in)) != 0) return rc;
    logged_messages = logged_errors = 0;
    rc = fmi.do_step(c2, row(&in, 0)[0], -1e-4, 1);
    fmi.free_instance(c2);
    fprintf(stderr, "CHECK negative step: status %d, %d messages, %d of them errors\n", rc,
            logged_messages, logged_errors);
    if (rc != 3 || logged_errors < 1) return 5;
    return 0;
}
