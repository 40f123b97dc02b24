//! The traffic crate's error type: every variant names the file or the simulator call that failed.

use std::path::PathBuf;

/// Why a traffic backend, a scenario or the Python environment could not do what was asked.
#[derive(Debug, thiserror::Error)]
pub enum TrafficError {
    /// A scenario file is missing, unreadable or invalid.
    #[error("scenario {path}: {message}")]
    Scenario {
        /// The scenario.toml (or scenario folder) at fault.
        path: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// No library scenario of that name.
    #[error("unknown scenario '{name}' (library: {available}); pass a library name or the path of a scenario folder")]
    UnknownScenario {
        /// The name asked for.
        name: String,
        /// The library's scenario names, comma-separated.
        available: String,
    },
    /// A SUMO network file is missing or malformed.
    #[error("SUMO network {path}: {message}")]
    Net {
        /// The .net.xml file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// netconvert failed to build a scenario's network.
    #[error("netconvert failed for {path}: {message}")]
    Netconvert {
        /// The network it was building.
        path: PathBuf,
        /// netconvert's own message.
        message: String,
    },
    /// The project's Python environment could not be created or used.
    #[error("Python environment: {0}")]
    PythonEnv(String),
    /// A call into Python (libsumo, highway-env) raised.
    #[error("{backend}: {message}")]
    Python {
        /// Which backend called.
        backend: &'static str,
        /// The Python exception, with its type.
        message: String,
    },
    /// The simulation is not in the state the scenario promises (e.g. the ego never appears).
    #[error("{0}")]
    Simulation(String),
    /// A recorded trace is missing or malformed.
    #[error("trace {path}: {message}")]
    Trace {
        /// The trace file.
        path: PathBuf,
        /// What is wrong, with the line number.
        message: String,
    },
    /// Reading or writing a file failed.
    // The OS error is said in the message and not also exposed as the source, so that a chained report
    // (`{:#}`) says it once.
    #[error("{path}: {error}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        error: std::io::Error,
    },
}

impl TrafficError {
    /// An I/O error on `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io { path: path.into(), error: source }
    }
}
