//! A bounded pool of threads over a list of independent jobs (runs of a map or a search), with the
//! results in the jobs' order whatever the scheduling: the tables stay deterministic.

use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Threads of the maps going on in this process.
static THREADS: AtomicUsize = AtomicUsize::new(0);

/// `work(item)` for every item on at most `jobs` threads; results in item order.
pub fn map<T: Sync, R: Send>(jobs: usize, items: &[T], work: impl Fn(&T) -> R + Sync) -> Vec<R> {
    let results: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    let next = AtomicUsize::new(0);
    let threads = jobs.clamp(1, items.len().max(1));
    // Counted before the first job starts, so that every job sees all its siblings.
    THREADS.fetch_add(threads, Ordering::SeqCst);
    let _done = Finished(threads);
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let result = work(item);
                results.lock().expect("no thread panics holding the lock")[i] = Some(result);
            });
        }
    });
    results.into_inner().expect("threads joined").into_iter().map(|r| r.expect("every job ran")).collect()
}

/// Takes a map's threads off the count when it ends, also by a panic.
struct Finished(usize);

impl Drop for Finished {
    fn drop(&mut self) {
        THREADS.fetch_sub(self.0, Ordering::SeqCst);
    }
}

/// The runs this process keeps busy now: the threads of its maps, or 1 outside any (the caller).
pub fn running() -> usize {
    THREADS.load(Ordering::SeqCst).max(1)
}

/// The number of jobs by default: the machine's cores.
pub fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

#[cfg(test)]
mod tests {
    #[test]
    fn results_keep_the_order_of_the_items() {
        let items: Vec<u64> = (0..50).collect();
        let out = super::map(3, &items, |&i| {
            std::thread::sleep(std::time::Duration::from_micros((50 - i) * 20));
            i * i
        });
        assert_eq!(out, items.iter().map(|i| i * i).collect::<Vec<_>>());
        assert!(super::map(4, &[] as &[u8], |_| 0).is_empty());
    }

    /// Inside a map every job sees the map's threads (other tests' maps may add theirs).
    #[test]
    fn a_map_counts_its_threads_while_it_runs() {
        let seen = super::map(3, &[0u8; 6], |_| super::running());
        assert!(seen.iter().all(|&n| n >= 3), "{seen:?}");
    }
}
