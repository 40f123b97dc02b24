//! `harness`: the interplay command line. `main` only parses, dispatches and maps errors to exit codes.

mod bench_lidar;
mod bench_model;
mod bench_table;
mod cmd_bench;
mod cmd_compare;
mod cmd_curve;
mod cmd_eval;
mod cmd_generate;
mod cmd_record;
mod cmd_render;
mod cmd_scenario;
mod cmd_sweep;
mod cmd_train;
mod ego_policy;
mod font;
mod geometry;
mod interaction;
mod model_io;
mod model_predictor;
mod plot;
mod predictors;
mod render;
mod render_lidar;
mod results;
mod scenario_arg;
mod track_predictor;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// interplay: a closed-loop benchmark harness for interaction-aware forecasting from sensor data.
#[derive(Parser)]
#[command(name = "harness", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// The closed loop: traffic -> LiDAR -> predictor -> metrics, written to results/<scenario>/<run_id>/.
    Scenario(cmd_scenario::ScenarioArgs),
    /// Run a scenario and write its trace (one frame a line, JSON Lines) and its map beside it.
    Record(cmd_record::RecordArgs),
    /// Render one frame of a scenario (or of a recorded trace) as a bird's-eye-view PNG.
    Render(cmd_render::RenderArgs),
    /// Interaction statistics of a recorded trace (stops at stop lines, yielding, braking, lane changes).
    Inspect(cmd_record::InspectArgs),
    /// Generate a synthetic training set (LiDAR points, labels, tracks, map rasters, poses).
    Generate(cmd_generate::GenerateArgs),
    /// One sequence of `generate` (run by it in a child process).
    #[command(hide = true)]
    GenerateSequence(cmd_generate::SequenceArgs),
    /// Scenario x seed x predictor x LiDAR runs, each in its own process, with a summary and regression check.
    Sweep(cmd_sweep::SweepArgs),
    /// Join the summaries of sweep shards.
    Merge(cmd_sweep::MergeArgs),
    /// Train the model on a training set, checkpointing as it goes (resumable).
    Train(cmd_train::TrainArgs),
    /// Score a checkpoint on a training set's held-out frames (frames.jsonl, metrics.json and plots).
    Validate(cmd_train::ValidateArgs),
    /// Average the weights of checkpoints along one run (Polyak averaging) into a new checkpoint.
    Average(cmd_train::AverageArgs),
    /// A copy of a checkpoint whose LiDAR stream also reads the sensor-ray channels (zero weights), to fine-tune.
    AddRays(cmd_train::AddRaysArgs),
    /// A checkpoint widened by the free-space input channel (zero weights; fine-tune with `train --resume`).
    AddFreeSpace(cmd_train::AddFreeSpaceArgs),
    /// A checkpoint with a box refiner added (zero last layer; `train --resume` trains the refiner alone).
    AddRefiner(cmd_train::AddRefinerArgs),
    /// How a checkpoint's first layer reads each input channel (by sweep, free space, sensor rays).
    Weights(cmd_train::WeightsArgs),
    /// Recompute metrics.json (and its plots) from any frames.jsonl.
    Eval(cmd_eval::EvalArgs),
    /// Differences between runs over the same frames (L2, collisions) with paired block-bootstrap intervals.
    Compare(cmd_compare::CompareArgs),
    /// Held-out metrics against something varied (training iterations, ...): one line per forecaster, a picture a statistic.
    Curve(cmd_curve::CurveArgs),
    /// Benchmarks, each beside its peer, printing both and the ratio.
    Bench(cmd_bench::BenchArgs),
    /// Create (if needed) the project's Python environment and print where it is.
    Setup(cmd_bench::SetupArgs),
    /// List the scenario library.
    Scenarios,
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Scenario(a) => cmd_scenario::scenario(&a),
        Command::Record(a) => cmd_record::record(&a),
        Command::Render(a) => cmd_render::render(&a),
        Command::Inspect(a) => cmd_record::inspect(&a),
        Command::Train(a) => cmd_train::train(&a),
        Command::Validate(a) => cmd_train::validate_checkpoint(&a),
        Command::Average(a) => cmd_train::average(&a),
        Command::AddRays(a) => cmd_train::add_rays(&a),
        Command::AddFreeSpace(a) => cmd_train::add_free_space(&a),
        Command::AddRefiner(a) => cmd_train::add_refiner(&a),
        Command::Weights(a) => cmd_train::weights(&a),
        Command::Sweep(a) => cmd_sweep::sweep(&a),
        Command::Merge(a) => cmd_sweep::merge(&a),
        Command::Eval(a) => cmd_eval::eval(&a),
        Command::Compare(a) => cmd_compare::compare_runs(&a),
        Command::Curve(a) => cmd_curve::curve(&a),
        Command::Generate(a) => cmd_generate::generate(&a),
        Command::GenerateSequence(a) => cmd_generate::generate_sequence(&a),
        Command::Bench(a) => cmd_bench::bench(&a),
        Command::Setup(a) => cmd_bench::setup(&a),
        Command::Scenarios => scenario_arg::list(),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
