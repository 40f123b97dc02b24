//! Links libpython by rpath into the harness binary (see traffic/build.rs for why); with the `tch` feature,
//! libtorch's folder too, found the way torch-sys finds it (`LIBTORCH`, else the `torch` of the first
//! `python3` on `PATH` under `LIBTORCH_USE_PYTORCH`), so the binary runs without `LD_LIBRARY_PATH`.

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    println!("cargo:rerun-if-changed=build.rs");
    if std::env::var_os("CARGO_FEATURE_TCH").is_some() {
        println!("cargo:rerun-if-env-changed=LIBTORCH");
        println!("cargo:rerun-if-env-changed=LIBTORCH_USE_PYTORCH");
        let lib = match std::env::var("LIBTORCH") {
            Ok(root) => Some(std::path::Path::new(&root).join("lib")),
            Err(_) => std::process::Command::new("python3")
                .args(["-c", "import os, torch; print(os.path.join(os.path.dirname(torch.__file__), 'lib'))"])
                .output()
                .ok()
                .filter(|o| o.status.success())
                .map(|o| std::path::PathBuf::from(String::from_utf8_lossy(&o.stdout).trim())),
        };
        if let Some(lib) = lib {
            println!("cargo:rustc-link-arg-bins=-Wl,-rpath,{}", lib.display());
        }
    }
}
