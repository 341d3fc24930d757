"""The packaged FMU as an importer sees it: fmpy's validator, fmpy.dump, the co-simulation
capability flags of shared/fmi-notes.md and the variables of issue 3."""

import fmpy
from fmpy.validation import validate_fmu

from conftest import INPUT_NAMES, TRANSMISSION_FILE, expected_output_names, output_names


def test_validate_fmu_reports_no_problem(fmu_path):
    problems = validate_fmu(str(fmu_path))
    assert problems == [], "fmpy.validation.validate_fmu found:\n" + "\n".join(problems)


def test_dump_lists_model_and_variables(fmu_path, capsys):
    fmpy.dump(str(fmu_path))
    text = capsys.readouterr().out
    assert "IdleRattle" in text
    assert "2.0" in text, "dump should show FMI version 2.0"
    # fmpy.dump shortens names longer than 18 characters: check short ones.
    for name in ("input_shaft.speed", "oil_temperature", "wheel[1].speed", "oil_viscosity"):
        assert name in text, f"fmpy.dump output does not mention `{name}`:\n{text}"


def test_co_simulation_capabilities(model_description):
    md = model_description
    assert md.fmiVersion == "2.0"
    assert md.modelExchange is None, "the FMU is co-simulation only"
    cs = md.coSimulation
    assert cs is not None and cs.modelIdentifier == "IdleRattle"
    assert cs.canHandleVariableCommunicationStepSize is True
    assert cs.canGetAndSetFMUstate is True
    assert cs.canSerializeFMUstate is True
    assert cs.canNotUseMemoryManagementFunctions is True
    assert cs.canBeInstantiatedOnlyOncePerProcess is False
    assert md.defaultExperiment is not None, "a DefaultExperiment is declared"


def test_variables_of_issue_3_are_declared(model_description):
    by_name = {v.name: v for v in model_description.modelVariables}
    for name in INPUT_NAMES:
        assert name in by_name, f"input `{name}` missing"
        assert by_name[name].causality == "input", (
            f"`{name}` has causality {by_name[name].causality}"
        )
        assert by_name[name].type == "Real"
    outputs = set(output_names(model_description))
    missing = [n for n in expected_output_names() if n not in outputs]
    assert not missing, f"outputs of issue 3 missing or not causality=output: {missing}"
    assert TRANSMISSION_FILE in by_name, f"parameter `{TRANSMISSION_FILE}` missing"
    assert by_name[TRANSMISSION_FILE].type == "String"
    assert by_name[TRANSMISSION_FILE].causality == "parameter"


def test_log_categories_declared(model_description):
    names = {c.name for c in model_description.logCategories}
    for required in ("logStatusWarning", "logStatusError", "logAll"):
        assert required in names, f"log category `{required}` not declared (have {sorted(names)})"
    # The two categories a master switches on for diagnosis, besides the status ones.
    for diagnostic in ("logSolver", "logEvents"):
        assert diagnostic in names, f"log category `{diagnostic}` not declared ({sorted(names)})"
