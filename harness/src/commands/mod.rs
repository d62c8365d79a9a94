//! One module per subcommand. Env tools: track, trace, bench_env, render.
pub mod bench_env;
pub mod render;
pub mod trace;
pub mod track;
// Races and their evaluation: race, tournament, eval, stats, report.
pub mod eval;
pub mod race;
pub mod report;
pub mod stats;
pub mod tournament;
// The dlc crate's methods: train, imagine, bench-train; and the whole experiment.
pub mod bench_train;
pub mod imagine;
pub mod reproduce;
pub mod train;
