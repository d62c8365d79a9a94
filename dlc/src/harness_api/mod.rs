//! What the harness calls: its `train`, `bench-train` and `imagine` subcommands (`cli`), a trained
//! checkpoint as the `checkpoint:` agent (`checkpoint_agent`), train-step timings (`bench`) and
//! their phases (`profile`), the open-loop prediction figure (`imagine`) and one train step as files (`step_case`).

pub mod bench;
pub mod checkpoint_agent;
pub mod cli;
pub mod imagine;
pub mod profile;
pub mod step_case;
