//! Links libpython by rpath into the harness binary (see traffic/build.rs for why).

fn main() {
    pyo3_build_config::add_libpython_rpath_link_args();
    println!("cargo:rerun-if-changed=build.rs");
}
