"""The FMU in libcosim, the Open Simulation Platform's co-simulation library: a second master,
written independently of fmpy, gives fmpy's results.

libcosim (through its Python binding libcosimpy, pinned in requirements.txt; the wheel carries
libcosimc.so) reads the modelDescription with the FMI Library (fmilib), not fmpy's parser,
unzips and loads the FMU itself, runs its instances on worker threads and drives them with its
fixed-step algorithm, on an integer nanosecond clock. What these tests show:

- fmilib reads every variable with fmpy's value reference, type, causality and variability;
  the only ones it leaves out are the two enumerations (libcosim does not support FMI 2
  enumerations and says so in its log), which keep their start values. Besides that it logs
  no warning or error about the modelDescription (a copy with one required start value
  removed draws its errors, so it would).
- The idle case driven through libcosim (inputs set by its override manipulator before each
  step, outputs recorded by its time-series observer) equals fmpy's run bit for bit, every
  Real output at every communication point.
- Parameters set as libcosim initial values (Real, Boolean and the String `transmission_file`)
  reach the model: bit for bit fmpy's run with the same start values, and not the default run.
- Two instances in one execution, which libcosim steps concurrently on its worker threads,
  each equal their own fmpy run; so do two instances that libcosim only parameterises, with
  the FMU's built-in excitation driving their input shafts (no input set at all), and the two
  cases of examples/libcosim/OspSystemStructure.xml loaded by libcosim's OSP parser.
- An error inside the FMU (an input outside its range) stops libcosim's execution, and
  libcosim's error message carries the FMU's own message naming the variable, the value and
  the rule.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import numpy as np
import pytest

import conftest as c

try:
    from libcosimpy._internal import get_last_error_message
    from libcosimpy.CosimEnums import (
        CosimExecutionState,
        CosimVariableCausality,
        CosimVariableType,
        CosimVariableVariability,
    )
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
except ImportError as error:  # pragma: no cover - requirements.txt pins it
    raise ImportError(
        f"libcosimpy is missing ({error}): scripts/setup.sh installs requirements.txt"
    ) from error

STEP = 1e-4
STEP_NS = 100_000  # libcosim's clock counts nanoseconds
DURATION = 0.03
LIBCOSIM_TYPE = {
    CosimVariableType.REAL: "Real",
    CosimVariableType.INTEGER: "Integer",
    CosimVariableType.STRING: "String",
    CosimVariableType.BOOLEAN: "Boolean",
}
LIBCOSIM_CAUSALITY = {
    CosimVariableCausality.INPUT: "input",
    CosimVariableCausality.PARAMETER: "parameter",
    CosimVariableCausality.OUTPUT: "output",
    CosimVariableCausality.CALCULATED_PARAMETER: "calculatedParameter",
    CosimVariableCausality.LOCAL: "local",
    CosimVariableCausality.INDEPENDENT: "independent",
}
LIBCOSIM_VARIABILITY = {
    CosimVariableVariability.CONSTANT: "constant",
    CosimVariableVariability.FIXED: "fixed",
    CosimVariableVariability.TUNABLE: "tunable",
    CosimVariableVariability.DISCRETE: "discrete",
    CosimVariableVariability.CONTINUOUS: "continuous",
}

log_output_level(CosimLogLevel.WARNING)


def real_outputs(model_description) -> list:
    return [v for v in model_description.modelVariables
            if v.causality == "output" and v.type == "Real"]


class Execution:
    """One libcosim execution with fixed 1e-4 s steps and any number of IdleRattle instances,
    each driven with its own input signal."""

    def __init__(self, fmu_path: Path, model_description):
        self.md = model_description
        self.variables = {v.name: v for v in model_description.modelVariables}
        self.execution = CosimExecution.from_step_size(step_size=STEP_NS)
        self.observer = CosimObserver.create_time_series()
        self.execution.add_observer(observer=self.observer)
        self.override = CosimManipulator.create_override()
        self.execution.add_manipulator(manipulator=self.override)
        self.fmu_path = fmu_path
        self.instances: list[tuple[int, np.ndarray]] = []
        self.input_refs = [self.variables[n].valueReference for n in c.INPUT_NAMES]
        self.outputs = real_outputs(model_description)

    def add(self, name: str, signal: np.ndarray, start_values: dict | None = None) -> int:
        index = self.execution.add_local_slave(
            local_slave=CosimLocalSlave(fmu_path=str(self.fmu_path), instance_name=name))
        assert index >= 0, get_last_error_message()
        values = dict(start_values or {})
        # The inputs' values at t = 0 are initial values, as fmpy sets them before
        # fmi2ExitInitializationMode.
        values.update({n: float(signal[n][0]) for n in c.INPUT_NAMES})
        for variable_name, value in values.items():
            variable = self.variables[variable_name]
            setter = {
                "Real": self.execution.real_initial_value,
                "Integer": self.execution.integer_initial_value,
                "Boolean": self.execution.boolean_initial_value,
                "String": self.execution.string_initial_value,
            }[variable.type]
            assert setter(index, variable.valueReference, value), (
                f"{variable_name}: {get_last_error_message()}")
        for output in self.outputs:
            assert self.observer.start_time_series(index, output.valueReference,
                                                   CosimVariableType.REAL)
        self.instances.append((index, signal))
        return index

    def step(self, k: int) -> bool:
        """Set every instance's inputs of row k, then step all from t_k to t_{k+1}."""
        for index, signal in self.instances:
            assert self.override.slave_real_values(
                index, self.input_refs, [float(signal[n][k]) for n in c.INPUT_NAMES])
        return self.execution.step(1)

    def run(self, steps: int) -> None:
        for k in range(steps):
            assert self.step(k), f"step {k}: {get_last_error_message()}"

    def recorded(self, index: int, steps: int) -> np.ndarray:
        """The Real outputs after steps 1..steps (rows), as the time-series observer kept them.

        From step 1: libcosimpy counts the samples it returns by the step numbers that are not
        0, so the sample of step 0 (the initial outputs) would cut the last one off."""
        rows = np.empty((steps, len(self.outputs)))
        for j, output in enumerate(self.outputs):
            times, step_numbers, values = self.observer.time_series_real_samples(
                index, output.valueReference, from_step=1, sample_count=steps)
            assert list(step_numbers) == list(range(1, steps + 1)), step_numbers[:5]
            assert times[-1] == steps * STEP_NS
            rows[:, j] = values
        return rows


def fmpy_run(model_description, unzipdir, signal, start_values=None) -> np.ndarray:
    """conftest.full_run's Real outputs after each step (rows 1..n)."""
    names = c.output_names(model_description)
    reals = [names.index(v.name) for v in real_outputs(model_description)]
    return c.full_run(model_description, unzipdir, signal, start_values)[1:, reals]


@pytest.fixture(scope="module")
def idle_signal() -> np.ndarray:
    return c.idle_inputs(c.communication_times(DURATION, STEP))


@pytest.fixture(scope="module")
def fmpy_idle(model_description, unzipdir, idle_signal) -> np.ndarray:
    return fmpy_run(model_description, unzipdir, idle_signal)


def load_complaints(execution: Execution, fmu_path: Path, capfd) -> tuple[int, list[str]]:
    """Add the FMU to the execution; the warnings and errors libcosim logs meanwhile."""
    capfd.readouterr()
    index = execution.execution.add_local_slave(
        local_slave=CosimLocalSlave(fmu_path=str(fmu_path), instance_name="rattle"))
    captured = capfd.readouterr()
    complaints = [line for line in (captured.out + captured.err).splitlines()
                  if "[warning]" in line or "[error]" in line or "[fatal]" in line]
    return index, complaints


def test_libcosim_reads_every_variable_as_fmpy_does(fmu_path, model_description, capfd):
    execution = Execution(fmu_path, model_description)
    index, complaints = load_complaints(execution, fmu_path, capfd)
    # The FMI Library's parser has nothing to say about the modelDescription but that
    # libcosim ignores enumerations.
    assert len(complaints) == 2 and all(
        "Enumeration variable type not supported" in line for line in complaints), complaints
    listed = {v.name.decode(): v for v in execution.execution.slave_variables(index)}
    declared = {v.name: v for v in model_description.modelVariables}
    left_out = sorted(set(declared) - set(listed))
    assert left_out == sorted(n for n, v in declared.items() if v.type == "Enumeration"), (
        left_out)
    assert left_out == ["model.flank_model", "solver.method"], left_out
    assert not set(listed) - set(declared), set(listed) - set(declared)
    mismatches = []
    for name, variable in listed.items():
        expected = declared[name]
        seen = (variable.reference, LIBCOSIM_TYPE[CosimVariableType(variable.type)],
                LIBCOSIM_CAUSALITY[CosimVariableCausality(variable.causality)],
                LIBCOSIM_VARIABILITY[CosimVariableVariability(variable.variability)])
        wanted = (expected.valueReference, expected.type, expected.causality,
                  expected.variability)
        if seen != wanted:
            mismatches.append(f"{name}: libcosim {seen}, modelDescription {wanted}")
    assert not mismatches, "\n".join(mismatches[:10])
    assert len(listed) == len(declared) - 2


def test_the_fmi_library_would_complain_about_a_broken_description(fmu_path, model_description,
                                                                  tmp_path, capfd):
    """Control for the test above: the same FMU with the start value of `solver.tolerance`
    (a fixed parameter, which must have one) removed draws the FMI Library's errors."""
    with zipfile.ZipFile(fmu_path) as source:
        text = source.read("modelDescription.xml").decode()
        members = {n: source.read(n) for n in source.namelist()}
    broken = text.replace('min="1e-15" max="1e-6" start="1e-9"/>', 'min="1e-15" max="1e-6"/>')
    assert broken.count("start=") == text.count("start=") - 1
    members["modelDescription.xml"] = broken.encode()
    tampered = tmp_path / "IdleRattle.fmu"
    with zipfile.ZipFile(tampered, "w") as target:
        for name, data in members.items():
            target.writestr(name, data)
    _, complaints = load_complaints(Execution(fmu_path, model_description), tampered, capfd)
    assert any("Start attribute is required" in line for line in complaints), complaints


def test_the_idle_case_in_libcosim_is_fmpys_bit_for_bit(fmu_path, model_description,
                                                        idle_signal, fmpy_idle):
    execution = Execution(fmu_path, model_description)
    index = execution.add("rattle", idle_signal)
    steps = len(idle_signal) - 1
    execution.run(steps)
    recorded = execution.recorded(index, steps)
    films = [j for j, v in enumerate(execution.outputs) if v.name.endswith("film_thickness")]
    assert films and fmpy_idle[:, films].min() > 0.0, "[needs physics] films positive"
    assert recorded.shape == fmpy_idle.shape == (steps, len(execution.outputs))
    np.testing.assert_array_equal(recorded, fmpy_idle)


@pytest.fixture(scope="module")
def parameters(tmp_path_factory, unzipdir) -> dict:
    """A Real, a Boolean and a String parameter away from their start values; the String is
    a copy of the reference transmission with the 3rd pair's backlash 110 → 125 µm."""
    text = (Path(unzipdir) / "resources" / "reference-transaxle.toml").read_text()
    assert text.count("backlash_um = 110.0") == 1
    toml = tmp_path_factory.mktemp("libcosim") / "wider 3rd backlash.toml"
    toml.write_text(text.replace("backlash_um = 110.0", "backlash_um = 125.0"))
    return {
        "solver.tolerance": 3e-9,
        "solver.jump_correction": False,
        "transmission_file": str(toml),
    }


def test_parameters_set_as_libcosim_initial_values_reach_the_model(
        fmu_path, model_description, unzipdir, idle_signal, fmpy_idle, parameters):
    execution = Execution(fmu_path, model_description)
    index = execution.add("rattle", idle_signal, parameters)
    steps = len(idle_signal) - 1
    execution.run(steps)
    recorded = execution.recorded(index, steps)
    expected = fmpy_run(model_description, unzipdir, idle_signal, parameters)
    np.testing.assert_array_equal(recorded, expected)
    # Control: each of the three changes the results by itself, so the equality above needs
    # every one of them to have reached the model.
    for left_out in parameters:
        others = {k: v for k, v in parameters.items() if k != left_out}
        without = fmpy_run(model_description, unzipdir, idle_signal, others)
        assert not np.array_equal(without, expected), (
            f"[needs physics] {left_out} = {parameters[left_out]!r} changes no output")
    third_film = [j for j, v in enumerate(execution.outputs)
                  if v.name == "mesh[3].film_thickness"]
    assert np.abs(recorded[:, third_film] - fmpy_idle[:, third_film]).max() > 1e-7, (
        "[needs physics] a 15 µm wider backlash moves the 3rd pair's film")


def test_two_instances_stepped_concurrently_each_equal_their_own_run(
        fmu_path, model_description, unzipdir, idle_signal, fmpy_idle):
    warm = c.idle_inputs(c.communication_times(DURATION, STEP), temperature=60.0, rpm=900.0)
    execution = Execution(fmu_path, model_description)
    cold_index = execution.add("cold", idle_signal)
    warm_index = execution.add("warm", warm)
    steps = len(idle_signal) - 1
    execution.run(steps)
    np.testing.assert_array_equal(execution.recorded(cold_index, steps), fmpy_idle)
    warm_fmpy = fmpy_run(model_description, unzipdir, warm)
    np.testing.assert_array_equal(execution.recorded(warm_index, steps), warm_fmpy)
    assert not np.array_equal(warm_fmpy, fmpy_idle)


def test_a_parameter_study_in_libcosim_with_the_builtin_excitation(fmu_path, model_description,
                                                                   unzipdir, idle_signal):
    """No input is driven at all: the FMU's built-in excitation moves the input shaft, and
    libcosim only sets parameters (two instances, two oil temperatures and speeds) and steps.
    Each instance equals fmpy's run with the same start values, bit for bit."""
    steps = len(idle_signal) - 1
    cases = {
        "case1": {"excitation.enabled": True, "oil_temperature": 39.4},
        "warm": {"excitation.enabled": True, "oil_temperature": 50.0,
                 "excitation.mean_speed": 900.0 * np.pi / 30.0},
    }
    execution = Execution(fmu_path, model_description)
    indices = {}
    for name, values in cases.items():
        index = execution.execution.add_local_slave(
            local_slave=CosimLocalSlave(fmu_path=str(fmu_path), instance_name=name))
        for variable_name, value in values.items():
            variable = execution.variables[variable_name]
            setter = (execution.execution.boolean_initial_value if variable.type == "Boolean"
                      else execution.execution.real_initial_value)
            assert setter(index, variable.valueReference, value), get_last_error_message()
        for output in execution.outputs:
            assert execution.observer.start_time_series(index, output.valueReference,
                                                        CosimVariableType.REAL)
        indices[name] = index
    assert execution.execution.step(steps), get_last_error_message()
    results = {}
    for name, values in cases.items():
        signal = idle_signal.copy()
        signal[c.INPUT_TEMPERATURE] = values["oil_temperature"]  # the FMU's only input here
        parameters = {k: v for k, v in values.items() if k != "oil_temperature"}
        expected = fmpy_run(model_description, unzipdir, signal, parameters)
        recorded = execution.recorded(indices[name], steps)
        np.testing.assert_array_equal(recorded, expected, err_msg=name)
        results[name] = recorded
    speed = [j for j, v in enumerate(execution.outputs) if v.name == "wheel[1].speed"][0]
    assert not np.array_equal(results["case1"], results["warm"])
    # The shaft turns: the 1st wheel at 810 rpm · 13/48 on average, about 23 rad/s.
    mean_speed = results["case1"][:, speed].mean()
    assert 0.9 < mean_speed / (810.0 * np.pi / 30.0 * 13.0 / 48.0) < 1.1, mean_speed


OSP_EXAMPLE = c.ROOT / "examples" / "libcosim" / "OspSystemStructure.xml"


def test_the_osp_system_structure_example_runs_and_equals_fmpy(model_description, unzipdir,
                                                              idle_signal, tmp_path):
    """examples/libcosim/OspSystemStructure.xml, loaded by libcosim's OSP parser as a user
    loads it (it names the FMU under target/fmu by a relative path), runs its two cases;
    each equals fmpy's run with the initial values the file gives, bit for bit. Where
    IDLE_RATTLE_FMU or CARGO_TARGET_DIR put the FMU under test elsewhere, the same file with
    only its `source` attributes pointed at that FMU is loaded instead (never a skip)."""
    relative = "../../target/fmu/IdleRattle.fmu"
    config = OSP_EXAMPLE
    if c.FMU_PATH.resolve() != (OSP_EXAMPLE.parent / relative).resolve():
        text = OSP_EXAMPLE.read_text(encoding="utf-8")
        assert text.count(f'source="{relative}"') == 2, "the example's two Simulator sources moved"
        config = tmp_path / OSP_EXAMPLE.name
        config.write_text(text.replace(f'source="{relative}"', f'source="{c.FMU_PATH.resolve()}"'),
                          encoding="utf-8")
    execution = CosimExecution.from_osp_config_file(str(config))
    observer = CosimObserver.create_time_series()
    execution.add_observer(observer=observer)
    outputs = real_outputs(model_description)
    cases = {
        "case1": {"excitation.enabled": True},
        "warm": {"excitation.enabled": True, "excitation.mean_speed": 900.0 * np.pi / 30.0,
                 "mesh[3].backlash": 150e-6},
    }
    oil = {"case1": 39.4, "warm": 50.0}
    indices = {name: execution.slave_index_from_instance_name(name) for name in cases}
    for index in indices.values():
        for output in outputs:
            assert observer.start_time_series(index, output.valueReference,
                                              CosimVariableType.REAL)
    steps = len(idle_signal) - 1
    assert execution.step(steps), get_last_error_message()
    for name, parameters in cases.items():
        rows = np.empty((steps, len(outputs)))
        for j, output in enumerate(outputs):
            _, numbers, values = observer.time_series_real_samples(
                indices[name], output.valueReference, from_step=1, sample_count=steps)
            assert list(numbers) == list(range(1, steps + 1))
            rows[:, j] = values
        signal = idle_signal.copy()
        signal[c.INPUT_TEMPERATURE] = oil[name]
        np.testing.assert_array_equal(
            rows, fmpy_run(model_description, unzipdir, signal, parameters), err_msg=name)


def test_an_fmu_error_stops_libcosim_with_the_fmus_message(fmu_path, model_description,
                                                          idle_signal, capfd):
    execution = Execution(fmu_path, model_description)
    execution.add("rattle", idle_signal)
    execution.run(5)
    temperature = execution.variables[c.INPUT_TEMPERATURE].valueReference
    assert execution.override.slave_real_values(0, [temperature], [float("nan")])
    assert not execution.execution.step(1), "a NaN oil temperature was accepted"
    message = get_last_error_message()
    assert "`oil_temperature` = NaN: must be finite, and within [-50, 200] degC" in message, message
    assert CosimExecutionState(execution.execution.status().state) == CosimExecutionState.ERROR
    del execution  # libcosim terminates and frees the instance
    captured = capfd.readouterr()
    log = captured.out + captured.err  # libcosim's console log is standard output
    assert "fmi2SetReal: `oil_temperature` = NaN: must be finite, and within" in log, log[-2000:]
    # libcosim cleans up with fmi2Terminate, which FMI 2 does not allow after an error; the
    # FMU refuses it and says the error came earlier.
    assert ("fmi2Terminate: illegal call sequence (not allowed in state Error, which an earlier "
            "fmi2Error left" in log), log[-2000:]

