//! The project's own Python: a virtual environment with the pinned requirements, created on first use, and
//! the embedded interpreter pointed at it (works without an activated venv and under `env -i`).

use std::fs::{self, File};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use pyo3::prelude::*;
use sha2::{Digest, Sha256};

use crate::error::TrafficError;

/// The pinned requirements, compiled in so the binary installs exactly what it was built with.
pub const REQUIREMENTS: &str = include_str!("../../python/requirements.txt");
const BUILD_PYTHON: &str = env!("INTERPLAY_BUILD_PYTHON");
const BUILD_PYTHONHOME: &str = env!("INTERPLAY_BUILD_PYTHONHOME");
const STAMP: &str = ".interplay-requirements.sha256";

/// Where the project's Python lives.
#[derive(Debug, Clone)]
pub struct PythonEnv {
    /// The venv folder.
    pub venv: PathBuf,
    /// Its site-packages.
    pub site_packages: PathBuf,
    /// Its interpreter.
    pub python: PathBuf,
}

impl PythonEnv {
    /// SUMO_HOME of the eclipse-sumo wheel.
    pub fn sumo_home(&self) -> PathBuf {
        self.site_packages.join("sumo")
    }

    /// A SUMO binary (`sumo`, `netconvert`, ...) of the eclipse-sumo wheel.
    pub fn sumo_binary(&self, name: &str) -> PathBuf {
        self.sumo_home().join("bin").join(name)
    }

    /// A command for one of SUMO's binaries with SUMO_HOME set.
    pub fn sumo_command(&self, name: &str) -> Command {
        let mut cmd = Command::new(self.sumo_binary(name));
        cmd.env("SUMO_HOME", self.sumo_home());
        cmd
    }
}

/// The repository root: `$INTERPLAY_HOME`, else the checkout this binary was built from.
pub fn project_root() -> PathBuf {
    match std::env::var_os("INTERPLAY_HOME") {
        Some(p) => PathBuf::from(p),
        None => Path::new(env!("CARGO_MANIFEST_DIR")).parent().map(Path::to_path_buf).unwrap_or_default(),
    }
}

/// The venv folder: `$INTERPLAY_VENV`, else `.venv` at the repository root.
pub fn venv_dir() -> PathBuf {
    match std::env::var_os("INTERPLAY_VENV") {
        Some(p) => PathBuf::from(p),
        None => project_root().join(".venv"),
    }
}

/// Makes sure the venv exists with exactly the pinned requirements, creating it (once, under a file lock, so
/// parallel processes wait for one another) and printing what it does.
pub fn ensure_venv() -> Result<PythonEnv, TrafficError> {
    ensure_pinned(&venv_dir(), REQUIREMENTS, "the pinned Python requirements (SUMO, libsumo, highway-env)")
}

/// Benchmark-only: PyTorch (CPU use of the PyPI wheel), the peer of `harness bench model`. Installed on demand
/// into its own venv (`.venv-bench-torch` beside the project venv), never into the project venv, never in CI.
pub const TORCH_BENCH_REQUIREMENTS: &str = include_str!("../../python/requirements-bench-torch.txt");

/// Makes sure the PyTorch benchmark venv exists with its pinned requirements (several GB on first use).
pub fn ensure_torch_bench_venv() -> Result<PythonEnv, TrafficError> {
    let venv = venv_dir().with_file_name(".venv-bench-torch");
    ensure_pinned(&venv, TORCH_BENCH_REQUIREMENTS, "the benchmark-only PyTorch (about 3 GB to download, 5.4 GB on disk)")
}

/// A venv at `venv` holding exactly `requirements` (stamped with their sha256), installed under a file lock.
fn ensure_pinned(venv: &Path, requirements: &str, what: &str) -> Result<PythonEnv, TrafficError> {
    let env = locate(venv);
    let want: String = Sha256::digest(requirements.as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    if is_ready(venv, &want) {
        return Ok(env);
    }
    let parent = venv.parent().unwrap_or(Path::new("."));
    fs::create_dir_all(parent).map_err(|e| TrafficError::io(parent, e))?;
    let lock_path = venv.with_extension("lock");
    let lock = File::create(&lock_path).map_err(|e| TrafficError::io(&lock_path, e))?;
    lock.lock().map_err(|e| TrafficError::io(&lock_path, e))?;
    // Another process may have finished the install while we waited for the lock.
    if !is_ready(venv, &want) {
        install(venv, &env, &want, requirements, what)?;
    }
    Ok(env)
}

fn locate(venv: &Path) -> PythonEnv {
    let version = python_version_dir();
    PythonEnv {
        venv: venv.to_path_buf(),
        site_packages: venv.join("lib").join(version).join("site-packages"),
        python: venv.join("bin").join("python"),
    }
}

/// `python3.X` of the interpreter we were built against (pyo3 links that one, so the venv must match).
fn python_version_dir() -> &'static str {
    env!("INTERPLAY_BUILD_PYTHON_LIBDIR")
}

fn is_ready(venv: &Path, want: &str) -> bool {
    fs::read_to_string(venv.join(STAMP)).map(|s| s.trim() == want).unwrap_or(false)
}

fn install(venv: &Path, env: &PythonEnv, want: &str, requirements: &str, what: &str) -> Result<(), TrafficError> {
    let req_path = venv.with_extension("requirements.txt");
    if !env.python.exists() {
        eprintln!("interplay: creating the Python virtual environment {} (first use) with {BUILD_PYTHON}", venv.display());
        run_step(Command::new(BUILD_PYTHON).args(["-m", "venv", "--clear"]).arg(venv), "create the venv", &format!("{BUILD_PYTHON} -m venv {}", venv.display()))?;
    }
    fs::write(&req_path, requirements).map_err(|e| TrafficError::io(&req_path, e))?;
    eprintln!("interplay: installing {what} into {} ...", venv.display());
    let manual = format!("{} -m pip install -r {}", env.python.display(), req_path.display());
    run_step(
        Command::new(&env.python).args(["-m", "pip", "install", "--disable-pip-version-check", "-r"]).arg(&req_path),
        "install the requirements",
        &manual,
    )?;
    let stamp = venv.join(STAMP);
    let tmp = venv.join(format!("{STAMP}.tmp"));
    File::create(&tmp)
        .and_then(|mut f| f.write_all(want.as_bytes()))
        .and_then(|()| fs::rename(&tmp, &stamp))
        .map_err(|e| TrafficError::io(&stamp, e))?;
    let _ = fs::remove_file(&req_path);
    eprintln!("interplay: Python environment ready at {}", venv.display());
    Ok(())
}

fn run_step(cmd: &mut Command, what: &str, manual: &str) -> Result<(), TrafficError> {
    // pip's progress goes to our stderr so the user sees it; stdout stays clean for the harness's own output.
    let status = cmd.stdin(Stdio::null()).stdout(Stdio::from(std::io::stderr())).status();
    match status {
        Ok(s) if s.success() => Ok(()),
        Ok(s) => Err(TrafficError::PythonEnv(format!(
            "could not {what} ({s}); the output above says why (no network to PyPI, no disk space, ...). \
             Fix that and rerun, or run it yourself: {manual}"
        ))),
        Err(e) => Err(TrafficError::PythonEnv(format!("could not {what}: {e}; run it yourself: {manual}"))),
    }
}

/// Benchmark-only packages (Open3D), installed on demand into the same venv, constrained by the pinned
/// requirements so the simulation stack never moves.
pub const BENCH_REQUIREMENTS: &str = include_str!("../../python/requirements-bench.txt");

/// Installs the benchmark-only requirements into the project venv (once; stamped like the main ones).
pub fn ensure_bench_packages() -> Result<PythonEnv, TrafficError> {
    let env = ensure_venv()?;
    let stamp = env.venv.join(".interplay-bench.sha256");
    let want: String = Sha256::digest([REQUIREMENTS, BENCH_REQUIREMENTS].concat().as_bytes()).iter().map(|b| format!("{b:02x}")).collect();
    if fs::read_to_string(&stamp).map(|s| s.trim() == want).unwrap_or(false) {
        return Ok(env);
    }
    let lock_path = env.venv.with_extension("lock");
    let lock = File::create(&lock_path).map_err(|e| TrafficError::io(&lock_path, e))?;
    lock.lock().map_err(|e| TrafficError::io(&lock_path, e))?;
    let dir = env.venv.join(".interplay-req");
    fs::create_dir_all(&dir).map_err(|e| TrafficError::io(&dir, e))?;
    let (req, cons) = (dir.join("requirements-bench.txt"), dir.join("requirements.txt"));
    fs::write(&req, BENCH_REQUIREMENTS).and_then(|()| fs::write(&cons, REQUIREMENTS)).map_err(|e| TrafficError::io(&dir, e))?;
    eprintln!("interplay: installing the benchmark-only Python packages (Open3D) into {} ...", env.venv.display());
    let manual = format!("{} -m pip install -r {} -c {}", env.python.display(), req.display(), cons.display());
    run_step(
        Command::new(&env.python).args(["-m", "pip", "install", "--disable-pip-version-check", "-r"]).arg(&req).arg("-c").arg(&cons),
        "install the benchmark requirements",
        &manual,
    )?;
    fs::write(&stamp, &want).map_err(|e| TrafficError::io(&stamp, e))?;
    Ok(env)
}

static INTERPRETER: OnceLock<Result<PythonEnv, String>> = OnceLock::new();

/// Starts the embedded interpreter on the project's venv (once per process) and returns the venv.
pub fn init_python() -> Result<PythonEnv, TrafficError> {
    INTERPRETER.get_or_init(|| init_once().map_err(|e| e.to_string())).clone().map_err(TrafficError::PythonEnv)
}

fn init_once() -> Result<PythonEnv, TrafficError> {
    let env = ensure_venv()?;
    if !BUILD_PYTHONHOME.is_empty() && std::env::var_os("PYTHONHOME").is_none() {
        // SAFETY: called once, before the interpreter starts and before this process starts other threads that
        // read the environment (the harness initialises Python from its main thread before any worker starts).
        unsafe {
            std::env::set_var("PYTHONHOME", BUILD_PYTHONHOME);
            std::env::set_var("PYTHONNOUSERSITE", "1");
        }
    }
    let site = env.site_packages.to_string_lossy().into_owned();
    Python::attach(|py| -> PyResult<()> {
        let sys = py.import("sys")?;
        let path = sys.getattr("path")?;
        let before: usize = path.len()?;
        py.import("site")?.call_method1("addsitedir", (site.as_str(),))?;
        // addsitedir appends; move the venv's entries to the front so they win over any global packages.
        let added = path.get_item(pyo3::types::PySlice::new(py, before as isize, isize::MAX, 1))?;
        path.del_item(pyo3::types::PySlice::new(py, before as isize, isize::MAX, 1))?;
        path.set_item(pyo3::types::PySlice::new(py, 0, 0, 1), added)?;
        Ok(())
    })
    .map_err(|e| TrafficError::PythonEnv(format!("could not add {site} to the embedded interpreter: {e}")))?;
    Ok(env)
}
