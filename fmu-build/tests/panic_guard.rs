//! The panic guard of the exported functions in the binary as it is linked for the FMU.
//!
//! Every export runs its body inside `catch_unwind` (src/fmi2/ffi.rs). The unit tests there
//! show that this catches in the test binary, which is linked natively (libgcc_s's unwinder).
//! The FMU's binary is linked by cargo-zigbuild for glibc 2.17 and unwinds with zig's
//! statically linked unwinder instead; if that failed, a panic would abort the host. This test
//! builds the cdylib with the `fault-injection` feature, with the same glibc plan as the FMU
//! (`BuildPlan::new(GlibcChoice::Auto)`), into `<target>/fault-injection`, and drives it from a
//! C master (the C driver below) that makes `fmi2DoStep` and `fmi2Instantiate` panic
//! (`IDLE_RATTLE_INJECT_PANIC`) and checks that each panic comes back as fmi2Fatal (NULL from
//! fmi2Instantiate) with its logStatusFatal line, and that the process and the library go on.
//!
//! The first run builds the variant's dependencies into their own target directory (see the
//! printed build time); later runs rebuild only idle-rattle when it changed.

use std::io::Read;
use std::os::unix::process::ExitStatusExt;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use fmu_build::{
    check_exports, check_glibc_at_most, committed_model_description_path, needed_libraries,
    target_dir, workspace_root, BuildPlan, GlibcChoice, GlibcTarget, PORTABLE_GLIBC,
};
use idle_rattle::fmi2::variables;

/// The C master. Arguments: LIB GUID RESOURCE_URI VR_ANGLE VR_SPEED. Prints every message the
/// FMU logs, one line per failed check on stderr, and `PANIC GUARD OK` when all passed.
const DRIVER_C: &str = r#"
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef unsigned int fmi2ValueReference;
typedef int fmi2Status;
enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending };
/* The FMI 2.0 logger is variadic: the reason this master is written in C. */
typedef void (*logger_t)(void *, const char *, fmi2Status, const char *, const char *, ...);
typedef struct {
    logger_t logger;
    void *allocateMemory;
    void *freeMemory;
    void *stepFinished;
    void *componentEnvironment;
} fmi2CallbackFunctions;

#define ENV "IDLE_RATTLE_INJECT_PANIC"
#define MAX_LINES 256
static struct { fmi2Status status; char category[64]; char text[2048]; } lines[MAX_LINES];
static int n_lines = 0;

static void logger(void *env, const char *instance, fmi2Status status, const char *category,
                   const char *format, ...) {
    char text[2048];
    va_list args;
    (void)env;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    printf("driver: log [%s|%d|%s] %s\n", instance ? instance : "(null)", status,
           category ? category : "(null)", text);
    fflush(stdout);
    if (n_lines < MAX_LINES) {
        lines[n_lines].status = status;
        snprintf(lines[n_lines].category, sizeof lines[n_lines].category, "%s",
                 category ? category : "");
        snprintf(lines[n_lines].text, sizeof lines[n_lines].text, "%s", text);
        n_lines++;
    }
}

/* Whether a line logged at index `from` or later is fmi2Fatal / logStatusFatal and
   contains `needle`. */
static int fatal_logged(int from, const char *needle) {
    for (int i = from; i < n_lines; i++)
        if (lines[i].status == fmi2Fatal && strcmp(lines[i].category, "logStatusFatal") == 0 &&
            strstr(lines[i].text, needle))
            return 1;
    return 0;
}

static int failures = 0;
#define CHECK(cond, ...)                                                                    \
    do {                                                                                    \
        if (!(cond)) {                                                                      \
            fprintf(stderr, "driver: FAILED (line %d): ", __LINE__);                        \
            fprintf(stderr, __VA_ARGS__);                                                   \
            fputc('\n', stderr);                                                            \
            failures++;                                                                     \
        }                                                                                   \
    } while (0)

#define FN(name, ret, ...) typedef ret (*name##_t)(__VA_ARGS__); static name##_t name;
FN(fmi2Instantiate, fmi2Component, const char *, int, const char *, const char *,
   const fmi2CallbackFunctions *, int, int)
FN(fmi2FreeInstance, void, fmi2Component)
FN(fmi2SetupExperiment, fmi2Status, fmi2Component, int, double, double, int, double)
FN(fmi2EnterInitializationMode, fmi2Status, fmi2Component)
FN(fmi2ExitInitializationMode, fmi2Status, fmi2Component)
FN(fmi2SetReal, fmi2Status, fmi2Component, const fmi2ValueReference *, size_t, const double *)
FN(fmi2DoStep, fmi2Status, fmi2Component, double, double, int)

static const char *guid, *uri;
static fmi2ValueReference kinematics[2];
static fmi2CallbackFunctions callbacks = {logger, NULL, NULL, NULL, NULL};
static const double speed = 84.823, h = 1e-4; /* 810 rpm; 0.1 ms steps */

static fmi2Component instantiate(const char *name) {
    return fmi2Instantiate(name, 1 /* fmi2CoSimulation */, guid, uri, &callbacks, 0, 0);
}

/* Initialise `c` at t = 0 and make one step from 0 to h; whether every call gave fmi2OK. */
static int initialise_and_step(fmi2Component c) {
    double start[2] = {0.0, speed};
    fmi2Status s[5];
    s[0] = fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
    s[1] = fmi2EnterInitializationMode(c);
    s[2] = fmi2SetReal(c, kinematics, 2, start);
    s[3] = fmi2ExitInitializationMode(c);
    s[4] = fmi2DoStep(c, 0.0, h, 1);
    for (int i = 0; i < 5; i++) {
        CHECK(s[i] == fmi2OK, "set-up call %d (setup, enter, setReal, exit, doStep) gave %d", i,
              s[i]);
        if (s[i] != fmi2OK) return 0;
    }
    return 1;
}

int main(int argc, char **argv) {
    if (argc != 6) {
        fprintf(stderr, "usage: driver LIB GUID RESOURCE_URI VR_ANGLE VR_SPEED\n");
        return 2;
    }
    guid = argv[2];
    uri = argv[3];
    kinematics[0] = (fmi2ValueReference)strtoul(argv[4], NULL, 10);
    kinematics[1] = (fmi2ValueReference)strtoul(argv[5], NULL, 10);
    unsetenv(ENV);
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "driver: dlopen: %s\n", dlerror());
        return 2;
    }
#define LOAD(name)                                                                          \
    do {                                                                                    \
        name = (name##_t)dlsym(lib, #name);                                                 \
        if (!name) {                                                                        \
            fprintf(stderr, "driver: missing symbol %s\n", #name);                          \
            return 2;                                                                       \
        }                                                                                   \
    } while (0)
    LOAD(fmi2Instantiate); LOAD(fmi2FreeInstance); LOAD(fmi2SetupExperiment);
    LOAD(fmi2EnterInitializationMode); LOAD(fmi2ExitInitializationMode); LOAD(fmi2SetReal);
    LOAD(fmi2DoStep);

    /* 1. A panic inside fmi2DoStep: fmi2Fatal and its logStatusFatal line. */
    fmi2Component c = instantiate("panic-guard-step");
    if (!c) {
        fprintf(stderr, "driver: FAILED: fmi2Instantiate returned NULL without injection\n");
        return 1;
    }
    if (!initialise_and_step(c)) return 1;
    printf("driver: initialised; one fmi2DoStep gave fmi2OK\n");
    double next[2] = {speed * h, speed};
    CHECK(fmi2SetReal(c, kinematics, 2, next) == fmi2OK, "fmi2SetReal before the fault");
    setenv(ENV, "fmi2DoStep", 1);
    int mark = n_lines;
    printf("driver: fmi2DoStep with " ENV "=fmi2DoStep\n");
    fflush(stdout);
    fmi2Status s = fmi2DoStep(c, h, h, 1);
    printf("driver: fmi2DoStep returned %d (fmi2Fatal is %d)\n", s, fmi2Fatal);
    CHECK(s == fmi2Fatal, "fmi2DoStep with the injected panic returned %d, not fmi2Fatal", s);
    CHECK(fatal_logged(mark, "injected fault in fmi2DoStep"),
          "no logStatusFatal line with \"injected fault in fmi2DoStep\"");
    unsetenv(ENV);
    /* The instance is Fatal now: a step is refused; freeing it works. */
    s = fmi2DoStep(c, h, h, 1);
    printf("driver: next fmi2DoStep returned %d\n", s);
    CHECK(s != fmi2OK, "fmi2DoStep on the Fatal instance returned fmi2OK");
    fmi2FreeInstance(c);
    printf("driver: fmi2FreeInstance of the Fatal instance returned\n");

    /* The library goes on: a new instance initialises and steps. */
    c = instantiate("panic-guard-after-step");
    CHECK(c != NULL, "fmi2Instantiate after the caught panic returned NULL");
    if (c) {
        if (initialise_and_step(c))
            printf("driver: a new instance initialised and stepped after the caught panic\n");
        fmi2FreeInstance(c);
    }

    /* 2. A panic inside fmi2Instantiate: NULL and its logStatusFatal line. */
    setenv(ENV, "fmi2Instantiate", 1);
    mark = n_lines;
    printf("driver: fmi2Instantiate with " ENV "=fmi2Instantiate\n");
    fflush(stdout);
    c = instantiate("panic-guard-instantiate");
    printf("driver: fmi2Instantiate returned %s\n", c ? "an instance" : "NULL");
    CHECK(c == NULL, "fmi2Instantiate with the injected panic returned an instance");
    CHECK(fatal_logged(mark, "injected fault in fmi2Instantiate"),
          "no logStatusFatal line with \"injected fault in fmi2Instantiate\"");
    if (c) fmi2FreeInstance(c);
    unsetenv(ENV);
    c = instantiate("panic-guard-after-instantiate");
    CHECK(c != NULL, "fmi2Instantiate after the caught panic returned NULL");
    if (c) {
        if (initialise_and_step(c))
            printf("driver: a new instance initialised and stepped after the caught panic\n");
        fmi2FreeInstance(c);
    }

    dlclose(lib);
    if (failures) {
        fprintf(stderr, "driver: %d check(s) failed\n", failures);
        return 1;
    }
    printf("PANIC GUARD OK\n");
    return 0;
}
"#;

/// The longest the driver may run (it needs well under a second).
const DRIVER_TIMEOUT: Duration = Duration::from_secs(120);

/// The GUID of the committed model description (the one a master reads).
fn committed_guid() -> String {
    let path = committed_model_description_path();
    let xml = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let start = xml
        .find("guid=\"")
        .map(|i| i + "guid=\"".len())
        .unwrap_or_else(|| panic!("no guid=\"…\" in {}", path.display()));
    let len = xml[start..]
        .find('"')
        .unwrap_or_else(|| panic!("unterminated guid in {}", path.display()));
    xml[start..start + len].to_string()
}

/// `file://` URI of a local directory, percent-encoding every byte but the unreserved ones and
/// `/`.
fn file_uri(dir: &Path) -> String {
    let mut uri = String::from("file://");
    for &b in dir.as_os_str().as_encoded_bytes() {
        if b.is_ascii_alphanumeric() || b"/-._~".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

fn value_reference(name: &str) -> String {
    variables::by_name(name)
        .unwrap_or_else(|| panic!("no variable {name} in the variable table"))
        .value_reference
        .to_string()
}

/// Run `command` to its end (killed after [`DRIVER_TIMEOUT`]): (status, stdout, stderr).
fn run_with_timeout(command: &mut Command) -> (std::process::ExitStatus, String, String) {
    let mut child = command
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap_or_else(|e| panic!("starting the driver: {e}"));
    let mut out = child.stdout.take().expect("piped stdout");
    let mut err = child.stderr.take().expect("piped stderr");
    let read_out = std::thread::spawn(move || {
        let mut s = String::new();
        out.read_to_string(&mut s).ok();
        s
    });
    let read_err = std::thread::spawn(move || {
        let mut s = String::new();
        err.read_to_string(&mut s).ok();
        s
    });
    let start = Instant::now();
    let status = loop {
        match child.try_wait() {
            Ok(Some(status)) => break status,
            Ok(None) if start.elapsed() > DRIVER_TIMEOUT => {
                child.kill().ok();
                panic!("the driver ran longer than {DRIVER_TIMEOUT:?} and was killed");
            }
            Ok(None) => std::thread::sleep(Duration::from_millis(20)),
            Err(e) => panic!("waiting for the driver: {e}"),
        }
    };
    let out = read_out.join().unwrap_or_default();
    let err = read_err.join().unwrap_or_default();
    (status, out, err)
}

#[test]
fn a_panic_in_an_export_of_the_fmu_linked_binary_is_caught() {
    let plan = BuildPlan::new(GlibcChoice::Auto).unwrap_or_else(|e| panic!("{e}"));
    let target = target_dir().join("fault-injection");
    let cargo = std::env::var_os("CARGO").map_or_else(|| PathBuf::from("cargo"), PathBuf::from);
    let features = ["fault-injection"];
    let how = match (&plan.zigbuild, &plan.fallback) {
        (Some(z), _) => format!("zig, glibc 2.17 ({})", z.describe()),
        (None, Some(missing)) => format!("NATIVE FALLBACK, not zig ({missing})"),
        (None, None) => "native".to_string(),
    };
    // In CI the set-up has installed zig (requirements.txt): a native fallback there would
    // test another unwinder than the shipped binary's, so it fails instead of passing.
    if let (Some(missing), Some(_)) = (&plan.fallback, std::env::var_os("CI")) {
        panic!(
            "CI is set but the fault-injection build would fall back to the native toolchain \
             ({missing}); the shipped FMU is built with zig for glibc 2.17"
        );
    }
    let start = Instant::now();
    let library = plan
        .build_variant(&cargo, &workspace_root(), &features, &target)
        .unwrap_or_else(|e| panic!("building the fault-injection variant: {e}"));
    println!(
        "panic_guard: built {} with {how} in {:.1} s: {}",
        library.display(),
        start.elapsed().as_secs_f64(),
        plan.command_line(&features, &target)
    );

    // Linked like the shipped binary.
    if plan.glibc() == GlibcTarget::Glibc217 {
        let needed = needed_libraries(&library).unwrap_or_else(|e| panic!("{e}"));
        assert!(
            !needed.iter().any(|n| n.starts_with("libgcc_s")),
            "{} needs {needed:?}: the zig build must use zig's own unwinder, not libgcc_s",
            library.display()
        );
        let newest =
            check_glibc_at_most(&library, PORTABLE_GLIBC).unwrap_or_else(|e| panic!("{e}"));
        println!(
            "panic_guard: NEEDED {needed:?}, newest glibc symbol version {}",
            newest.map_or_else(|| "none".to_string(), |v| v.to_string())
        );
    }
    match check_exports(&library) {
        Ok(true) => {}
        Ok(false) => {
            panic!("`nm` is not installed, so the export table cannot be checked: install binutils")
        }
        Err(e) => panic!("{e}"),
    }

    // The C master.
    let work = target.join("panic-guard");
    std::fs::create_dir_all(&work).unwrap_or_else(|e| panic!("creating {}: {e}", work.display()));
    let source = work.join("driver.c");
    let driver = work.join("driver");
    std::fs::write(&source, DRIVER_C)
        .unwrap_or_else(|e| panic!("writing {}: {e}", source.display()));
    let compiled = Command::new("gcc")
        .args(["-std=c11", "-D_GNU_SOURCE", "-O1", "-Wall", "-Wextra", "-o"])
        .arg(&driver)
        .arg(&source)
        .arg("-ldl")
        .output()
        .unwrap_or_else(|e| {
            panic!("running gcc: {e} (scripts/setup.sh installs gcc and libc6-dev)")
        });
    assert!(
        compiled.status.success(),
        "gcc {} failed ({}):\n{}",
        source.display(),
        compiled.status,
        String::from_utf8_lossy(&compiled.stderr)
    );

    let resources = workspace_root().join("resources");
    let (status, out, err) = run_with_timeout(
        Command::new(&driver)
            .arg(&library)
            .arg(committed_guid())
            .arg(file_uri(&resources))
            .arg(value_reference("input_shaft.angle"))
            .arg(value_reference("input_shaft.speed"))
            .env_remove("IDLE_RATTLE_INJECT_PANIC"),
    );
    println!("panic_guard: the C master's stdout:\n{out}");
    println!("panic_guard: the C master's stderr (the panic hook's lines):\n{err}");
    if let Some(signal) = status.signal() {
        panic!(
            "the C master was killed by signal {signal}{}: a panic in an exported function of \
             {} was not caught (the host would crash); its output is above",
            if signal == 6 { " (SIGABRT)" } else { "" },
            library.display()
        );
    }
    assert!(
        status.success() && out.lines().any(|l| l == "PANIC GUARD OK"),
        "the C master failed ({status}) on {}; its output is above",
        library.display()
    );
}
