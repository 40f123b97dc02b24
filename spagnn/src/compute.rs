//! Where the model computes: one name per burn backend, chosen at run time (`--backend`, or
//! `INTERPLAY_BACKEND`), each but `flex` present only when the build has its cargo feature.
//!
//! - `flex` (default): burn's pure-Rust CPU backend; no system dependency. Bit-identical run to run.
//! - `libtorch` (feature `tch`): libtorch's CPU kernels (oneDNN / MKL GEMMs) through burn's `tch` backend.
//!   Needs a PyTorch whose C++ API burn's torch-sys 0.22 compiles against (PyTorch 2.9): build with
//!   `LIBTORCH_USE_PYTORCH=1` and that Python first on `PATH` (see the README).
//! - `cuda` (feature `cuda`) and `wgpu` (feature `wgpu`): the first GPU, through CubeCL. Their scatter
//!   kernels accumulate with atomics, so GPU training is not bit-reproducible.
//!
//! The same weights give the same detections on every backend up to float rounding; bit-exact
//! determinism is promised on `flex` only.

use std::fmt;
use std::str::FromStr;

use burn::tensor::{Device, Tensor, TensorData};

/// Runs `f` on a thread of rayon's global pool, the one that burn-flex and this crate's kernels split their work
/// over, and returns its result (directly when already on one).
///
/// Called from outside the pool, each parallel operation injects its job, wakes a worker and puts the caller
/// to sleep until the job is done: two context switches for every convolution, normalisation or element-wise
/// pass, some of which take tens of microseconds. From a worker, the operation splits on that worker's own
/// queue and the other workers steal from it. The cpu preset's backbone and header: 21.2-22.5 -> 19.1-19.5 ms
/// (minima of four alternating runs of 40). Results do not change: no sum depends on the thread that runs it.
pub fn on_pool<R: Send>(f: impl FnOnce() -> R + Send) -> R {
    if rayon::current_thread_index().is_some() {
        return f();
    }
    rayon::scope(|_| f())
}

/// A compute backend by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Compute {
    /// burn-flex, pure Rust, CPU.
    Flex,
    /// libtorch CPU through burn-tch (feature `tch`).
    LibTorch,
    /// CUDA GPU 0 through CubeCL (feature `cuda`).
    Cuda,
    /// The default wgpu adapter through CubeCL (feature `wgpu`).
    Wgpu,
}

impl Compute {
    /// Every name, compiled in or not.
    pub const NAMES: [&'static str; 4] = ["flex", "libtorch", "cuda", "wgpu"];

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Flex => "flex",
            Self::LibTorch => "libtorch",
            Self::Cuda => "cuda",
            Self::Wgpu => "wgpu",
        }
    }

    /// `INTERPLAY_BACKEND`, else `flex`.
    pub fn from_env() -> Result<Self, String> {
        match std::env::var("INTERPLAY_BACKEND") {
            Ok(v) if !v.is_empty() => v.parse().map_err(|e| format!("INTERPLAY_BACKEND: {e}")),
            _ => Ok(Self::Flex),
        }
    }

    /// The device, or why this build has none of this kind.
    pub fn device(self) -> Result<Device, String> {
        let missing = |feature: &str| Err(format!("this build has no `{}` backend: rebuild with `--features {feature}`", self.name()));
        match self {
            Self::Flex => Ok(Device::flex()),
            // burn 0.22 marks burn-tch deprecated; it is still the fastest CPU path measured here.
            #[cfg(feature = "tch")]
            #[allow(deprecated)]
            Self::LibTorch => Ok(Device::libtorch()),
            #[cfg(not(feature = "tch"))]
            Self::LibTorch => missing("tch"),
            #[cfg(feature = "cuda")]
            Self::Cuda => Ok(Device::cuda(0)),
            #[cfg(not(feature = "cuda"))]
            Self::Cuda => missing("cuda"),
            #[cfg(feature = "wgpu")]
            Self::Wgpu => Ok(Device::wgpu(burn::tensor::DeviceKind::DefaultDevice)),
            #[cfg(not(feature = "wgpu"))]
            Self::Wgpu => missing("wgpu"),
        }
    }

    /// The device, checked by one small computation on it (1 + 2 summed on the device, read back): a GPU
    /// backend whose driver, adapter or device is missing reports why, where the first real tensor would
    /// otherwise panic deep inside CubeCL.
    pub fn usable_device(self) -> Result<Device, String> {
        let device = self.device()?;
        if self == Self::Flex {
            return Ok(device);
        }
        let probe = device.clone();
        // CubeCL fails on its own threads too (the caller then sees only a closed channel): every panic message
        // of the check is kept, and the first one, the cause, is what gets reported.
        let messages = std::sync::Arc::new(std::sync::Mutex::new(Vec::<String>::new()));
        let sink = messages.clone();
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            let text = info
                .payload()
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| info.payload().downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_else(|| "no message".into());
            if let Ok(mut m) = sink.lock() {
                m.push(text);
            }
        }));
        let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(move || {
            let t = Tensor::<1>::from_data(TensorData::new(vec![1.0f32, 2.0], [2]), &probe);
            t.sum().into_data().convert::<f32>().try_to_vec::<f32>().ok().and_then(|v| v.first().copied())
        }));
        std::panic::set_hook(previous);
        match result {
            Ok(Some(v)) if v == 3.0 => Ok(device),
            Ok(v) => Err(format!("the `{}` backend computed 1 + 2 = {v:?} in its start-up check", self.name())),
            Err(_) => {
                let first = messages.lock().ok().and_then(|m| m.first().cloned()).unwrap_or_else(|| "no message".into());
                Err(format!("the `{}` backend cannot run on this machine: {}", self.name(), first.trim()))
            }
        }
    }
}

impl FromStr for Compute {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "flex" => Ok(Self::Flex),
            "libtorch" => Ok(Self::LibTorch),
            "cuda" => Ok(Self::Cuda),
            "wgpu" => Ok(Self::Wgpu),
            other => Err(format!("unknown backend '{other}' (one of {})", Self::NAMES.join(", "))),
        }
    }
}

impl fmt::Display for Compute {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_a_missing_backend_says_which_feature() {
        for n in Compute::NAMES {
            assert_eq!(n.parse::<Compute>().unwrap().name(), n);
        }
        assert!("gpu".parse::<Compute>().unwrap_err().contains("one of flex, libtorch, cuda, wgpu"));
        assert!(Compute::Flex.device().is_ok());
        assert!(Compute::Flex.usable_device().is_ok());
        #[cfg(not(feature = "cuda"))]
        assert!(Compute::Cuda.device().unwrap_err().contains("--features cuda"));
    }
}
