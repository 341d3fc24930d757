//! The `idle-rattle` command-line tool.

use std::process::Command;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_idle-rattle"))
}

/// `inspect --json` prints `pairs` (thesis order, with name, meshing and rolling frequency and
/// transverse contact ratio) and ascending `natural_frequencies_hz`; at 800 rpm the meshing
/// frequencies are those of thesis Table 6.1.
#[test]
fn inspect_json_has_table_6_1() {
    let out = bin()
        .args(["inspect", "reference", "--json"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let pairs = v["pairs"].as_array().unwrap();
    let names = ["1st", "2nd", "3rd", "4th", "5th", "6th", "reverse"];
    let f_mesh = [173.33, 293.33, 386.67, 506.67, 466.67, 506.67, 108.33];
    let ratio = [1.45, 1.52, 1.28, 2.10, 1.82, 1.95, 1.64];
    let f_roll = [119.54, 192.98, 302.09, 241.27, 256.41, 259.83, 66.05];
    assert_eq!(pairs.len(), 7);
    for (i, p) in pairs.iter().enumerate() {
        assert_eq!(p["name"], names[i]);
        let fm = p["mesh_frequency_hz"].as_f64().unwrap();
        assert!((fm / f_mesh[i] - 1.0).abs() < 1e-3, "{}: {fm}", names[i]);
        let cr = p["transverse_contact_ratio"].as_f64().unwrap();
        assert!((cr / ratio[i] - 1.0).abs() < 0.02);
        let fr = p["rolling_frequency_hz"].as_f64().unwrap();
        assert!((fr / f_roll[i] - 1.0).abs() < 0.02);
    }
    let nf: Vec<f64> = v["natural_frequencies_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    assert_eq!(nf.len(), 12);
    assert!(nf.windows(2).all(|w| w[0] <= w[1]), "{nf:?}");
    // The fastest film ripple is the 6th pair's 3 f_roll (table 6.1 at 800 rpm), below the
    // 877 Hz of 900 rpm, so the default cap is 5e-5 s.
    let ripple = v["film_ripple_hz"].as_f64().unwrap();
    assert!((ripple / (3.0 * 259.83) - 1.0).abs() < 1e-3, "{ripple}");
    // Each pair's forcing harmonics, the strongest at 3, 3, 2, 3, 3, 3, 2.
    for (i, p) in pairs.iter().enumerate() {
        let a: Vec<f64> = p["forcing_harmonics"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(a.len(), 6);
        let strongest = (0..6).fold(0, |b, n| if a[n] > a[b] { n } else { b }) + 1;
        assert_eq!(strongest, [3, 3, 2, 3, 3, 3, 2][i], "{}: {a:?}", names[i]);
    }
    assert_eq!(v["default_max_step_s"].as_f64(), Some(5e-5));
    // At 1500 rpm: 5e-5 s × (900 / 1500)² = 1.8e-5 s, six substeps per 1e-4 s.
    let out = bin()
        .args(["inspect", "reference", "--json", "--speed-rpm", "1500"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let cap = v["default_max_step_s"].as_f64().unwrap();
    assert!((cap * 6.0 / 1e-4 - 1.0).abs() < 1e-12, "{cap}");
}

#[test]
fn inspect_text_and_options() {
    let out = bin()
        .args([
            "inspect",
            "reference",
            "--speed-rpm",
            "616.4",
            "--oil-temp",
            "28.51",
        ])
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("Natural frequencies"), "{text}");
    assert!(
        text.contains("default substep cap at 1e-4 s communication steps: 5.000e-5 s"),
        "{text}"
    );
    // Table 6.3: 1st-gear meshing frequency 133.6 Hz at 616.4 rpm.
    assert!(text.contains("133.5") || text.contains("133.6"), "{text}");
}

#[test]
fn bad_file_and_bad_options_are_reported() {
    let out = bin()
        .args(["inspect", "/nonexistent/box.toml"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("/nonexistent/box.toml") && err.contains("cannot read"),
        "{err}"
    );
    let out = bin()
        .args(["inspect", "reference", "--oil-temp", "400"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("oil_temperature"));
    let out = bin()
        .args(["inspect", "reference", "--bogus"])
        .output()
        .unwrap();
    assert!(!out.status.success());
}

#[test]
fn modes_json() {
    let out = bin()
        .args(["modes", "reference", "--json"])
        .output()
        .unwrap();
    assert!(out.status.success());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let modes = v["modes"].as_array().unwrap();
    assert_eq!(modes.len(), 12);
    for m in modes {
        assert_eq!(m["shape"].as_array().unwrap().len(), 12);
    }
}
