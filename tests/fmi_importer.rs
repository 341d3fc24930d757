//! Loads the packaged FMU (`target/fmu/IdleRattle.fmu`) with the `fmi` importer crate, as a
//! third-party Rust master would: unzip, parse the model description with fmi-schema, load
//! the binary, instantiate, initialise, step 100 × 1e-4 s, read outputs. The importer's
//! logger is the real variadic C shim of fmi-sys (vsnprintf with the FMU's format), whose
//! output is captured through the `log` crate.
//!
//! Run `cargo run --release -p fmu-build` first (scripts/test.sh does).

use std::ffi::CString;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common};
use fmi::traits::FmiImport;

static CAPTURED: Mutex<Vec<(String, String)>> = Mutex::new(Vec::new());

struct Capture;

impl log::Log for Capture {
    fn enabled(&self, _: &log::Metadata) -> bool {
        true
    }
    fn log(&self, record: &log::Record) {
        if let Ok(mut c) = CAPTURED.lock() {
            c.push((record.target().to_string(), record.args().to_string()));
        }
    }
    fn flush(&self) {}
}

static LOGGER: Capture = Capture;

fn fmu_path() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| Path::new(env!("CARGO_MANIFEST_DIR")).join("target"))
        .join("fmu")
        .join("IdleRattle.fmu")
}

fn import() -> Fmi2Import {
    let path = fmu_path();
    assert!(
        path.is_file(),
        "{} is missing: run `cargo run --release -p fmu-build` first",
        path.display()
    );
    let import: Fmi2Import = fmi::import::from_path(&path)
        .unwrap_or_else(|e| panic!("importing {}: {e}", path.display()));
    assert_eq!(
        import.model_description().guid,
        idle_rattle::fmi2::guid(),
        "{} is stale (built from another variable table): run `cargo run --release -p fmu-build`",
        path.display()
    );
    import
}

fn vr(name: &str) -> u32 {
    idle_rattle::fmi2::variables::by_name(name)
        .map(|v| v.value_reference)
        .unwrap_or_else(|| panic!("no variable {name}"))
}

fn messages_of(instance: &str) -> Vec<String> {
    CAPTURED
        .lock()
        .map(|c| {
            c.iter()
                .filter(|(t, _)| t == instance)
                .map(|(_, m)| m.clone())
                .collect()
        })
        .unwrap_or_default()
}

#[test]
fn packaged_fmu_steps_with_the_fmi_importer() {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Trace));
    let import = import();
    let md = import.model_description();
    let cs = md.co_simulation.as_ref().expect("CoSimulation element");
    assert_eq!(cs.model_identifier, "IdleRattle");
    assert_eq!(cs.can_get_and_set_fmu_state, Some(true));
    assert_eq!(cs.can_serialize_fmu_state, Some(true));
    assert_eq!(cs.can_handle_variable_communication_step_size, Some(true));
    assert_eq!(cs.can_be_instantiated_only_once_per_process, Some(false));
    assert_eq!(cs.can_not_use_memory_management_functions, Some(true));

    let mut inst = import
        .instantiate_cs("importer", false, true)
        .expect("instantiate");
    assert_eq!(Common::get_version(&inst), "2.0");
    inst.setup_experiment(None, 0.0, Some(0.01)).expect("setup");
    inst.enter_initialization_mode().expect("enter init");
    inst.exit_initialization_mode().expect("exit init");

    let speed = 810.0 * std::f64::consts::PI / 30.0;
    let inputs = [
        vr("input_shaft.angle"),
        vr("input_shaft.speed"),
        vr("oil_temperature"),
    ];
    let h = 1e-4;
    for k in 0..100 {
        let t = k as f64 * h;
        inst.set_real(&inputs, &[speed * t, speed, 39.4])
            .expect("set inputs");
        inst.do_step(t, h, true)
            .unwrap_or_else(|e| panic!("doStep {k}: {e:?}"));
    }
    assert!((inst.last_successful_time().expect("status") - 0.01).abs() < 1e-12);

    let films: Vec<u32> = (1..=7)
        .map(|i| vr(&format!("mesh[{i}].film_thickness")))
        .collect();
    let mut h_drive = [f64::NAN; 7];
    inst.get_real(&films, &mut h_drive).expect("get films");
    let mut speeds = [f64::NAN; 7];
    let wheel_speeds: Vec<u32> = (1..=7).map(|i| vr(&format!("wheel[{i}].speed"))).collect();
    inst.get_real(&wheel_speeds, &mut speeds)
        .expect("get speeds");
    let mut substeps = [0];
    inst.get_integer(&[vr("solver.substeps")], &mut substeps)
        .expect("get substeps");
    // Physics-dependent (not the FFI's concern, but shows the outputs are real values): films
    // are finite and positive, wheels turn forward, the integrator substepped.
    assert!(
        h_drive.iter().all(|x| x.is_finite() && *x > 0.0),
        "films {h_drive:?}"
    );
    assert!(
        speeds.iter().all(|w| w.is_finite() && *w > 0.0),
        "speeds {speeds:?}"
    );
    assert!(substeps[0] >= 1);

    let mut name = [CString::default()];
    inst.get_string(&[vr("transmission_file")], &mut name)
        .expect("get string");
    assert_eq!(name[0].to_str(), Ok("reference-transaxle.toml"));
    inst.terminate().expect("terminate");
    // Debug logging was on: the FMU's trace went through the C logger shim.
    assert!(messages_of("importer").iter().any(|m| m == "fmi2DoStep"));
}

#[test]
fn percent_in_a_message_survives_the_c_logger() {
    let _ = log::set_logger(&LOGGER).map(|()| log::set_max_level(log::LevelFilter::Trace));
    let import = import();
    let mut inst = import
        .instantiate_cs("percent", false, false)
        .expect("instantiate");
    // If the FMU passed its message as the format, vsnprintf would interpret %s/%n here.
    let file = CString::new("x%s%n%d.toml").unwrap();
    inst.set_string(&[vr("transmission_file")], &[file])
        .expect("set string");
    inst.setup_experiment(None, 0.0, None).expect("setup");
    inst.enter_initialization_mode().expect("enter init");
    assert!(inst.exit_initialization_mode().is_err());
    let m = messages_of("percent");
    assert!(m.iter().any(|m| m.contains("\"x%s%n%d.toml\"")), "{m:?}");
}
