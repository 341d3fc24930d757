//! `cargo run --release -p fmu-build [-- --glibc auto|native|2.17] [--win64 auto|yes|no]
//! [--write-committed]`: build the cdylib in release mode (for glibc 2.17 with cargo-zigbuild
//! when it is installed), check its export table and glibc baseline, and write
//! `target/fmu/IdleRattle.fmu` (and a copy of its binary, `target/fmu/IdleRattle.so`); when
//! the Windows target and MinGW-w64 are installed (or with `--win64 yes`) also build the
//! Windows binary, check its export and import tables and add it as
//! `binaries/win64/IdleRattle.dll`; with `--write-committed` also write
//! `modelDescription/modelDescription.xml`.

use std::path::PathBuf;
use std::process::ExitCode;

use fmu_build::{
    build_win64, check_exports, check_glibc_at_most, check_win64_library,
    committed_model_description_path, fmu_path, glibc_baseline, model_description,
    packaged_library_path, packaged_win64_library_path, target_dir, win64_command_line,
    win64_missing, workspace_root, BuildPlan, FmuContents, GlibcChoice, GlibcTarget, Win64Choice,
    GLIBC_ENV, PORTABLE_GLIBC, WIN64_BINARY_PATH_IN_FMU, WIN64_ENV, WIN64_LINKER, ZIGBUILD_TARGET,
};

fn usage() -> String {
    format!(
        "usage: cargo run --release -p fmu-build [-- OPTIONS]\n\
         builds the cdylib (release), checks its exports and glibc baseline, and writes\n\
         {fmu}\n\
         and {lib} (a copy of the binary in the FMU)\n\
         \n\
         options:\n\
         \x20 --glibc VALUE          the glibc the binary is linked against ({env}=VALUE does\n\
         \x20                        the same; the flag wins):\n\
         \x20                        auto    the default: 2.17 when cargo-zigbuild and zig are\n\
         \x20                                found (in .venv/bin, else on PATH), else native\n\
         \x20                                with a warning\n\
         \x20                        2.17    cargo zigbuild --target {zt}:\n\
         \x20                                the FMU loads on glibc 2.17 and newer (RHEL 8,\n\
         \x20                                Ubuntu 20.04); needs cargo-zigbuild and zig\n\
         \x20                                (`bash scripts/setup.sh` installs them into .venv),\n\
         \x20                                else an error; the build fails if the binary needs\n\
         \x20                                a newer glibc\n\
         \x20                        native  cargo build: the binary needs the glibc of this\n\
         \x20                                machine (2.34 when built on Debian 12)\n\
         \x20 --win64 VALUE          the Windows binary {win_path}\n\
         \x20                        ({win_env}=VALUE does the same; the flag wins):\n\
         \x20                        auto    the default: built when the Rust target and\n\
         \x20                                MinGW-w64 are installed, else left out with a note\n\
         \x20                        yes     built, or an error naming what is missing\n\
         \x20                        no      left out\n\
         \x20                        The build: {win_command}\n\
         \x20                        with the MinGW-w64 linker {linker}; checked to export\n\
         \x20                        exactly the fmi2 functions and to import only Windows\n\
         \x20                        system DLLs (`bash scripts/setup.sh` installs both)\n\
         \x20 --write-committed      also write {md}\n\
         \x20 --print-library-path   print the path of the copy of the packaged binary, and exit\n\
         \x20 -h, --help             this text",
        fmu = fmu_path().display(),
        lib = packaged_library_path().display(),
        env = GLIBC_ENV,
        zt = ZIGBUILD_TARGET,
        md = committed_model_description_path().display(),
        win_env = WIN64_ENV,
        win_command = win64_command_line(std::path::Path::new("target")),
        linker = WIN64_LINKER,
        win_path = WIN64_BINARY_PATH_IN_FMU,
    )
}

fn run() -> Result<(), String> {
    let mut args = std::env::args().skip(1);
    let mut write_committed = false;
    let mut choice = match std::env::var(GLIBC_ENV) {
        Ok(value) if !value.is_empty() => GlibcChoice::parse(&value, GLIBC_ENV)?,
        _ => GlibcChoice::Auto,
    };
    let mut win64 = match std::env::var(WIN64_ENV) {
        Ok(value) if !value.is_empty() => Win64Choice::parse(&value, WIN64_ENV)?,
        _ => Win64Choice::Auto,
    };
    while let Some(a) = args.next() {
        match a.as_str() {
            "--write-committed" => write_committed = true,
            "--win64" => {
                let value = args
                    .next()
                    .ok_or("--win64 needs a value: auto, yes or no")?;
                win64 = Win64Choice::parse(&value, "--win64")?;
            }
            "--glibc" => {
                let value = args
                    .next()
                    .ok_or("--glibc needs a value: auto, native or 2.17")?;
                choice = GlibcChoice::parse(&value, "--glibc")?;
            }
            "--print-library-path" => {
                println!("{}", packaged_library_path().display());
                return Ok(());
            }
            "-h" | "--help" => {
                println!("{}", usage());
                return Ok(());
            }
            other => {
                if let Some(value) = other.strip_prefix("--glibc=") {
                    choice = GlibcChoice::parse(value, "--glibc")?;
                } else if let Some(value) = other.strip_prefix("--win64=") {
                    win64 = Win64Choice::parse(value, "--win64")?;
                } else {
                    return Err(format!("unknown argument `{other}` (try --help)"));
                }
            }
        }
    }
    let root = workspace_root();
    let cargo = std::env::var_os("CARGO")
        .map(PathBuf::from)
        .unwrap_or_else(|| "cargo".into());
    let plan = BuildPlan::new(choice)?;
    if let Some(missing) = &plan.fallback {
        println!(
            "fmu-build: {missing}: building for this machine's glibc, not for glibc 2.17 (see \
             the warning at the end)"
        );
    }
    match &plan.zigbuild {
        Some(z) => println!(
            "fmu-build: building the cdylib for glibc 2.17: {} ({})",
            plan.command_line(&[], &target_dir()),
            z.describe()
        ),
        None => println!(
            "fmu-build: building the cdylib (native glibc): {}",
            plan.command_line(&[], &target_dir())
        ),
    }
    let library = plan.build(&cargo, &root)?;
    if check_exports(&library)? {
        println!(
            "fmu-build: export table checked (nm -D --defined-only): exactly the {} fmi2 functions",
            idle_rattle::fmi2::EXPORTED_FUNCTIONS.len()
        );
    } else {
        println!("fmu-build: WARNING: nm not found, export table not checked");
    }
    let newest_glibc = match plan.glibc() {
        GlibcTarget::Glibc217 => {
            let newest = check_glibc_at_most(&library, PORTABLE_GLIBC)?;
            println!(
                "fmu-build: glibc baseline checked (objdump -T): newest symbol version {}, at most {PORTABLE_GLIBC}",
                newest.map_or_else(|| "none".to_string(), |v| v.to_string())
            );
            newest
        }
        GlibcTarget::Native => match glibc_baseline(&library) {
            Ok(newest) => {
                println!(
                    "fmu-build: newest glibc symbol version required: {}",
                    newest.map_or_else(|| "none".to_string(), |v| v.to_string())
                );
                newest
            }
            Err(e) => {
                println!("fmu-build: WARNING: {e}");
                None
            }
        },
    };
    if write_committed {
        let path = committed_model_description_path();
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| format!("creating {}: {e}", dir.display()))?;
        }
        std::fs::write(&path, model_description()?)
            .map_err(|e| format!("writing {}: {e}", path.display()))?;
        println!("fmu-build: wrote {}", path.display());
    }
    let mut contents = FmuContents::assemble(&library, &root.join("resources"))?;
    let mut windows_library = None;
    let build_windows = match win64 {
        Win64Choice::Yes => true,
        Win64Choice::No => false,
        Win64Choice::Auto => {
            let missing = win64_missing()?;
            if !missing.is_empty() {
                println!(
                    "fmu-build: note: no Windows binary in this FMU: it needs {} (`bash \
                     scripts/setup.sh` installs them; `--win64 no` leaves it out without this \
                     note)",
                    missing.join(" and ")
                );
            }
            missing.is_empty()
        }
    };
    if build_windows {
        println!(
            "fmu-build: building the Windows binary: {}",
            win64_command_line(&target_dir())
        );
        let dll = build_win64(&cargo, &root, &target_dir())?;
        let imports = check_win64_library(&dll)?;
        println!(
            "fmu-build: Windows binary checked (objdump -p): exactly the {} fmi2 functions \
             exported; imports only Windows system DLLs ({})",
            idle_rattle::fmi2::EXPORTED_FUNCTIONS.len(),
            imports.join(", ")
        );
        contents.add_binary(WIN64_BINARY_PATH_IN_FMU, &dll)?;
        windows_library = Some(dll);
    }
    let fmu = fmu_path();
    contents.write_zip(&fmu)?;
    println!("fmu-build: wrote {} with:", fmu.display());
    for (name, bytes, _) in &contents.entries {
        println!("  {name} ({} bytes)", bytes.len());
    }
    let copy = packaged_library_path();
    contents.write_binary(&copy)?;
    println!(
        "fmu-build: wrote {} (the FMU's binary, built from {})",
        copy.display(),
        library.display()
    );
    let windows_copy = packaged_win64_library_path();
    match &windows_library {
        Some(dll) => {
            std::fs::copy(dll, &windows_copy).map_err(|e| {
                format!(
                    "copying {} to {}: {e}",
                    dll.display(),
                    windows_copy.display()
                )
            })?;
            println!(
                "fmu-build: wrote {} (the FMU's Windows binary)",
                windows_copy.display()
            );
        }
        // A copy left by an earlier build with the Windows binary would not be in this FMU.
        None => match std::fs::remove_file(&windows_copy) {
            Ok(()) => println!(
                "fmu-build: removed {} (this FMU has no Windows binary)",
                windows_copy.display()
            ),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
            Err(e) => return Err(format!("removing {}: {e}", windows_copy.display())),
        },
    }
    println!("fmu-build: GUID {}", idle_rattle::fmi2::guid());
    if let Some(missing) = &plan.fallback {
        let needs = newest_glibc.map_or_else(
            || "the glibc of this machine".to_string(),
            |v| format!("glibc {}.{} or newer (symbol version {v})", v.0, v.1),
        );
        eprintln!(
            "fmu-build: WARNING: native build: the FMU's binary needs {needs} on the machine \
             that loads it, and fails to load on older distributions (RHEL 8 has 2.28, Ubuntu \
             20.04 2.31). The portable build (glibc 2.17) needs cargo-zigbuild and zig \
             ({missing}): `bash scripts/setup.sh` installs both into .venv; then run fmu-build \
             again. `--glibc 2.17` makes their absence an error; `--glibc native` builds \
             natively without this warning."
        );
    }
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
