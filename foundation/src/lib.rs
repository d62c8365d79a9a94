//! The ground floor of mcr-bench, below the env's agents, the trainer and the arena: the one seed
//! plan every crate draws its seeds from ([`seeds`], docs/protocol.md#seeds) and the files of a run
//! directory ([`files`]: atomic writes, the lock, what makes a directory someone else's, manifest
//! diffs). It knows nothing of cars, networks or races.

pub mod files;
pub mod seeds;
