//! What the harness calls: its `train`, `bench-train` and `imagine` subcommands (`cli`), a trained
//! checkpoint as the `checkpoint:` agent (`checkpoint_agent`), train-step timings (`bench`) and the
//! open-loop prediction figure (`imagine`).

pub mod bench;
pub mod checkpoint_agent;
pub mod cli;
pub mod imagine;
