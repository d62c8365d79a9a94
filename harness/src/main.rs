//! `harness`: the mcr-bench command line. A thin layer: parsing here, work in `harness::commands`.

use clap::{Parser, Subcommand};
use harness::commands;

#[derive(Parser)]
#[command(
    name = "harness",
    version,
    about = "mcr-bench: MultiCarRacing-v0 in Rust, DLC, and the paper's experiments"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Generate a track for a seed (gym-0.17 seeding) and print it as JSON / draw it.
    Track(commands::track::Args),
    /// Run a race from an actions CSV and print one state row per car per step.
    Trace(commands::trace::Args),
    /// Measure env steps per second and reset time on one thread.
    BenchEnv(commands::bench_env::Args),
    /// Redraw one car's 96x96 observation of a recorded scene (e.g. a golden frame's state).
    Render(commands::render::Args),
    /// One race between agents; JSON result, optional GIF and replay file.
    Race(commands::race::Args),
    /// The replay file of one race of a run directory, rerun from its seeds and checked.
    Replay(commands::replay::Args),
    /// Round-robin tournament into a run directory (races.csv, summary.csv, ratings, figures).
    Tournament(commands::tournament::Args),
    /// Single-agent evaluation into a run directory (scores.csv, eval_summary.csv).
    Eval(commands::eval::Args),
    /// IQM / mean / median with stratified-bootstrap CIs and probability of improvement of a CSV.
    Stats(commands::stats::Args),
    /// Rebuild every summary and figure of a run directory from its raw CSVs.
    Report(commands::report::Args),
    /// Race agents against the committed DLC baselines: leaderboard.csv and leaderboard.png.
    Compare(commands::compare::Args),
    /// Train one method (individual, joint, dlc) with a preset; resumable.
    Train(commands::train::Args),
    /// A checkpoint's parameters as a safetensors file.
    Export(commands::export::Args),
    /// The open-loop prediction figure of a trained checkpoint.
    Imagine(commands::imagine::Args),
    /// Seconds per train step and per acting step of a method and preset.
    BenchTrain(commands::bench_train::Args),
    /// This machine's f32 GEMM peak on 1 and 2 threads (the yardstick of bench-train's FLOPs).
    BenchGemm(commands::bench_gemm::Args),
    /// One train step's inputs, gradients and results as files, to check another implementation.
    StepCase(commands::step_case::Args),
    /// The paper's experiment end to end: training, tournaments, single-agent runs, report.
    Reproduce(commands::reproduce::Args),
}

/// Reuses freed tensor blocks of 32 MiB and more instead of unmapping them (dlc::alloc), so the
/// kernel does not zero fresh pages on every train step (docs/experiments.md#allocator).
#[global_allocator]
static ALLOC: dlc::alloc::CachingAllocator = dlc::alloc::CachingAllocator;

fn main() {
    // A closed stdout (`harness reproduce --plan | head`) ends the process quietly, as it ends
    // other command-line tools, instead of a panic in println!.
    #[cfg(unix)]
    // SAFETY: restoring the default action of a signal before any thread starts.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    // Training and evaluation allocate the same tensor sizes over and over (dlc::alloc).
    dlc::alloc::keep_freed_memory();
    let cli = Cli::try_parse().unwrap_or_else(|e| exit_on_bad_arguments(e));
    let result = match cli.command {
        Command::Track(a) => commands::track::run(a),
        Command::Trace(a) => commands::trace::run(a),
        Command::BenchEnv(a) => commands::bench_env::run(a),
        Command::Render(a) => commands::render::run(a),
        Command::Race(a) => commands::race::run(a),
        Command::Replay(a) => commands::replay::run(a),
        Command::Tournament(a) => commands::tournament::run(a),
        Command::Eval(a) => commands::eval::run(a),
        Command::Stats(a) => commands::stats::run(a),
        Command::Report(a) => commands::report::run(a),
        Command::Compare(a) => commands::compare::run(a),
        Command::Export(a) => commands::export::run(a),
        Command::Train(a) => commands::train::run(a),
        Command::Imagine(a) => commands::imagine::run(a),
        Command::BenchTrain(a) => commands::bench_train::run(a),
        Command::BenchGemm(a) => commands::bench_gemm::run(a),
        Command::StepCase(a) => commands::step_case::run(a),
        Command::Reproduce(a) => commands::reproduce::run(a),
    };
    if let Err(e) = result {
        eprintln!("error: {e:#}");
        std::process::exit(2);
    }
}

/// clap's error, except for a negative number, which clap takes for an unknown flag: every count,
/// seed and size of the harness is a non-negative integer, so that is what the message says.
fn exit_on_bad_arguments(e: clap::Error) -> ! {
    use clap::error::{ContextKind, ContextValue, ErrorKind};
    if e.kind() == ErrorKind::UnknownArgument
        && let Some(ContextValue::String(arg)) = e.get(ContextKind::InvalidArg)
        && arg.len() > 1
        && arg[1..].parse::<f64>().is_ok()
    {
        eprintln!(
            "error: `{arg}` is not a valid value: seeds, counts and sizes must be non-negative \
             integers (see `harness --help`)"
        );
        std::process::exit(2);
    }
    e.exit()
}
