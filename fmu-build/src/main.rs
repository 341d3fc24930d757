//! `cargo run --release -p fmu-build [-- --write-committed]`: build the cdylib in release
//! mode, check its export table, and write `target/fmu/IdleRattle.fmu`; with
//! `--write-committed` also write `modelDescription/modelDescription.xml`.

use std::path::PathBuf;
use std::process::{Command, ExitCode};

use fmu_build::{
    check_exports, committed_model_description_path, fmu_path, glibc_baseline, model_description,
    release_library_path, workspace_root, FmuContents,
};

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut write_committed = false;
    for a in &args {
        match a.as_str() {
            "--write-committed" => write_committed = true,
            "-h" | "--help" => {
                println!(
                    "usage: cargo run --release -p fmu-build [-- --write-committed]\n\
                     builds the cdylib (release), checks its exports and writes {}",
                    fmu_path().display()
                );
                return Ok(());
            }
            other => return Err(format!("unknown argument `{other}` (try --help)")),
        }
    }
    let root = workspace_root();
    let cargo = std::env::var_os("CARGO")
        .map(PathBuf::from)
        .unwrap_or_else(|| "cargo".into());
    println!("fmu-build: building the cdylib: cargo build --release -p idle-rattle --lib");
    let status = Command::new(&cargo)
        .args(["build", "--release", "-p", "idle-rattle", "--lib"])
        .current_dir(&root)
        .status()
        .map_err(|e| format!("running {}: {e}", cargo.display()))?;
    if !status.success() {
        return Err(format!("cargo build failed ({status})"));
    }
    let library = release_library_path();
    if !library.is_file() {
        return Err(format!("expected {} after the build", library.display()));
    }
    if check_exports(&library)? {
        println!(
            "fmu-build: export table checked (nm -D --defined-only): exactly the {} fmi2 functions",
            idle_rattle::fmi2::EXPORTED_FUNCTIONS.len()
        );
    } else {
        println!("fmu-build: WARNING: nm not found, export table not checked");
    }
    if let Some(glibc) = glibc_baseline(&library) {
        println!("fmu-build: newest glibc symbol version required: {glibc}");
    }
    if write_committed {
        let path = committed_model_description_path();
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        }
        std::fs::write(&path, model_description()?)
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
        println!("fmu-build: wrote {}", path.display());
    }
    let contents = FmuContents::assemble(&library, &root.join("resources"))?;
    let fmu = fmu_path();
    contents.write_zip(&fmu)?;
    println!("fmu-build: wrote {} with:", fmu.display());
    for (name, bytes, _) in &contents.entries {
        println!("  {name} ({} bytes)", bytes.len());
    }
    println!("fmu-build: GUID {}", idle_rattle::fmi2::guid());
    Ok(())
}

fn main() -> ExitCode {
    match run() {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("fmu-build: error: {e}");
            ExitCode::FAILURE
        }
    }
}
