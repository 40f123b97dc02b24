//! Profile parsing and validation: the built-ins' geometry, name resolution, and errors that name the field.

use super::*;

fn hdl64_text() -> String {
    HDL64_TOML.to_owned()
}

fn invalid_field(text: &str) -> String {
    match LidarProfile::from_toml_str(text, "test.toml") {
        Err(ProfileError::Invalid { field, origin, .. }) => {
            assert_eq!(origin, "test.toml");
            field
        }
        other => panic!("expected an Invalid error, got {other:?}\n--- input ---\n{text}"),
    }
}

#[test]
fn builtins_have_the_documented_geometry() {
    let p = LidarProfile::builtin("hdl64").expect("hdl64 parses");
    assert_eq!((p.elevations_deg.len(), p.columns, p.rays_per_sweep()), (64, 2083, 133_312));
    assert_eq!((p.elevations_deg[0], p.elevations_deg[63]), (2.0, -24.9));
    assert!(p.elevations_deg.windows(2).all(|w| w[0] > w[1]), "hdl64 elevations not descending");
    let upper: Vec<f64> = p.elevations_deg[..32].windows(2).map(|w| w[0] - w[1]).collect();
    let lower: Vec<f64> = p.elevations_deg[32..].windows(2).map(|w| w[0] - w[1]).collect();
    assert!(upper.iter().all(|d| (d - 1.0 / 3.0).abs() < 0.01), "upper block spacing {upper:?}");
    assert!(lower.iter().all(|d| (d - 0.5).abs() < 0.03), "lower block spacing {lower:?}");
    assert!((360.0 / f64::from(p.columns) - 0.1728).abs() < 1e-4);
    assert_eq!((p.max_range_m, p.mount.z_m, p.spin_period_s), (120.0, 1.8, 0.1));

    let p = LidarProfile::builtin("hdl32").expect("hdl32 parses");
    assert_eq!((p.elevations_deg.len(), p.columns, p.rays_per_sweep()), (32, 1080, 34_560));
    assert_eq!((p.elevations_deg[0], p.elevations_deg[31]), (10.67, -30.67));
    assert!(p.elevations_deg.windows(2).all(|w| (w[0] - w[1] - 1.333).abs() < 0.01), "{:?}", p.elevations_deg);
    assert_eq!(p.max_range_m, 100.0);
}

#[test]
fn columns_cover_the_spin_once() {
    let p = LidarProfile::builtin("hdl32").expect("hdl32 parses");
    assert_eq!(p.column_dt_s(p.columns - 1), 0.0);
    assert!((p.column_dt_s(0) + 0.1 - 0.1 / 1080.0).abs() < 1e-15);
    // the last column points at the start azimuth, the middle one forward
    assert!((p.column_azimuth_rad(p.columns - 1) + std::f64::consts::PI).abs() < 1e-12);
    assert!(p.column_azimuth_rad(539).abs() < 1e-12, "{}", p.column_azimuth_rad(539));
}

#[test]
fn resolve_finds_builtins_and_files_and_lists_builtins_otherwise() {
    assert_eq!(LidarProfile::resolve("hdl32").expect("builtin").name, "hdl32");
    let dir = std::env::temp_dir().join(format!("sensor_sim_profile_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let path = dir.join("mine.toml");
    std::fs::write(&path, hdl64_text().replace("name = \"hdl64\"", "name = \"mine\"")).expect("write");
    let p = LidarProfile::resolve(path.to_str().expect("utf-8 path")).expect("file profile");
    assert_eq!(p.name, "mine");
    let err = LidarProfile::resolve("vlp16").expect_err("unknown name");
    let msg = err.to_string();
    assert!(msg.contains("vlp16") && msg.contains("hdl64, hdl32"), "{msg}");
    let missing = dir.join("missing.toml");
    let err = LidarProfile::resolve(missing.to_str().expect("utf-8")).expect_err("missing file");
    assert!(matches!(err, ProfileError::Read { .. }) && err.to_string().contains("missing.toml"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn invalid_fields_are_named() {
    let base = hdl64_text();
    let elevations = base.find("elevations_deg = [").expect("has elevations");
    let end = elevations + base[elevations..].find("\n]").expect("closing bracket") + 2;
    let with_elev = |e: &str| format!("{}elevations_deg = {e}{}", &base[..elevations], &base[end..]);
    assert_eq!(invalid_field(&with_elev("[]")), "elevations_deg");
    assert_eq!(invalid_field(&with_elev("[1.0, nan]")), "elevations_deg[1]");
    assert_eq!(invalid_field(&with_elev("[1.0, 2.0, -95.0]")), "elevations_deg[2]");
    assert_eq!(invalid_field(&base.replace("columns = 2083", "columns = 0")), "columns");
    assert_eq!(invalid_field(&base.replace("max_range_m = 120.0", "max_range_m = 0.5")), "max_range_m");
    assert_eq!(invalid_field(&base.replace("spin_period_s = 0.1", "spin_period_s = 0.0")), "spin_period_s");
    assert_eq!(invalid_field(&base.replace("z_m = 1.8", "z_m = -1.0")), "mount.z_m");
    assert_eq!(
        invalid_field(&base.replace("dropout_probability = 0.005", "dropout_probability = 1.5")),
        "realism.dropout_probability"
    );
    assert_eq!(
        invalid_field(&base.replace("reflectivity_actor = 0.8", "reflectivity_actor = -0.1")),
        "realism.intensity.reflectivity_actor"
    );
    assert_eq!(
        invalid_field(&base.replace("range_noise_sigma_m = 0.02", "range_noise_sigma_m = -0.02")),
        "realism.range_noise_sigma_m"
    );
    let err =
        LidarProfile::from_toml_str(&base.replace("columns = 2083", "colums = 2083"), "typo.toml").expect_err("typo");
    let msg = err.to_string();
    assert!(msg.contains("typo.toml") && msg.contains("colums"), "{msg}");
}
