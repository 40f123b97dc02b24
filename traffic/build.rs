//! Records where the Python interpreter pyo3 links against lives, so the embedded interpreter finds its own
//! standard library under a bare environment, and links libpython by rpath (otherwise the loader may pick
//! Debian's libpython instead of the one we were built against).

use std::process::Command;

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    let config = pyo3_build_config::get();
    let exe = config.executable().map(str::to_string).unwrap_or_else(|| "python3".to_string());
    let base_prefix = Command::new(&exe)
        .args(["-c", "import sys; print(sys.base_prefix)"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    println!("cargo:rustc-env=INTERPLAY_BUILD_PYTHON={exe}");
    println!("cargo:rustc-env=INTERPLAY_BUILD_PYTHON_LIBDIR=python{}.{}", config.version().major, config.version().minor);
    println!("cargo:rustc-env=INTERPLAY_BUILD_PYTHONHOME={base_prefix}");
    println!("cargo:rerun-if-env-changed=PYO3_PYTHON");
    println!("cargo:rerun-if-changed=build.rs");
}
