//! The generated model description against the variable table, the committed copy, the FMI
//! schema (fmi-schema's parser); the packaging.
//!
//! Run: `cargo test -p fmu-build`.

use std::collections::BTreeMap;
use std::str::FromStr;

use fmi_schema::fmi2::{
    Causality as SCausality, Fmi2ModelDescription, Initial as SInitial, ScalarVariableElement,
    Variability as SVariability,
};
use fmu_build::{
    committed_model_description_path, documentation_html, initial_unknown_indices,
    model_description, output_indices, FmuContents, BINARY_PATH_IN_FMU, USAGE_SNIPPET,
};
use idle_rattle::fmi2::variables::{
    self, Causality, Initial, Start, VarType, Variability, Variable, VARIABLES,
};
use quick_xml::events::Event;

fn generated() -> String {
    model_description().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn committed_model_description_equals_the_generated_one() {
    let path = committed_model_description_path();
    let committed = std::fs::read_to_string(&path).unwrap_or_default();
    assert!(
        committed == generated(),
        "{} differs from the model description generated from the variable table: run \
         `cargo run --release -p fmu-build -- --write-committed` and commit the result",
        path.display()
    );
}

/// (name → attribute map) of every `<ScalarVariable>`'s type element, read with quick-xml
/// (fmi-schema does not keep `unit`/`displayUnit`/`min`/`max`).
fn type_element_attributes(xml: &str) -> BTreeMap<String, BTreeMap<String, String>> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = BTreeMap::new();
    let mut current: Option<String> = None;
    loop {
        match reader.read_event() {
            Ok(Event::Start(e)) | Ok(Event::Empty(e)) => {
                let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
                let attrs: BTreeMap<String, String> = e
                    .attributes()
                    .filter_map(|a| a.ok())
                    .map(|a| {
                        (
                            String::from_utf8_lossy(a.key.as_ref()).into_owned(),
                            a.unescape_value()
                                .map(|v| v.into_owned())
                                .unwrap_or_default(),
                        )
                    })
                    .collect();
                if name == "ScalarVariable" {
                    current = attrs.get("name").cloned();
                } else if let Some(var) = current.take() {
                    out.insert(var, attrs);
                }
            }
            Ok(Event::Eof) => break,
            Err(e) => panic!("XML: {e}"),
            _ => {}
        }
    }
    out
}

#[test]
fn generated_xml_parses_with_fmi_schema_and_matches_the_table() {
    let xml = generated();
    let md = Fmi2ModelDescription::from_str(&xml).unwrap_or_else(|e| panic!("fmi-schema: {e}"));
    assert_eq!(md.fmi_version, "2.0");
    assert_eq!(md.guid, variables::guid());
    assert_eq!(md.variable_naming_convention.as_deref(), Some("structured"));
    let cs = md.co_simulation.as_ref().expect("CoSimulation");
    assert_eq!(cs.model_identifier, "IdleRattle");
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_not_use_memory_management_functions, Some(true));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.can_interpolate_inputs, Some(false));
    assert_eq!(cs.max_output_derivative_order, Some(0));
    let de = md.default_experiment.as_ref().expect("DefaultExperiment");
    assert_eq!(
        (de.start_time, de.stop_time, de.step_size),
        (Some(0.0), Some(1.0), Some(1e-4))
    );

    let types = type_element_attributes(&xml);
    assert_eq!(md.model_variables.variables.len(), VARIABLES.len());
    for (sv, var) in md.model_variables.variables.iter().zip(VARIABLES.iter()) {
        let name = var.full_name();
        assert_eq!(sv.name, name);
        assert_eq!(sv.value_reference, var.value_reference, "{name}");
        let causality = match var.causality {
            Causality::Parameter => SCausality::Parameter,
            Causality::CalculatedParameter => SCausality::CalculatedParameter,
            Causality::Input => SCausality::Input,
            Causality::Output => SCausality::Output,
        };
        assert_eq!(sv.causality, causality, "{name}");
        let variability = match var.variability {
            Variability::Fixed => SVariability::Fixed,
            Variability::Tunable => SVariability::Tunable,
            Variability::Discrete => SVariability::Discrete,
            Variability::Continuous => SVariability::Continuous,
        };
        assert_eq!(sv.variability, Some(variability), "{name}");
        let initial = var.initial.map(|i| match i {
            Initial::Exact => SInitial::Exact,
            Initial::Calculated => SInitial::Calculated,
        });
        assert_eq!(sv.initial, initial, "{name}");
        let attrs = types
            .get(&name)
            .unwrap_or_else(|| panic!("{name}: no type element"));
        assert_eq!(
            attrs.get("unit").map(String::as_str),
            var.unit,
            "{name}: unit"
        );
        assert_eq!(
            attrs.get("displayUnit").map(String::as_str),
            var.display_unit,
            "{name}: displayUnit"
        );
        assert_eq!(
            attrs.get("min").map(|s| s.parse::<f64>().unwrap()),
            var.min,
            "{name}: min"
        );
        assert_eq!(
            attrs.get("max").map(|s| s.parse::<f64>().unwrap()),
            var.max,
            "{name}: max"
        );
        let start = (var.start != Start::None).then_some(var.start);
        match (&sv.elem, var.var_type, start) {
            (ScalarVariableElement::Real(r), VarType::Real, start) => {
                let expected = match start {
                    Some(Start::Real(x)) => Some(x),
                    None => None,
                    other => panic!("{name}: start {other:?}"),
                };
                assert_eq!(r.start, expected, "{name}: start");
            }
            (ScalarVariableElement::Integer(i), VarType::Integer, start) => {
                let expected = match start {
                    Some(Start::Integer(x)) => Some(x),
                    None => None,
                    other => panic!("{name}: start {other:?}"),
                };
                assert_eq!(i.start, expected, "{name}: start");
            }
            (ScalarVariableElement::Boolean(b), VarType::Boolean, start) => {
                let expected = match start {
                    Some(Start::Boolean(x)) => Some(x),
                    None => None,
                    other => panic!("{name}: start {other:?}"),
                };
                assert_eq!(b.start, expected, "{name}: start");
            }
            (ScalarVariableElement::String, VarType::String, Some(Start::String(s))) => {
                assert_eq!(attrs.get("start").map(String::as_str), Some(s));
            }
            (ScalarVariableElement::Enumeration, VarType::Enumeration, Some(Start::Integer(s))) => {
                assert_eq!(attrs.get("start"), Some(&s.to_string()));
                assert_eq!(
                    attrs.get("declaredType").map(String::as_str),
                    var.declared_type
                );
            }
            (elem, t, s) => panic!("{name}: element {elem:?} vs type {t:?}, start {s:?}"),
        }
    }

    // ModelStructure: exactly the outputs, in order, without direct feedthrough; initial
    // unknowns = outputs + calculated parameters.
    let outputs: Vec<usize> = md
        .model_structure
        .outputs
        .unknowns
        .iter()
        .map(|u| {
            assert!(u.dependencies.is_empty());
            u.index as usize
        })
        .collect();
    let expected_outputs: Vec<usize> = VARIABLES
        .iter()
        .enumerate()
        .filter(|(_, v)| v.causality == Causality::Output)
        .map(|(i, _)| i + 1)
        .collect();
    assert_eq!(outputs, expected_outputs);
    assert_eq!(outputs, output_indices());
    let initial: Vec<usize> = md
        .model_structure
        .initial_unknowns
        .unknowns
        .iter()
        .map(|u| u.index as usize)
        .collect();
    assert_eq!(initial, initial_unknown_indices());
    // 12 eigenfrequencies, 7 effective backlashes, 7 effective bore clearances.
    assert_eq!(initial.len(), expected_outputs.len() + 12 + 14);
    assert!(md.model_structure.derivatives.unknowns.is_empty());

    // Units: every unit and display unit used is declared, degC with its offset, rpm 30/pi.
    let units = md.unit_definitions.as_ref().expect("UnitDefinitions");
    for var in VARIABLES.iter() {
        if let Some(u) = var.unit {
            let def = units
                .units
                .iter()
                .find(|d| d.name == u)
                .unwrap_or_else(|| panic!("unit {u}"));
            if let Some(d) = var.display_unit {
                assert!(def.display_unit.iter().any(|x| x.name == d), "{u}: {d}");
            }
        }
    }
    let unit = |n: &str| units.units.iter().find(|d| d.name == n).unwrap();
    let degc = unit("degC").base_unit.as_ref().unwrap();
    assert_eq!((degc.k, degc.offset), (Some(1), Some(273.15)));
    let rpm = unit("rad/s")
        .display_unit
        .iter()
        .find(|d| d.name == "rpm")
        .unwrap();
    assert!((rpm.factor.unwrap() - 30.0 / std::f64::consts::PI).abs() < 1e-15);
    let um = unit("m")
        .display_unit
        .iter()
        .find(|d| d.name == "um")
        .unwrap();
    assert_eq!(um.factor, Some(1e6));
    let categories: Vec<&str> = md
        .log_categories
        .as_ref()
        .unwrap()
        .categories
        .iter()
        .map(|c| c.name.as_str())
        .collect();
    for c in [
        "logStatusWarning",
        "logStatusError",
        "logAll",
        "logSolver",
        "logEvents",
    ] {
        assert!(categories.contains(&c), "{c}");
    }
}

#[test]
fn brief_variables_exist_with_their_units() {
    let expect = |name: &str, unit: Option<&str>, causality: Causality| {
        let v: &Variable = variables::by_name(name).unwrap_or_else(|| panic!("{name} missing"));
        assert_eq!(v.unit, unit, "{name}");
        assert_eq!(v.causality, causality, "{name}");
    };
    expect("input_shaft.angle", Some("rad"), Causality::Input);
    expect("input_shaft.speed", Some("rad/s"), Causality::Input);
    expect("input_shaft.acceleration", Some("rad/s2"), Causality::Input);
    expect("input_shaft.jerk", Some("rad/s3"), Causality::Input);
    expect("oil_temperature", Some("degC"), Causality::Input);
    for i in 1..=7 {
        expect(
            &format!("wheel[{i}].acceleration"),
            Some("rad/s2"),
            Causality::Output,
        );
        expect(
            &format!("wheel[{i}].speed"),
            Some("rad/s"),
            Causality::Output,
        );
        expect(&format!("wheel[{i}].angle"), Some("rad"), Causality::Output);
        for m in [
            "film_thickness",
            "coast_film_thickness",
            "min_film_thickness",
            "min_coast_film_thickness",
        ] {
            expect(&format!("mesh[{i}].{m}"), Some("m"), Causality::Output);
        }
        expect(&format!("mesh[{i}].force"), Some("N"), Causality::Output);
        expect(
            &format!("mesh[{i}].friction_force"),
            Some("N"),
            Causality::Output,
        );
        expect(
            &format!("mesh[{i}].drag_torque"),
            Some("N.m"),
            Causality::Output,
        );
        expect(
            &format!("mesh[{i}].rattle_ratio"),
            Some("1"),
            Causality::Output,
        );
        expect(
            &format!("mesh[{i}].wheel_rattle_ratio"),
            Some("1"),
            Causality::Output,
        );
        expect(
            &format!("mesh[{i}].squeeze_to_roll"),
            Some("1"),
            Causality::Output,
        );
        expect(&format!("mesh[{i}].impacts"), None, Causality::Output);
        expect(
            &format!("mesh[{i}].regime_warning"),
            None,
            Causality::Output,
        );
        expect(
            &format!("mesh[{i}].backlash"),
            Some("m"),
            Causality::Parameter,
        );
        expect(
            &format!("mesh[{i}].bore_clearance"),
            Some("m"),
            Causality::Parameter,
        );
        expect(
            &format!("mesh[{i}].effective_backlash"),
            Some("m"),
            Causality::CalculatedParameter,
        );
        expect(
            &format!("mesh[{i}].effective_bore_clearance"),
            Some("m"),
            Causality::CalculatedParameter,
        );
    }
    for j in 1..=2 {
        expect(&format!("shaft[{j}].x"), Some("m"), Causality::Output);
        expect(&format!("shaft[{j}].y"), Some("m"), Causality::Output);
    }
    for k in 1..=4 {
        expect(
            &format!("bearing[{k}].force_x"),
            Some("N"),
            Causality::Output,
        );
        expect(
            &format!("bearing[{k}].force_y"),
            Some("N"),
            Causality::Output,
        );
    }
    expect(
        "input_shaft.reaction_torque",
        Some("N.m"),
        Causality::Output,
    );
    expect("oil_viscosity", Some("Pa.s"), Causality::Output);
    expect("solver.substeps", None, Causality::Output);
    expect("transmission_file", None, Causality::Parameter);
    expect("model.dof", None, Causality::Parameter);
    expect("model.single_pair", None, Causality::Parameter);
    expect("model.flank_model", None, Causality::Parameter);
    expect("solver.method", None, Causality::Parameter);
    expect("solver.fixed_step", Some("s"), Causality::Parameter);
    expect("solver.tolerance", Some("m"), Causality::Parameter);
    expect("initial.steady_film", None, Causality::Parameter);
    expect(
        "initial.drive_film_fraction",
        Some("1"),
        Causality::Parameter,
    );
    for k in 1..=12 {
        expect(
            &format!("eigen.frequency[{k}]"),
            Some("Hz"),
            Causality::CalculatedParameter,
        );
    }
}

/// The clearance overrides start at 0 = "use the transmission file's value" (so that writing
/// the start value changes nothing, whatever the file), which their description says, with
/// the unit; the values used are fixed calculated parameters without a start value, listed
/// among the initial unknowns.
#[test]
fn clearance_overrides_start_at_zero_and_the_values_used_are_calculated() {
    let xml = generated();
    let types = type_element_attributes(&xml);
    let md = Fmi2ModelDescription::from_str(&xml).expect("fmi-schema parses it");
    let initial: Vec<usize> = initial_unknown_indices();
    for i in 1..=7 {
        for (name, lowest) in [
            (format!("mesh[{i}].backlash"), "1e-6"),
            (format!("mesh[{i}].bore_clearance"), "1e-7"),
        ] {
            let attrs = &types[&name];
            assert_eq!(attrs["start"], "0", "{name}");
            assert_eq!(attrs["min"], "0", "{name}");
            assert_eq!(attrs["max"], "0.001", "{name}");
            assert_eq!(attrs["unit"], "m", "{name}");
            let var = variables::by_name(&name).unwrap();
            for words in [
                "0, the start value, uses the transmission file's",
                "in m (displayed in um)",
                lowest,
            ] {
                assert!(var.description.contains(words), "{name}: {words}");
            }
        }
        for name in [
            format!("mesh[{i}].effective_backlash"),
            format!("mesh[{i}].effective_bore_clearance"),
        ] {
            let sv = md
                .model_variables
                .variables
                .iter()
                .find(|v| v.name == name)
                .unwrap_or_else(|| panic!("{name} missing"));
            assert_eq!(sv.causality, SCausality::CalculatedParameter, "{name}");
            assert_eq!(sv.variability, Some(SVariability::Fixed), "{name}");
            assert_eq!(sv.initial, Some(SInitial::Calculated), "{name}");
            assert!(!types[&name].contains_key("start"), "{name}: no start");
            assert_eq!(types[&name]["unit"], "m", "{name}");
            let index = variables::by_name(&name).unwrap().value_reference as usize + 1;
            assert!(initial.contains(&index), "{name}: an initial unknown");
        }
    }
    let speed = &types["input_shaft.speed"]["start"];
    assert!((speed.parse::<f64>().unwrap() - 84.823).abs() < 1e-3);
}

#[test]
fn documentation_lists_every_variable_and_the_usage() {
    let html = documentation_html();
    for v in VARIABLES.iter() {
        assert!(
            html.contains(&format!("<code>{}</code>", v.full_name())),
            "{}",
            v.full_name()
        );
    }
    // The usage example, whole, as the page's code block (tests/python/test_readme_snippets.py
    // runs it against the packaged FMU).
    let escaped = USAGE_SNIPPET
        .replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;");
    assert!(
        html.contains(&format!(
            "<h2>Usage with fmpy</h2>\n<pre><code>{escaped}</code></pre>"
        )),
        "the usage snippet is not the page's code block"
    );
    assert!(html.contains("Petrov"));
    // Units and display units in their cells: the row of each variable, from its name to
    // its display unit.
    for (name, cells) in [
        (
            "mesh[1].backlash",
            "<td>parameter</td><td>fixed</td><td>Real</td><td>m</td><td>um</td>",
        ),
        (
            "input_shaft.speed",
            "<td>input</td><td>continuous</td><td>Real</td><td>rad/s</td><td>rpm</td>",
        ),
        (
            "oil_temperature",
            "<td>input</td><td>continuous</td><td>Real</td><td>degC</td><td></td>",
        ),
    ] {
        let vr = variables::by_name(name).unwrap().value_reference;
        let row = format!("<tr><td><code>{name}</code></td><td>{vr}</td>{cells}");
        assert!(html.contains(&row), "{row}");
    }
}

#[test]
fn fmu_archive_has_the_standard_layout() {
    let dir = std::env::temp_dir().join(format!("fmu-build-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fake_library = dir.join("libfake.so");
    std::fs::write(&fake_library, b"\x7fELF not really").unwrap();
    let resources = fmu_build::workspace_root().join("resources");
    let contents = FmuContents::assemble(&fake_library, &resources).unwrap();
    let fmu = dir.join("out").join("IdleRattle.fmu");
    contents.write_zip(&fmu).unwrap();
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&fmu).unwrap()).unwrap();
    let names: Vec<String> = (0..zip.len())
        .map(|i| zip.by_index(i).unwrap().name().to_string())
        .collect();
    assert!(names.contains(&"modelDescription.xml".to_string()));
    assert!(names.contains(&BINARY_PATH_IN_FMU.to_string()));
    assert!(names.contains(&"resources/reference-transaxle.toml".to_string()));
    assert!(names.contains(&"documentation/index.html".to_string()));
    let mut xml = String::new();
    std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut xml)
        .unwrap();
    assert_eq!(xml, generated());
    let so = zip.by_name(BINARY_PATH_IN_FMU).unwrap();
    assert_eq!(so.compression(), zip::CompressionMethod::Deflated);
    assert_eq!(so.unix_mode().map(|m| m & 0o777), Some(0o755));
    drop(so);
    // Reproducible: the same contents give the same bytes.
    let again = dir.join("again.fmu");
    contents.write_zip(&again).unwrap();
    assert_eq!(std::fs::read(&fmu).unwrap(), std::fs::read(&again).unwrap());
    std::fs::remove_dir_all(&dir).ok();
}

/// The documentation's departures from the printed thesis are the README's, all of them: the
/// numbered items of that section, in order, each with its title in bold and no Markdown left
/// over. (Until session 34 the page carried its own list of 7 of the README's 19.)
#[test]
fn documentation_carries_every_departure_of_the_readme() {
    let readme = include_str!("../../README.md");
    let section: Vec<&str> = readme
        .lines()
        .skip_while(|l| *l != fmu_build::DEPARTURES_HEADING)
        .skip(1)
        .take_while(|l| !l.starts_with('#'))
        .collect();
    let numbers: Vec<usize> = section
        .iter()
        .filter_map(|l| l.split_once(". ").and_then(|(n, _)| n.parse().ok()))
        .collect();
    assert!(numbers.len() >= 19, "{numbers:?}");
    assert_eq!(numbers, (1..=numbers.len()).collect::<Vec<_>>());
    let (intro, items) = fmu_build::thesis_departures(readme).unwrap();
    assert_eq!(items.len(), numbers.len());
    assert!(!intro.is_empty());
    let html = documentation_html();
    let part = html
        .split("<h2>Where the model departs from the printed thesis, and why</h2>")
        .nth(1)
        .and_then(|rest| rest.split("<h2>").next())
        .expect("the departures on the page");
    assert_eq!(part.matches("<li>").count(), numbers.len());
    for title in [
        "Gap mapping (eq. 3.23/4.12).",
        "Reversed entrainment, and no tension in the film.",
        "Rattle ratio (section 2.6, 3.8.2).",
    ] {
        assert!(part.contains(&format!("<li><b>{title}</b>")), "{title}");
    }
    assert!(part.contains("<code>GapMapping::PrintedDivide</code>"));
    assert!(part.contains("<i>divides</i>"));
    assert!(!part.contains("**") && !part.contains('`'), "{part}");
    assert_eq!(
        fmu_build::inline_markdown("a `x<y` **b** *c* 2 * 3"),
        "a <code>x&lt;y</code> <b>b</b> <i>c</i> 2 * 3"
    );
}
