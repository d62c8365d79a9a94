//! The round-robin schedule of a tournament (docs/protocol.md#the-round-robin).
//!
//! # Design
//! Pairings are the agent pairs (a, b), a < b in the order given, numbered in that order. Race r
//! (0-based) of a pairing is on track ⌊r/2⌋; even races put a in car 0, odd races swap the start
//! slots (b in car 0). Track seeds are [`race::track_seed`]`(seed, track)`, the same for every pairing,
//! so the design is paired; agent reset seeds are [`race::agent_seed`]`(seed, pairing, r, car)`.
//! The start order is `identity` by default so that "car 0" really is the first grid slot;
//! the direction is `random` (the original's default), drawn by the env from the track seed, so
//! both races of a track share it.
//!
//! The races run in a run directory (`run_dir`); `report` summarises them.

use crate::run_dir::{Job, RunConfig, RunKind, RunOutcome};
use anyhow::{Result, ensure};
use baselines::Registry;
use std::path::Path;

/// The races of a tournament config, in race order.
pub fn jobs(cfg: &RunConfig) -> Vec<Job> {
    let n = cfg.races;
    cfg.pairings()
        .into_iter()
        .enumerate()
        .flat_map(|(p, (a, b))| {
            (0..n).map(move |r| {
                let swapped = r % 2 == 1;
                Job {
                    race: p * n + r,
                    pairing: p,
                    race_in_pairing: r,
                    track: r / 2,
                    swapped,
                    cars: if swapped { vec![b, a] } else { vec![a, b] },
                    setup: cfg.race_setup(r / 2, p, r, 2),
                }
            })
        })
        .collect()
}

/// Runs (or resumes) a tournament into `dir` (its summaries: `report::rebuild_run`).
pub fn run(cfg: &RunConfig, dir: &Path, registry: &Registry, progress: bool) -> Result<RunOutcome> {
    ensure!(
        cfg.kind == RunKind::Tournament,
        "tournament::run needs a tournament config"
    );
    let outcome = crate::run_dir::execute(cfg, jobs, dir, registry, progress)?;
    // The first race of every pairing can be watched (docs/protocol.md#replays).
    crate::replay::first_of_pairings(dir, cfg, &jobs(cfg), registry)?;
    Ok(outcome)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run_dir::{MANIFEST, RACES_CSV};
    use baselines::parse_labeled_list as entries_from_list;
    use std::path::PathBuf;

    fn cfg() -> RunConfig {
        let agents = entries_from_list("random,pure-pursuit,racer").unwrap();
        let mut c = RunConfig::tournament(agents, 4, 11);
        c.max_steps = 120;
        c
    }

    #[test]
    fn design_is_paired_and_swapped() {
        let c = cfg();
        let j = jobs(&c);
        assert_eq!(j.len(), 12);
        assert_eq!(c.pairings(), vec![(0, 1), (0, 2), (1, 2)]);
        // Same track seeds in every pairing; slots swapped on odd races.
        for p in 0..3 {
            for r in 0..4 {
                let job = &j[p * 4 + r];
                assert_eq!(job.race, p * 4 + r);
                assert_eq!(job.setup.track_seed, j[r].setup.track_seed);
                assert_eq!(job.swapped, r % 2 == 1);
            }
        }
        assert_eq!(j[1].cars, vec![1, 0]);
        assert_eq!(j[0].setup.track_seed, j[1].setup.track_seed);
        assert_ne!(j[0].setup.track_seed, j[2].setup.track_seed);
    }

    #[test]
    fn a_field_races_only_the_challengers_against_it_on_the_same_tracks() {
        let round_robin = cfg();
        let mut c = round_robin.clone();
        c.agents = entries_from_list("random,pure-pursuit,racer,a@random:seed=3").unwrap();
        c.field = Some(2);
        assert_eq!(c.pairings(), vec![(0, 2), (0, 3), (1, 2), (1, 3)]);
        let j = jobs(&c);
        assert_eq!(j.len(), 4 * 4);
        for job in &j {
            assert_eq!(
                job.setup.track_seed,
                jobs(&round_robin)[job.race_in_pairing].setup.track_seed
            );
        }
        let r = Registry::builtin();
        c.validate(&r).unwrap();
        // A round robin's run.json has no `field`, so the committed ones read back unchanged.
        assert!(
            !serde_json::to_string(&round_robin)
                .unwrap()
                .contains("field")
        );
        for bad in [0, 4] {
            c.field = Some(bad);
            let e = c.validate(&r).unwrap_err().to_string();
            assert!(e.contains("field") && e.contains("of 4 agents"), "{e}");
        }
    }

    #[test]
    fn bad_configs_are_rejected_with_what_is_valid() {
        let r = Registry::builtin();
        let mut c = cfg();
        c.races = 3;
        assert!(c.validate(&r).unwrap_err().to_string().contains("even"));
        c.races = 0;
        assert!(c.validate(&r).is_err());
        let c = RunConfig::tournament(entries_from_list("random").unwrap(), 2, 0);
        assert!(
            c.validate(&r)
                .unwrap_err()
                .to_string()
                .contains("at least two")
        );
        let c = RunConfig::tournament(entries_from_list("random,random").unwrap(), 2, 0);
        assert!(c.validate(&r).unwrap_err().to_string().contains("twice"));
        let c = RunConfig::tournament(entries_from_list("random,bogus").unwrap(), 2, 0);
        assert!(
            c.validate(&r)
                .unwrap_err()
                .to_string()
                .contains("valid agents")
        );
    }

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("mcr-h-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn identical_across_thread_counts_and_resumable() {
        let r = Registry::builtin();
        let c = cfg();
        let run_with = |threads: usize, dir: &Path| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| run(&c, dir, &r, false).unwrap())
        };
        let (d1, d2, d3) = (tmp("t1"), tmp("t2"), tmp("t3"));
        run_with(1, &d1);
        run_with(2, &d2);
        let a = std::fs::read(d1.join(RACES_CSV)).unwrap();
        assert_eq!(a, std::fs::read(d2.join(RACES_CSV)).unwrap());
        let text = String::from_utf8(a.clone()).unwrap();
        assert_eq!(text.lines().count(), 1 + 12 * 2);

        // Interrupted run: the last 3 races missing and a torn line at the end.
        std::fs::create_dir_all(&d3).unwrap();
        std::fs::copy(d1.join(MANIFEST), d3.join(MANIFEST)).unwrap();
        let keep: Vec<&str> = text.lines().take(1 + 9 * 2 + 1).collect();
        std::fs::write(
            d3.join(RACES_CSV),
            format!("{}\n9,2,1,0,12", keep.join("\n")),
        )
        .unwrap();
        let out = run_with(2, &d3);
        assert_eq!(out.races_run, 3);
        assert_eq!(std::fs::read(d3.join(RACES_CSV)).unwrap(), a);
        // A complete run resumes to nothing.
        assert_eq!(run_with(2, &d3).races_run, 0);

        // A different config in the same directory is refused and nothing changes.
        let mut other = c.clone();
        other.seed = 12;
        let err = run(&other, &d3, &r, false).unwrap_err().to_string();
        assert!(err.contains("different run"), "{err}");
        assert!(
            err.contains(&format!("config.seed: {} → 12", c.seed)),
            "{err}"
        );
        assert_eq!(std::fs::read(d3.join(RACES_CSV)).unwrap(), a);
        for d in [d1, d2, d3] {
            std::fs::remove_dir_all(d).unwrap();
        }
    }

    #[test]
    fn foreign_directory_is_refused() {
        let d = tmp("foreign");
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join("notes.txt"), "mine").unwrap();
        let err = run(&cfg(), &d, &Registry::builtin(), false)
            .unwrap_err()
            .to_string();
        assert!(err.contains("not a run"), "{err}");
        assert_eq!(
            std::fs::read_to_string(d.join("notes.txt")).unwrap(),
            "mine"
        );
        std::fs::remove_dir_all(d).unwrap();
    }
}
