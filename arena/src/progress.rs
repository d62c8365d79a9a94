//! Progress of a run's races on stderr.

use std::io::IsTerminal;

/// Progress: an indicatif bar on a terminal, plain lines (about every 10 %) otherwise.
pub struct Progress {
    bar: Option<indicatif::ProgressBar>,
    total: u64,
    done: std::sync::atomic::AtomicU64,
    what: String,
    start: std::time::Instant,
}

impl Progress {
    pub fn new(what: &str, total: u64, already: u64, enabled: bool) -> Self {
        let bar = if enabled && std::io::stderr().is_terminal() {
            let b = indicatif::ProgressBar::new(total);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} [{bar:40}] {pos}/{len} races, {per_sec}, eta {eta}",
                )
                .expect("valid template")
                .progress_chars("=> "),
            );
            b.set_message(what.to_string());
            b.set_position(already);
            Some(b)
        } else {
            if enabled && already == total {
                eprintln!("{what}: already done ({total} races)");
            } else if enabled && already > 0 {
                eprintln!("{what}: resuming, {already}/{total} races already done");
            }
            None
        };
        Self {
            bar,
            total,
            done: std::sync::atomic::AtomicU64::new(already),
            what: if enabled {
                what.to_string()
            } else {
                String::new()
            },
            start: std::time::Instant::now(),
        }
    }

    pub fn inc(&self) {
        let d = self.done.fetch_add(1, std::sync::atomic::Ordering::Relaxed) + 1;
        if let Some(b) = &self.bar {
            b.inc(1);
        } else if !self.what.is_empty() {
            let step = (self.total / 10).max(1);
            if d.is_multiple_of(step) || d == self.total {
                eprintln!(
                    "{}: {d}/{} races ({:.1} s)",
                    self.what,
                    self.total,
                    self.start.elapsed().as_secs_f64()
                );
            }
        }
    }

    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
