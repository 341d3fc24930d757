//! The binary in the packaged FMU (`target/fmu/IdleRattle.fmu`, as `cargo run --release -p
//! fmu-build` writes it): it needs at most glibc 2.17, exports exactly the fmi2 functions, and
//! the copy beside the FMU that other checks load (`fmu_build::packaged_library_path`) is it.
//! Also the reading of glibc symbol versions, NEEDED entries and `--glibc`, and the cargo
//! command a build plan runs.
//!
//! Run: `cargo run --release -p fmu-build` first, then `cargo test -p fmu-build --test
//! packaged_fmu`.

use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};

use fmu_build::{
    check_glibc_at_most, exported_symbols, fmu_path, needed_entries, newest_glibc_version,
    packaged_library_path, BuildPlan, GlibcChoice, GlibcTarget, GlibcVersion, Zig, ZigBuild,
    BINARY_PATH_IN_FMU, PORTABLE_GLIBC,
};

/// The bytes of `binaries/linux64/IdleRattle.so` in the packaged FMU.
fn binary_in_fmu() -> Vec<u8> {
    let fmu = fmu_path();
    let file = std::fs::File::open(&fmu).unwrap_or_else(|e| {
        panic!(
            "{}: {e}: run `cargo run --release -p fmu-build` first",
            fmu.display()
        )
    });
    let mut zip = zip::ZipArchive::new(file).unwrap_or_else(|e| panic!("{}: {e}", fmu.display()));
    let mut entry = zip
        .by_name(BINARY_PATH_IN_FMU)
        .unwrap_or_else(|e| panic!("{}: {BINARY_PATH_IN_FMU}: {e}", fmu.display()));
    let mut bytes = Vec::new();
    entry
        .read_to_end(&mut bytes)
        .unwrap_or_else(|e| panic!("{}: {BINARY_PATH_IN_FMU}: {e}", fmu.display()));
    bytes
}

/// The FMU's binary written to a file of its own (objdump and nm read files).
fn binary_in_fmu_as_file(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("fmu-build-packaged-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(format!("{tag}-IdleRattle.so"));
    std::fs::write(&path, binary_in_fmu()).unwrap();
    path
}

/// Remove what [`binary_in_fmu_as_file`] wrote (the directory once it is empty).
fn remove(file: &Path) {
    std::fs::remove_file(file).ok();
    if let Some(dir) = file.parent() {
        std::fs::remove_dir(dir).ok();
    }
}

#[test]
fn packaged_binary_needs_at_most_glibc_2_17() {
    let library = binary_in_fmu_as_file("glibc");
    let result = check_glibc_at_most(&library, PORTABLE_GLIBC);
    remove(&library);
    let newest = result.unwrap_or_else(|e| {
        panic!(
            "{BINARY_PATH_IN_FMU} in {}: {e}; the FMU must load on glibc 2.17 and newer: \
             build it with cargo-zigbuild (`bash scripts/setup.sh` installs it, then `cargo run \
             --release -p fmu-build`, which uses it)",
            fmu_path().display()
        )
    });
    // A Linux binary linked against glibc always has versioned symbols (memcpy, at least):
    // none means objdump read something else.
    assert!(
        newest.is_some(),
        "{BINARY_PATH_IN_FMU}: no GLIBC symbol version found by objdump -T"
    );
}

#[test]
fn packaged_binary_exports_exactly_the_fmi2_functions() {
    let library = binary_in_fmu_as_file("exports");
    let found = exported_symbols(&library);
    remove(&library);
    let Some(found) = found.unwrap_or_else(|e| panic!("{e}")) else {
        panic!(
            "`nm` is not installed, so the export table cannot be checked: install binutils \
             (`bash scripts/setup.sh` does)"
        );
    };
    let expected: BTreeSet<String> = idle_rattle::fmi2::EXPORTED_FUNCTIONS
        .iter()
        .map(|s| s.to_string())
        .collect();
    assert_eq!(found, expected, "export table of {BINARY_PATH_IN_FMU}");
}

#[test]
fn packaged_library_path_holds_the_fmus_binary() {
    let copy = packaged_library_path();
    let bytes = std::fs::read(&copy).unwrap_or_else(|e| {
        panic!(
            "{}: {e}: run `cargo run --release -p fmu-build` first",
            copy.display()
        )
    });
    assert!(
        bytes == binary_in_fmu(),
        "{} differs from {BINARY_PATH_IN_FMU} in {}: run `cargo run --release -p fmu-build`",
        copy.display(),
        fmu_path().display()
    );
}

#[test]
fn newest_glibc_version_is_read_from_objdump_output() {
    let objdump = "\
libx.so:     file format elf64-x86-64

DYNAMIC SYMBOL TABLE:
0000000000000000      DF *UND*\t0000000000000000 (GLIBC_2.2.5) free
0000000000000000      DF *UND*\t0000000000000000 (GLIBC_2.14) memcpy
0000000000000000      DF *UND*\t0000000000000000 (GLIBC_2.3.4) __memcpy_chk
0000000000000000      DF *UND*\t0000000000000000  GLIBC_2.9   pipe2
0000000000000000      DO *UND*\t0000000000000000 (GLIBC_PRIVATE) _rtld_global
";
    assert_eq!(
        newest_glibc_version(objdump),
        Some(GlibcVersion(2, 14, 0)),
        "2.14 > 2.9 > 2.3.4 > 2.2.5 (numeric, not text, order); GLIBC_PRIVATE ignored"
    );
    assert_eq!(newest_glibc_version("no versions here"), None);
    assert_eq!(GlibcVersion::parse("2.34"), Some(GlibcVersion(2, 34, 0)));
    assert_eq!(GlibcVersion::parse("2.2.5"), Some(GlibcVersion(2, 2, 5)));
    assert_eq!(GlibcVersion::parse("PRIVATE"), None);
    assert_eq!(GlibcVersion::parse("2"), None);
    assert_eq!(GlibcVersion(2, 34, 0).to_string(), "GLIBC_2.34");
    assert_eq!(GlibcVersion(2, 2, 5).to_string(), "GLIBC_2.2.5");
    assert!(GlibcVersion(2, 34, 0) > PORTABLE_GLIBC);
    assert!(GlibcVersion(2, 17, 0) <= PORTABLE_GLIBC);
}

#[test]
fn glibc_choice_parses_the_three_values_and_names_a_bad_one() {
    assert_eq!(GlibcChoice::parse("auto", "--glibc"), Ok(GlibcChoice::Auto));
    assert_eq!(
        GlibcChoice::parse("native", "--glibc"),
        Ok(GlibcChoice::Exactly(GlibcTarget::Native))
    );
    assert_eq!(
        GlibcChoice::parse("2.17", "--glibc"),
        Ok(GlibcChoice::Exactly(GlibcTarget::Glibc217))
    );
    let e = GlibcChoice::parse("2.28", "IDLE_RATTLE_GLIBC").unwrap_err();
    assert!(
        e.contains("IDLE_RATTLE_GLIBC") && e.contains("2.28") && e.contains("`native`"),
        "{e}"
    );
}

#[test]
fn needed_entries_are_read_from_objdump_output() {
    let objdump = "\
libx.so:     file format elf64-x86-64

Dynamic Section:
  NEEDED               libm.so.6
  NEEDED               libgcc_s.so.1
  NEEDED               libc.so.6
  SONAME               libx.so
  INIT                 0x0000000000001000
";
    assert_eq!(
        needed_entries(objdump),
        ["libm.so.6", "libgcc_s.so.1", "libc.so.6"]
    );
    assert!(needed_entries("no dynamic section").is_empty());
}

#[test]
fn a_build_plan_passes_the_features_and_the_target_directory_to_cargo() {
    let target = Path::new("/t/fault-injection");
    let native = BuildPlan {
        zigbuild: None,
        fallback: None,
    };
    assert_eq!(
        native.command_line(&["fault-injection"], target),
        "cargo build --release -p idle-rattle --lib --features fault-injection --target-dir \
         /t/fault-injection"
    );
    let zig = BuildPlan {
        zigbuild: Some(ZigBuild {
            cargo_zigbuild: PathBuf::from("/venv/bin/cargo-zigbuild"),
            zig: Zig::Binary {
                zig: PathBuf::from("/usr/bin/zig"),
                version: "0".to_string(),
            },
        }),
        fallback: None,
    };
    // The FMU's own build: no features.
    assert_eq!(
        zig.command_line(&[], Path::new("/t")),
        "cargo zigbuild --release -p idle-rattle --lib --target x86_64-unknown-linux-gnu.2.17 \
         --target-dir /t"
    );
    assert_eq!(
        zig.command_line(&["a", "b"], target),
        "cargo zigbuild --release -p idle-rattle --lib --target x86_64-unknown-linux-gnu.2.17 \
         --features a,b --target-dir /t/fault-injection"
    );
}
