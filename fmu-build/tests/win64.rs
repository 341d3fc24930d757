//! The Windows binary (`binaries/win64/IdleRattle.dll`): reading PE export and import tables
//! from `objdump -p`, which DLLs count as Windows' own, `--win64`'s values, where the binary
//! goes in the archive, and — when the packaged FMU has one (`fmu-build` builds it when the
//! Rust target and MinGW-w64 are installed) — that it passes the checks and is the copy beside
//! the FMU. That it runs and computes what the Linux binary does is
//! tests/python/test_fmu_win64.py (under Wine).

use std::io::Read;

use fmu_build::{
    check_win64_library, fmu_path, is_windows_system_dll, packaged_library_path,
    packaged_win64_library_path, pe_exports, pe_imports, FmuContents, Win64Choice,
    BINARY_PATH_IN_FMU, WIN64_BINARY_PATH_IN_FMU,
};

/// The shape of `objdump -p` output for a PE DLL (binutils 2.40), cut down.
const OBJDUMP_SAMPLE: &str = "\
The Import Tables (interpreted .idata section contents)
 vma:            Hint    Time      Forward  DLL       First
\tDLL Name: KERNEL32.dll
\tvma:  Hint/Ord Member-Name Bound-To
\t2585a\t  138  CloseHandle

\tDLL Name: api-ms-win-core-synch-l1-2-0.dll
\tvma:  Hint/Ord Member-Name Bound-To

There is an export table in .edata at 0x258000

The Export Tables (interpreted .edata section contents)

Export Address Table -- Ordinal Base 1
\t[   0] +base[   1] ad3a0 Export RVA
\t[   1] +base[   2] ad530 Export RVA

[Ordinal/Name Pointer] Table
\t[   0] fmi2CancelStep
\t[   1] fmi2DoStep

The Function Table (interpreted .pdata section contents)
";

#[test]
fn pe_tables_are_read_from_objdump_output() {
    let exports: Vec<String> = pe_exports(OBJDUMP_SAMPLE).into_iter().collect();
    assert_eq!(exports, ["fmi2CancelStep", "fmi2DoStep"]);
    assert_eq!(
        pe_imports(OBJDUMP_SAMPLE),
        ["KERNEL32.dll", "api-ms-win-core-synch-l1-2-0.dll"]
    );
    assert!(pe_exports("no tables here").is_empty());
    assert!(pe_imports("no tables here").is_empty());
}

#[test]
fn only_windows_own_dlls_count_as_system_dlls() {
    for dll in [
        "KERNEL32.dll",
        "ntdll.dll",
        "msvcrt.dll",
        "bcryptprimitives.dll",
        "api-ms-win-crt-math-l1-1-0.dll",
    ] {
        assert!(is_windows_system_dll(dll), "{dll}");
    }
    // MinGW's runtime DLLs are not on a Windows machine without MinGW.
    for dll in [
        "libgcc_s_seh-1.dll",
        "libwinpthread-1.dll",
        "libstdc++-6.dll",
    ] {
        assert!(!is_windows_system_dll(dll), "{dll}");
    }
}

#[test]
fn win64_choice_parses_and_names_the_rule() {
    assert_eq!(Win64Choice::parse("auto", "--win64"), Ok(Win64Choice::Auto));
    assert_eq!(Win64Choice::parse("yes", "--win64"), Ok(Win64Choice::Yes));
    assert_eq!(Win64Choice::parse("no", "--win64"), Ok(Win64Choice::No));
    let e = Win64Choice::parse("1", "IDLE_RATTLE_WIN64").unwrap_err();
    assert!(e.contains("IDLE_RATTLE_WIN64") && e.contains("`1`") && e.contains("`auto`"));
}

#[test]
fn the_windows_binary_goes_beside_the_linux_one() {
    let dir = std::env::temp_dir().join(format!("fmu-build-win64-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let fake_so = dir.join("libfake.so");
    let fake_dll = dir.join("fake.dll");
    std::fs::write(&fake_so, b"\x7fELF not really").unwrap();
    std::fs::write(&fake_dll, b"MZ not really").unwrap();
    let resources = fmu_build::workspace_root().join("resources");
    let mut contents = FmuContents::assemble(&fake_so, &resources).unwrap();
    contents
        .add_binary(WIN64_BINARY_PATH_IN_FMU, &fake_dll)
        .unwrap();
    let names: Vec<&str> = contents.entries.iter().map(|e| e.0.as_str()).collect();
    assert_eq!(
        names[..3],
        [
            "modelDescription.xml",
            BINARY_PATH_IN_FMU,
            WIN64_BINARY_PATH_IN_FMU
        ]
    );
    assert_eq!(names.last(), Some(&"documentation/index.html"));
    let dll = &contents.entries[2];
    assert!(
        dll.1 == b"MZ not really" && dll.2,
        "bytes and the executable flag"
    );
    let e = contents
        .add_binary(WIN64_BINARY_PATH_IN_FMU, &dir.join("missing.dll"))
        .unwrap_err();
    assert!(e.contains("missing.dll"), "{e}");
    std::fs::remove_dir_all(&dir).ok();
}

/// The Linux binary is not a Windows one: the check must say so (it cannot pass anything).
#[test]
fn the_check_rejects_a_binary_without_the_pe_export_table() {
    let so = packaged_library_path();
    if !so.is_file() {
        panic!(
            "{} is missing: run `cargo run --release -p fmu-build` first",
            so.display()
        );
    }
    let e = check_win64_library(&so).unwrap_err();
    assert!(
        e.contains("export table") && e.contains("fmi2DoStep"),
        "{e}"
    );
}

/// When the packaged FMU has a Windows binary, it passes the checks and the copy beside the
/// FMU is it. (Whether it must have one is scripts/test.sh's IDLE_RATTLE_REQUIRE_WIN64, which
/// tests/python/test_fmu_win64.py enforces.)
#[test]
fn a_packaged_windows_binary_passes_the_checks() {
    let fmu = fmu_path();
    let file = std::fs::File::open(&fmu).unwrap_or_else(|e| {
        panic!(
            "{}: {e}: run `cargo run --release -p fmu-build` first",
            fmu.display()
        )
    });
    let mut zip = zip::ZipArchive::new(file).unwrap();
    let Ok(mut entry) = zip.by_name(WIN64_BINARY_PATH_IN_FMU) else {
        eprintln!(
            "{} has no {WIN64_BINARY_PATH_IN_FMU}: nothing to check",
            fmu.display()
        );
        assert!(
            std::env::var("IDLE_RATTLE_REQUIRE_WIN64").as_deref() != Ok("1"),
            "IDLE_RATTLE_REQUIRE_WIN64=1 but {} has no {WIN64_BINARY_PATH_IN_FMU}",
            fmu.display()
        );
        return;
    };
    let mut bytes = Vec::new();
    entry.read_to_end(&mut bytes).unwrap();
    assert_eq!(&bytes[..2], b"MZ", "a PE file starts with MZ");
    let dir = std::env::temp_dir().join(format!("fmu-build-win64-pkg-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let dll = dir.join("IdleRattle.dll");
    std::fs::write(&dll, &bytes).unwrap();
    let imports = check_win64_library(&dll).unwrap();
    assert!(imports
        .iter()
        .any(|d| d.eq_ignore_ascii_case("kernel32.dll")));
    let copy = packaged_win64_library_path();
    assert_eq!(
        std::fs::read(&copy).unwrap_or_default(),
        bytes,
        "{} is not the FMU's Windows binary",
        copy.display()
    );
    std::fs::remove_dir_all(&dir).ok();
}
