//! Two importers, one result (issue 6): the packaged FMU (`target/fmu/IdleRattle.fmu`) run by
//! the Rust `fmi` crate and by fmpy on the same inputs gives the same outputs, bit for bit.
//!
//! The inputs (the thesis's first vehicle case: 810 rpm, engine orders, 39.4 °C; 200 steps
//! of 0.1 ms) are written here to a CSV in shortest round-trip form; fmpy's `FMU2Slave` runs
//! them through `tests/python/test_robustness.py --drive` (the venv's Python:
//! `IDLE_RATTLE_PYTHON` or `.venv/bin/python`, made by scripts/setup.sh) and writes every
//! output after every step; the `fmi` crate runs the same calls in this process. Both
//! importers call the same binary with the same values in the same order, so any difference
//! is an importer (or FMU) bug: a value passed or read wrongly, a variable mixed up, a status
//! handled differently, state leaking between the two processes' instances.
//!
//! Run `cargo run --release -p fmu-build` and `bash scripts/setup.sh` first (scripts/test.sh
//! does both).

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::process::Command;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;
use idle_rattle::excitation::IdleExcitation;
use idle_rattle::fmi2::variables::{self, Causality, VarType};

const INPUTS: [&str; 5] = [
    "input_shaft.angle",
    "input_shaft.speed",
    "input_shaft.acceleration",
    "input_shaft.jerk",
    "oil_temperature",
];

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

fn fmu_path() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join("target"))
        .join("fmu")
        .join("IdleRattle.fmu")
}

fn python() -> PathBuf {
    std::env::var_os("IDLE_RATTLE_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| root().join(".venv").join("bin").join("python"))
}

fn vr(name: &str) -> u32 {
    variables::by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

/// Header and rows of a CSV of numbers.
fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("reading {}: {e}", path.display()));
    let mut lines = text.lines();
    let header = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.is_empty())
        .map(|l| {
            l.split(',')
                .map(|x| {
                    x.parse::<f64>()
                        .unwrap_or_else(|e| panic!("`{x}` in {}: {e}", path.display()))
                })
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn fmi_crate_and_fmpy_give_identical_results() {
    let fmu = fmu_path();
    assert!(
        fmu.is_file(),
        "{} is missing: run `cargo run --release -p fmu-build` first",
        fmu.display()
    );
    let python = python();
    assert!(
        python.is_file(),
        "{} is missing: run `bash scripts/setup.sh` (or set IDLE_RATTLE_PYTHON)",
        python.display()
    );
    let dir = std::env::temp_dir().join(format!("idle-rattle-importers-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();

    // The inputs, at k · 0.1 ms.
    let excitation = IdleExcitation::thesis_case_1();
    let h = 1e-4;
    let times: Vec<f64> = (0..=200).map(|k| k as f64 * h).collect();
    let rows: Vec<[f64; 5]> = times
        .iter()
        .map(|&t| {
            let x = excitation.at(t);
            [x.angle, x.speed, x.acceleration, x.jerk, x.oil_temperature]
        })
        .collect();
    let in_csv = dir.join("in.csv");
    let mut text = format!("time,{}\n", INPUTS.join(","));
    for (t, row) in times.iter().zip(&rows) {
        let cells: Vec<String> = std::iter::once(*t)
            .chain(row.iter().copied())
            .map(|x| format!("{x:?}"))
            .collect();
        text.push_str(&cells.join(","));
        text.push('\n');
    }
    std::fs::write(&in_csv, text).unwrap();

    // fmpy.
    let fmpy_csv = dir.join("fmpy.csv");
    let script = root()
        .join("tests")
        .join("python")
        .join("test_robustness.py");
    let run = Command::new(&python)
        .arg(&script)
        .arg("--drive")
        .arg(&fmu)
        .arg(&in_csv)
        .arg(&fmpy_csv)
        .output()
        .expect("run python");
    assert!(
        run.status.success(),
        "fmpy driver failed ({}):\n{}\n{}",
        run.status,
        String::from_utf8_lossy(&run.stdout),
        String::from_utf8_lossy(&run.stderr)
    );
    let (header, fmpy_rows) = read_csv(&fmpy_csv);
    assert_eq!(header.first().map(String::as_str), Some("time"));
    assert_eq!(
        fmpy_rows.len(),
        times.len(),
        "fmpy wrote {} rows",
        fmpy_rows.len()
    );

    // The fmi crate, the same calls.
    let import: Fmi2Import = fmi::import::from_path(&fmu).expect("import");
    assert_eq!(
        import.model_description().guid,
        variables::guid(),
        "{} is stale (another variable table): run `cargo run --release -p fmu-build`",
        fmu.display()
    );
    let mut inst = import
        .instantiate_cs("fmi-crate", false, false)
        .expect("instantiate");
    let input_vrs: Vec<u32> = INPUTS.iter().map(|n| vr(n)).collect();
    inst.setup_experiment(None, times[0], None).expect("setup");
    inst.enter_initialization_mode().expect("enter");
    inst.set_real(&input_vrs, &rows[0]).expect("inputs");
    inst.exit_initialization_mode().expect("exit");
    let columns: Vec<&variables::Variable> = header[1..]
        .iter()
        .map(|name| {
            let v = variables::by_name(name).unwrap_or_else(|| panic!("fmpy column {name}"));
            assert_eq!(v.causality, Causality::Output, "{name}");
            v
        })
        .collect();
    let outputs_of = |inst: &mut fmi::fmi2::instance::InstanceCS| -> Vec<f64> {
        columns
            .iter()
            .map(|v| match v.var_type {
                VarType::Real => {
                    let mut x = [f64::NAN];
                    inst.get_real(&[v.value_reference], &mut x).expect("real");
                    x[0]
                }
                VarType::Integer => {
                    let mut x = [0];
                    inst.get_integer(&[v.value_reference], &mut x)
                        .expect("integer");
                    f64::from(x[0])
                }
                _ => {
                    let mut x = [0];
                    inst.get_boolean(&[v.value_reference], &mut x)
                        .expect("boolean");
                    f64::from(x[0])
                }
            })
            .collect()
    };
    let mut fmi_rows = vec![outputs_of(&mut inst)];
    for k in 0..times.len() - 1 {
        inst.set_real(&input_vrs, &rows[k]).expect("inputs");
        inst.do_step(times[k], times[k + 1] - times[k], true)
            .unwrap_or_else(|e| panic!("doStep {k}: {e:?}"));
        fmi_rows.push(outputs_of(&mut inst));
    }
    let mut name = [CString::default()];
    inst.get_string(&[vr("transmission_file")], &mut name)
        .expect("string");
    assert_eq!(name[0].to_str(), Ok("reference-transaxle.toml"));

    // Every value of every row, bit for bit.
    let mut compared = 0;
    for (k, (a, b)) in fmi_rows.iter().zip(&fmpy_rows).enumerate() {
        assert_eq!(b[0].to_bits(), times[k].to_bits(), "row {k} time");
        for (c, v) in columns.iter().enumerate() {
            let (x, y) = (a[c], b[c + 1]);
            assert!(
                x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan()),
                "row {k} (t = {}), `{}`: fmi crate {x:?}, fmpy {y:?}",
                times[k],
                v.full_name()
            );
            compared += 1;
        }
    }
    assert!(
        columns.len() > 100,
        "only {} outputs compared",
        columns.len()
    );
    eprintln!(
        "fmi crate = fmpy: {} rows × {} outputs, {compared} values bit for bit",
        fmi_rows.len(),
        columns.len()
    );
    let _ = std::fs::remove_dir_all(&dir);
}
