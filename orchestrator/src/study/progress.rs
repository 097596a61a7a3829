//! A study's progress on standard error: a bar with points done, failures and the time left on a
//! terminal, a plain line every ten seconds otherwise (logs of batch jobs), nothing when quiet.

use std::sync::Mutex;
use std::time::{Duration, Instant};

/// How progress is shown.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reporting {
    /// A bar (standard error is a terminal).
    Bar,
    /// A line every ten seconds and one per failure.
    Lines,
    /// Nothing.
    Quiet,
}

impl Reporting {
    /// A bar on a terminal, lines otherwise, nothing if `quiet`.
    pub fn detect(quiet: bool) -> Self {
        use std::io::IsTerminal;
        match (quiet, std::io::stderr().is_terminal()) {
            (true, _) => Reporting::Quiet,
            (false, true) => Reporting::Bar,
            (false, false) => Reporting::Lines,
        }
    }
}

struct Counts {
    done: usize,
    failed: usize,
    last_line: Instant,
}

/// Progress over the points to run now.
pub struct Progress {
    reporting: Reporting,
    name: String,
    total: usize,
    started: Instant,
    counts: Mutex<Counts>,
    bar: Option<indicatif::ProgressBar>,
}

impl Progress {
    /// Starts; says what a restart keeps and reruns.
    pub fn new(reporting: Reporting, name: &str, total: usize, kept: usize, cut_off: usize) -> Self {
        if reporting != Reporting::Quiet && (kept > 0 || cut_off > 0) {
            eprintln!(
                "study {name}: resuming, {kept} finished points kept, {cut_off} cut off and rerun, {total} to run"
            );
        }
        let bar = (reporting == Reporting::Bar).then(|| {
            let bar = indicatif::ProgressBar::new(total as u64);
            let style =
                indicatif::ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} points, {msg} ETA {eta}")
                    .expect("the template is valid")
                    .progress_chars("=> ");
            bar.set_style(style);
            bar.set_prefix(format!("study {name}"));
            bar.set_message("0 failed");
            bar
        });
        let counts = Counts { done: 0, failed: 0, last_line: Instant::now() };
        Self { reporting, name: name.into(), total, started: Instant::now(), counts: Mutex::new(counts), bar }
    }

    /// One more point finished; `what` names it when it failed.
    pub fn tick(&self, failed: bool, what: impl FnOnce() -> String) {
        let mut c = self.counts.lock().expect("no panic holding the lock");
        c.done += 1;
        c.failed += usize::from(failed);
        match self.reporting {
            Reporting::Quiet => {}
            Reporting::Bar => {
                let bar = self.bar.as_ref().expect("a bar");
                if failed {
                    bar.println(format!("failed: {}", what()));
                }
                bar.set_message(format!("{} failed", c.failed));
                bar.inc(1);
            }
            Reporting::Lines => {
                if failed {
                    eprintln!("study {}: failed: {}", self.name, what());
                }
                if c.last_line.elapsed() >= Duration::from_secs(10) || c.done == self.total {
                    c.last_line = Instant::now();
                    let elapsed = self.started.elapsed().as_secs_f64();
                    let left = elapsed / c.done as f64 * (self.total - c.done) as f64;
                    eprintln!(
                        "study {}: {}/{} points, {} failed, {elapsed:.0} s elapsed, about {left:.0} s left",
                        self.name, c.done, self.total, c.failed
                    );
                }
            }
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}
