//! How every command names a scenario: a library name, a scenario folder, or `--sumocfg PATH` for a user's
//! own SUMO scenario run as it is.

use std::path::PathBuf;

use anyhow::{Result, bail};
use clap::Args;
use traffic::ScenarioSpec;

/// The scenario a command runs.
#[derive(Args, Debug, Clone)]
pub struct ScenarioArg {
    /// Library name (see `harness scenarios`) or the path of a scenario folder.
    pub scenario: Option<String>,
    /// Run a user's own SUMO configuration as it is, instead of a library scenario.
    #[arg(long, value_name = "PATH", conflicts_with = "scenario")]
    pub sumocfg: Option<PathBuf>,
    /// With --sumocfg: the vehicle to mount the sensor on (default: the first vehicle that appears).
    #[arg(id = "ego_id", long = "ego-id", value_name = "ID", requires = "sumocfg")]
    pub ego: Option<String>,
    /// With --sumocfg: seconds to record [default: 60].
    #[arg(long, requires = "sumocfg")]
    pub duration: Option<f64>,
    /// With --sumocfg: seconds to simulate before recording [default: 0].
    #[arg(long, requires = "sumocfg")]
    pub warmup: Option<f64>,
}

impl ScenarioArg {
    /// Loads and validates the scenario.
    pub fn load(&self) -> Result<ScenarioSpec> {
        Ok(match (&self.scenario, &self.sumocfg) {
            (Some(s), _) => {
                // clap's `requires` does not see these beside a positional scenario (it conflicts with --sumocfg).
                if let Some(flag) = [(self.ego.is_some(), "--ego-id"), (self.duration.is_some(), "--duration"), (self.warmup.is_some(), "--warmup")].into_iter().find(|f| f.0).map(|f| f.1) {
                    bail!("{flag} is for --sumocfg (a library scenario sets its own ego, duration and warm-up)");
                }
                ScenarioSpec::resolve(s)?
            }
            (None, Some(cfg)) => ScenarioSpec::from_sumocfg(cfg, self.duration.unwrap_or(60.0), self.warmup.unwrap_or(0.0), self.ego.clone())?,
            (None, None) => bail!("name a scenario (see `harness scenarios`) or pass --sumocfg PATH"),
        })
    }
}

/// `--lead-s` (`scenario`, `generate`): moves the first record `lead_s` later, keeping the scenario's end; the
/// simulator's own driver takes the ego there.
pub fn apply_lead(spec: &mut ScenarioSpec, lead_s: f64) -> Result<()> {
    if lead_s == 0.0 {
        return Ok(());
    }
    let steps = lead_s / scene::FRAME_DT_S;
    if !(lead_s.is_finite() && lead_s > 0.0 && lead_s < spec.duration_s && (steps - steps.round()).abs() < 1e-6) {
        anyhow::bail!(
            "--lead-s {lead_s}: expected a whole number of {} s frames, from 0 to less than scenario {}'s duration ({} s)",
            scene::FRAME_DT_S,
            spec.name,
            spec.duration_s
        );
    }
    spec.warmup_s += lead_s;
    spec.duration_s -= lead_s;
    Ok(())
}

/// `harness scenarios`.
pub fn list() -> Result<()> {
    for name in traffic::scenario::library_names() {
        match ScenarioSpec::resolve(&name) {
            Ok(s) => println!("{name:<20} {:<12} {:>5.0} s  {}", format!("{:?}", s.backend).to_lowercase(), s.duration_s, s.description),
            Err(e) => println!("{name:<20} INVALID: {e}"),
        }
    }
    Ok(())
}
