//! Ctrl-C, SIGTERM and SIGHUP caught for the runs of a command: a run in this process stops at
//! the end of a period with its records flushed and its summary written, instead of dying with
//! them half-flushed (the records are flushed in batches, `plant::record::FLUSH_BYTES`), and no
//! further run starts.

use plant::closed_loop::StopRequest;

/// The signals watched, by the names a report gives them.
const NAMES: [&str; 3] = ["Ctrl-C (SIGINT)", "SIGTERM", "SIGHUP"];

/// Calls `caught` with the name of the first of Ctrl-C, SIGTERM or SIGHUP, on a thread of its
/// own; from the call on, none of them ends the process by itself.
pub fn watch(caught: impl FnOnce(&'static str) + Send + 'static) {
    let (ready, started) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let Ok(runtime) = tokio::runtime::Builder::new_current_thread().enable_all().build() else { return };
        runtime.block_on(async {
            use tokio::signal::unix::{signal, SignalKind};
            let (Ok(mut interrupt), Ok(mut terminate), Ok(mut hangup)) =
                (signal(SignalKind::interrupt()), signal(SignalKind::terminate()), signal(SignalKind::hangup()))
            else {
                return;
            };
            let _ = ready.send(());
            let name = tokio::select! {
                _ = interrupt.recv() => NAMES[0],
                _ = terminate.recv() => NAMES[1],
                _ = hangup.recv() => NAMES[2],
            };
            caught(name);
        });
    });
    // The handlers are in place before the run starts (or the thread could not install them).
    let _ = started.recv();
}

/// The stop request of the runs in this process ([`crate::run::run`] passes it to each), set by
/// the first signal once [`watch_stop`] ran: a command that runs scenarios calls that first.
pub static STOP: StopRequest = StopRequest::new();

/// Watches the signals into [`STOP`]; at most once per process (a second `watch` would never
/// see the signal the first took).
pub fn watch_stop() {
    watch(|name| {
        let _ = STOP.set(name);
    });
}

/// The error of a run that a signal stopped or kept from starting: not an outcome of its
/// scenario (a study reruns such a point on a restart).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct Interrupted(pub String);

/// `Err` once [`STOP`] is set: what comes `next` (a run, a file of results) is not to be.
pub fn check(next: &str) -> Result<(), Interrupted> {
    match STOP.get() {
        Some(name) => Err(Interrupted(format!("interrupted by {name} before {next}"))),
        None => Ok(()),
    }
}
