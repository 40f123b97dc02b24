//! Workspace integration tests: the harness binary end to end on real SUMO and highway-env, each run in its
//! own process (libsumo allows one simulation per process).

mod util;

mod bad_input;
mod bad_inputs;
mod compare;
mod curve;
mod determinism;
mod ego_yield;
mod eval;
mod generate;
mod scenario;
mod scenarios;
mod seeds;
mod sumo_fcd;
mod sweep;
mod tracking;
mod train;
