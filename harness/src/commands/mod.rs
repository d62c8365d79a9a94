//! One module per subcommand. Env tools: track, trace, bench_env, render.
pub mod bench_env;
pub mod render;
pub mod trace;
pub mod track;
