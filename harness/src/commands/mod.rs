//! One module per subcommand. Env tools: track, trace, bench_env, render.
pub mod bench_env;
pub mod render;
pub mod trace;
pub mod track;
// issue 3: race, tournament, eval, stats, report.
pub mod eval;
pub mod race;
pub mod report;
pub mod stats;
pub mod tournament;
