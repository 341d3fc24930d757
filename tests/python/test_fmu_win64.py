"""The FMU's Windows binary (binaries/win64/IdleRattle.dll, `fmu-build --win64`) computes what
its Linux binary does.

Dymola, Simulink and most OMSimulator installations at carmakers run on Windows, so the FMU
carries a win64 binary beside the linux64 one. Windows is not available here; Wine is. A
minimal FMI master in plain C (tests/win64/fmu_smoke.c) is compiled twice, natively against
the .so and with MinGW-w64 against the .dll (run under Wine), and both drive the idle case
through the same call sequence as conftest.Slave.

- The C master on Linux gives fmpy's outputs bit for bit (the master itself is right).
- Under Wine the DLL gives the Linux outputs to 1e-8 of each output's range over 0.05 s
  (measured: 1.4e-10; the two builds share the Rust code but not the C runtime's sin, cos,
  exp and pow, which differ in the last bits). A change of the physics as small as 0.001 °C
  of oil temperature moves the outputs by 1.2e-4 (measured), so this is no loose check.
- Under Wine its FMU state serialised at the middle and restored at the end repeats the
  second half bit for bit; a negative step returns fmi2Error with the message through the
  variadic logger (the Windows x64 calling convention for varargs); and fmuResourceLocation
  `file:///Z:/…` becomes the directory `Z:/…` (the drive-letter branch that Linux never
  takes).
- A panic inside fmi2DoStep of the Windows build (the `fault-injection` feature, built here
  as fmu-build builds the shipped DLL) comes back as fmi2Fatal with its message: Windows
  unwinds through other tables than Linux, and an uncaught panic would take the host down.

Wine 8 (Debian 12) lacks bcryptprimitives.dll, which Windows 10 and 11 have and the Rust
standard library imports (ProcessPrng); tests/win64/wine-runner.sh, which runs the Windows
executables here, puts a stand-in for it (tests/win64/bcryptprimitives_shim.c) beside them.

Needs Wine (`wine64`), MinGW-w64 (`x86_64-w64-mingw32-gcc`) and a C compiler; scripts/setup.sh
installs them, and scripts/test.sh builds the FMU with --win64 and sets
IDLE_RATTLE_REQUIRE_WIN64=1, which turns a missing tool or binary into a failure instead of a
skip.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path
from urllib.parse import quote

import numpy as np
import pytest

import conftest as c

WIN64_DLL = "binaries/win64/IdleRattle.dll"
LINUX_SO = "binaries/linux64/IdleRattle.so"
HARNESS = c.ROOT / "tests" / "win64" / "fmu_smoke.c"
WINE_RUNNER = c.ROOT / "tests" / "win64" / "wine-runner.sh"
MINGW = "x86_64-w64-mingw32-gcc"
REQUIRED = os.environ.get("IDLE_RATTLE_REQUIRE_WIN64") == "1"
# Largest difference between the Windows and the Linux run, per output, as a fraction of the
# output's largest magnitude over the run.
TOLERANCE = 1e-8
# The windows DLLs every Windows 10/11 has (fmu-build's WIN64_SYSTEM_DLLS), and API sets.
SYSTEM_DLLS = {
    "kernel32.dll", "ntdll.dll", "msvcrt.dll", "userenv.dll", "ws2_32.dll", "bcrypt.dll",
    "bcryptprimitives.dll", "advapi32.dll",
}


def unavailable(reason: str):
    if REQUIRED:
        pytest.fail(f"{reason} (IDLE_RATTLE_REQUIRE_WIN64=1: scripts/setup.sh installs it)")
    pytest.skip(reason)


def find_wine() -> str | None:
    for candidate in (os.environ.get("IDLE_RATTLE_WINE"), shutil.which("wine64"),
                      "/usr/lib/wine/wine64", shutil.which("wine")):
        if candidate and Path(candidate).is_file() and os.access(candidate, os.X_OK):
            return candidate
    return None


def windows_path(path: Path) -> str:
    """Wine's name for a Linux path (drive Z: is /)."""
    return "Z:" + str(path.resolve()).replace("/", "\\")


def relative_difference(actual: np.ndarray, expected: np.ndarray) -> np.ndarray:
    """Per output: max |actual − expected| over the run / max |expected| over the run."""
    scale = np.abs(expected).max(axis=0)
    scale[scale == 0.0] = 1.0
    return (np.abs(actual - expected) / scale).max(axis=0)


class Harness:
    def __init__(self, root: Path, model_description, unzipdir: Path, wine: str):
        self.root = root
        self.md = model_description
        self.unzipdir = unzipdir
        variables = {v.name: v for v in model_description.modelVariables}
        self.outputs = [v for v in model_description.modelVariables
                        if v.causality == "output" and v.type == "Real"]
        self.input_refs = [variables[n].valueReference for n in c.INPUT_NAMES]
        self.native = root / "fmu_smoke"
        self.exe = root / "fmu_smoke.exe"
        cc = shutil.which("cc") or shutil.which("gcc")
        if cc is None:
            unavailable("no C compiler (cc)")
        flags = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror"]
        for command in (
            [cc, *flags, "-o", str(self.native), str(HARNESS), "-ldl"],
            [MINGW, *flags, "-o", str(self.exe), str(HARNESS)],
        ):
            built = subprocess.run(command, capture_output=True, text=True)
            assert built.returncode == 0, f"{' '.join(command)}:\n{built.stderr}"
        # The runner finds Wine by IDLE_RATTLE_WINE too: the one found here.
        self.env = dict(os.environ, WINEPREFIX=str(root / "wine-prefix"), IDLE_RATTLE_WINE=wine)

    def write_inputs(self, signal: np.ndarray, name: str) -> Path:
        path = self.root / name
        lines = [f"{len(self.input_refs)} {len(self.outputs)} {len(signal)}",
                 " ".join(str(r) for r in self.input_refs),
                 " ".join(str(v.valueReference) for v in self.outputs)]
        lines += [" ".join(repr(float(row[n])) for n in ("time", *c.INPUT_NAMES))
                  for row in signal]
        path.write_text("\n".join(lines) + "\n")
        return path

    def run(self, inputs: Path, windows: bool) -> tuple[np.ndarray, str]:
        if windows:
            command = [str(WINE_RUNNER), str(self.exe), windows_path(self.unzipdir / WIN64_DLL),
                       "file:///Z:" + quote((self.unzipdir / "resources").resolve().as_posix()),
                       self.md.guid, windows_path(inputs)]
        else:
            command = [str(self.native), str(self.unzipdir / LINUX_SO),
                       (self.unzipdir / "resources").resolve().as_uri(), self.md.guid,
                       str(inputs)]
        done = subprocess.run(command, capture_output=True, text=True, env=self.env,
                              timeout=300)
        assert done.returncode == 0, (
            f"{' '.join(command)} exited with {done.returncode}:\n{done.stderr[-3000:]}")
        values = np.array([[float(x) for x in line.split()]
                           for line in done.stdout.splitlines() if line.strip()])
        return values, done.stderr


@pytest.fixture(scope="module")
def harness(fmu_path, model_description, unzipdir, tmp_path_factory):
    with zipfile.ZipFile(fmu_path) as z:
        if WIN64_DLL not in z.namelist():
            unavailable(f"{fmu_path} has no {WIN64_DLL}: build it with "
                        "`cargo run --release -p fmu-build -- --win64`")
    wine = find_wine()
    if wine is None:
        unavailable("Wine (wine64) not found")
    if shutil.which(MINGW) is None:
        unavailable(f"{MINGW} (MinGW-w64) not found")
    harness = Harness(tmp_path_factory.mktemp("win64"), model_description, unzipdir, wine)
    yield harness
    # Wine leaves a wineserver for the prefix running for a few seconds: end it now.
    wineserver = Path(wine).with_name("wineserver")
    if wineserver.is_file():
        subprocess.run([str(wineserver), "-k"], env=harness.env, capture_output=True,
                       timeout=60)


@pytest.fixture(scope="module")
def idle_signal() -> np.ndarray:
    return c.idle_inputs(c.communication_times(0.05, 1e-4))


@pytest.fixture(scope="module")
def linux_run(harness, idle_signal):
    return harness.run(harness.write_inputs(idle_signal, "idle.txt"), windows=False)


@pytest.fixture(scope="module")
def windows_run(harness, idle_signal):
    return harness.run(harness.write_inputs(idle_signal, "idle.txt"), windows=True)


def objdump_p(path: Path) -> str:
    done = subprocess.run(["objdump", "-p", str(path)], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_the_dll_exports_the_fmi2_functions_and_imports_only_windows(harness, unzipdir):
    text = objdump_p(unzipdir / WIN64_DLL)
    table = text.split("[Ordinal/Name Pointer] Table", 1)[1].split("\n\n", 1)[0]
    exports = {line.split("]", 1)[1].strip() for line in table.splitlines() if "]" in line}
    nm = subprocess.run(["nm", "-D", "--defined-only", str(unzipdir / LINUX_SO)],
                        capture_output=True, text=True, check=True)
    linux_exports = {line.split()[-1] for line in nm.stdout.splitlines() if line.strip()}
    assert exports == linux_exports, (exports ^ linux_exports)
    assert len(exports) == 34 and all(e.startswith("fmi2") for e in exports)
    imports = [line.split(":", 1)[1].strip() for line in text.splitlines()
               if line.strip().startswith("DLL Name:")]
    foreign = [d for d in imports
               if not (d.lower() in SYSTEM_DLLS or d.lower().startswith("api-ms-win-"))]
    assert imports and not foreign, f"imports beyond Windows' own DLLs: {foreign}"


def test_the_c_master_gives_fmpys_outputs_on_linux(harness, model_description, unzipdir,
                                                   idle_signal, linux_run):
    values, log = linux_run
    assert "CHECK state round trip" in log and "0 values differ" in log, log[-2000:]
    names = c.output_names(model_description)
    reals = [names.index(v.name) for v in harness.outputs]
    expected = c.full_run(model_description, unzipdir, idle_signal)[:, reals]
    assert values.shape == expected.shape == (len(idle_signal), len(harness.outputs))
    np.testing.assert_array_equal(values, expected)


def test_the_windows_binary_gives_the_linux_outputs(harness, linux_run, windows_run):
    linux, _ = linux_run
    windows, log = windows_run
    assert windows.shape == linux.shape
    films = [i for i, v in enumerate(harness.outputs) if v.name.endswith("film_thickness")]
    assert films and linux[:, films].min() > 0.0, "[needs physics] films positive"
    difference = relative_difference(windows, linux)
    worst = int(np.argmax(difference))
    print(f"largest Windows/Linux difference: {difference[worst]:.3g} of the range of "
          f"{harness.outputs[worst].name}; {np.count_nonzero(difference)} of "
          f"{len(difference)} outputs differ at all")
    assert difference[worst] <= TOLERANCE, (
        f"{harness.outputs[worst].name}: {difference[worst]:.3g} of its range apart")


def test_state_errors_logging_and_the_drive_letter_under_windows(windows_run):
    _, log = windows_run
    checks = [line for line in log.splitlines() if line.startswith("CHECK")]
    assert len(checks) == 2, log[-2000:]
    assert ": 0 values differ" in checks[0], checks
    assert checks[1].startswith("CHECK negative step: status 3"), checks
    assert "communicationStepSize = -0.0001: must be finite and > 0" in log, log[-2000:]
    assert 'resources directory Some("Z:/' in log, log[-2000:]


def test_the_comparison_sees_a_thousandth_of_a_degree(harness, idle_signal, linux_run):
    """Control: the same master on Linux with the oil 0.001 °C warmer is far outside the
    tolerance, so agreement within it is not for want of sensitivity."""
    warmer = idle_signal.copy()
    warmer[c.INPUT_TEMPERATURE] += 1e-3
    values, _ = harness.run(harness.write_inputs(warmer, "warmer.txt"), windows=False)
    difference = relative_difference(values, linux_run[0]).max()
    print(f"0.001 °C warmer: {difference:.3g} of an output's range")
    assert difference > 1000 * TOLERANCE, difference


@pytest.fixture(scope="module")
def fault_injection_dll(harness) -> Path:
    """The Windows cdylib with the `fault-injection` feature, built like fmu-build builds the
    shipped one (fmu_build::build_win64: the MinGW-w64 linker, WIN64_RUSTFLAGS), into its own
    target directory (the first build compiles the dependencies, about 35 s)."""
    target = c.TARGET_DIR / "fault-injection-win64"
    env = dict(os.environ)
    env.setdefault("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_LINKER", MINGW)
    env.setdefault("CARGO_TARGET_X86_64_PC_WINDOWS_GNU_RUSTFLAGS", "-C strip=symbols")
    command = ["cargo", "build", "--release", "-p", "idle-rattle", "--lib", "--features",
               "fault-injection", "--target", "x86_64-pc-windows-gnu", "--target-dir",
               str(target)]
    built = subprocess.run(command, cwd=c.ROOT, env=env, capture_output=True, text=True,
                           timeout=1200)
    assert built.returncode == 0, f"{' '.join(command)}:\n{built.stderr[-3000:]}"
    dll = target / "x86_64-pc-windows-gnu" / "release" / "idle_rattle.dll"
    assert dll.is_file(), dll
    return dll


def test_a_panic_in_the_windows_binary_comes_back_as_fatal(harness, fault_injection_dll,
                                                            idle_signal):
    inputs = harness.write_inputs(idle_signal[:3], "panic.txt")
    uri = "file:///Z:" + quote((harness.unzipdir / "resources").resolve().as_posix())
    command = [str(WINE_RUNNER), str(harness.exe), windows_path(fault_injection_dll), uri,
               harness.md.guid, windows_path(inputs), "panic"]
    caught = subprocess.run(command, capture_output=True, text=True, timeout=300,
                            env=dict(harness.env, IDLE_RATTLE_INJECT_PANIC="fmi2DoStep"))
    assert caught.returncode == 0, f"exit {caught.returncode}:\n{caught.stderr[-3000:]}"
    assert "CHECK panic: doStep returned 4" in caught.stderr, caught.stderr[-3000:]
    assert "internal error (panic: injected fault in fmi2DoStep)" in caught.stderr
    # Control: without the injected panic the same check fails (the step succeeds).
    control = subprocess.run(command, capture_output=True, text=True, timeout=300,
                             env={k: v for k, v in harness.env.items()
                                  if k != "IDLE_RATTLE_INJECT_PANIC"})
    assert control.returncode == 6, (control.returncode, control.stderr[-2000:])
