//! The two-process co-simulation (docs/protocol.md): the orchestrator writes the run's resolved
//! scenario and the controller's parameter file, starts `rubsim-plant` and a controller binary
//! on a per-run service prefix, pinned to different cores when there are two, each in its own
//! process group with its standard error drained into `plant.log` and `controller.log`, and
//! supervises them: it names the process that failed first, how, and the period reached; stops
//! both on Ctrl-C, SIGTERM or SIGHUP; kills what a process left behind; writes the summary when
//! the plant could not; and removes what a dead process left in shared memory.

use std::collections::VecDeque;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use crate::setup;
use anyhow::Context;
use controller::ControllerConfig;
use controller::ControllerFile;
use plant::metrics::RunMetrics;
use plant::record::Summary;
use plant::scenario::Scenario;
use tokio::io::{AsyncBufReadExt, AsyncReadExt, BufReader};
use tokio::process::{Child, Command};

/// How the processes wait for each other and how long before a peer counts as hung.
#[derive(Debug, Clone)]
pub struct CosimOptions {
    /// Controller binary (default: `rubsim-controller` next to this executable).
    pub controller: Option<PathBuf>,
    /// Wait mode of both processes.
    pub wait: protocol::ipc::WaitMode,
    /// Time without an answer after which a peer counts as hung.
    pub peer_timeout: Duration,
    /// Pin the plant and the controller to cores 0 and 1 when there are two.
    pub pin: bool,
    /// Further arguments of the plant process (a real-time run's, docs/realtime.md).
    pub plant_args: Vec<String>,
}

impl CosimOptions {
    /// A lock-step run with `controller` (default: `rubsim-controller`), pinned when there are
    /// two cores.
    pub fn lock_step(controller: Option<PathBuf>, wait: protocol::ipc::WaitMode, peer_timeout: Duration) -> Self {
        Self { controller, wait, peer_timeout, pin: true, plant_args: Vec::new() }
    }
}

/// A binary installed next to this one.
pub fn sibling(name: &str) -> anyhow::Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot locate this executable")?;
    let path = exe.with_file_name(name);
    anyhow::ensure!(path.is_file(), "{} not found next to {}", name, exe.display());
    Ok(path)
}

/// A service prefix no other run on this machine uses.
pub fn run_prefix() -> String {
    let nanos = std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map_or(0, |d| d.as_nanos());
    format!("rubsim-{}-{nanos}", std::process::id())
}

/// Where each process runs: different cores when there are two.
fn cores() -> (Option<usize>, Option<usize>) {
    match available_cpus() {
        n if n >= 2 => (Some(0), Some(1)),
        _ => (None, None),
    }
}

/// CPUs this process may run on (its affinity mask, a container's quota).
fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// What to tell the user when the two processes must share one CPU and busy-poll on it: each
/// spins while the other cannot run (the active reference run takes about nine times as long).
fn shared_cpu_warning(cpus: usize, wait: protocol::ipc::WaitMode) -> Option<String> {
    (cpus < 2 && wait != protocol::ipc::WaitMode::Block).then(|| {
        format!(
            "only {cpus} CPU is available to this run, so the plant and the controller share it, and the `{}` wait \
             busy-polls on it; `--wait block` is the faster choice here",
            wait.name()
        )
    })
}

/// Lines of a process's standard error kept for the diagnosis; all of them go to its log file.
const TAIL_LINES: usize = 12;

/// The most of one line of a process's stderr held at once [bytes]; a longer line is passed on
/// in pieces of this size.
const LINE_PIECE: usize = 64 * 1024;

/// The most of a line the diagnosis quotes [bytes].
const TAIL_LINE_BYTES: usize = 400;

/// How long the second process may take to end after the first one did: it notices a dead peer
/// within one 100 ms wait slice, then writes its files [s].
const SECOND_GRACE: Duration = Duration::from_secs(2);

/// A child process in its own process group, its standard error drained into a log file as it
/// comes (a full pipe would block it), the last lines kept for the diagnosis.
struct Process {
    name: &'static str,
    child: Child,
    pid: Option<u32>,
    tail: Arc<Mutex<VecDeque<String>>>,
    drain: tokio::task::JoinHandle<()>,
}

/// How a process ended.
struct Ended {
    /// "finished", "exited with code N", "was killed by signal N", or what the supervisor did.
    status: String,
    /// Exit code 0.
    ok: bool,
    /// Exit code 0 and nothing killed it.
    code: Option<i32>,
    /// The last lines it wrote to standard error.
    tail: String,
}

impl Process {
    fn spawn(name: &'static str, program: &Path, args: &[String], log: &Path) -> anyhow::Result<Self> {
        let parent = std::process::id();
        let mut command = Command::new(program);
        command.args(args).stdin(Stdio::null()).stdout(Stdio::null()).stderr(Stdio::piped()).process_group(0);
        // The process ends with us: SIGTERM (which it handles as Ctrl-C) when this thread of
        // ours dies, even by SIGKILL, and it does not start if we died before it could ask.
        // SAFETY: prctl(2) and getppid(2) are async-signal-safe and touch no memory of ours.
        unsafe {
            command.pre_exec(move || {
                if libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM) != 0 {
                    return Err(std::io::Error::last_os_error());
                }
                if libc::getppid() as u32 != parent {
                    return Err(std::io::Error::other("the orchestrator ended before the process started"));
                }
                Ok(())
            });
        }
        let mut child =
            command.kill_on_drop(true).spawn().with_context(|| format!("cannot start {}", program.display()))?;
        let pid = child.id();
        let tail = Arc::new(Mutex::new(VecDeque::new()));
        let stderr = child.stderr.take().context("stderr is piped")?;
        let mut file = plant::files::create_file(log)?;
        let keep = Arc::clone(&tail);
        let drain = tokio::spawn(async move {
            // Bytes, not text: a byte that is not UTF-8 must not stop the drain (the process
            // would die of SIGPIPE at its next write), and a line is held at most LINE_PIECE
            // bytes at a time (a process that never writes a newline must not fill our memory).
            let mut input = BufReader::new(stderr);
            let mut piece = Vec::with_capacity(LINE_PIECE);
            loop {
                piece.clear();
                match (&mut input).take(LINE_PIECE as u64).read_until(b'\n', &mut piece).await {
                    Ok(0) | Err(_) => break,
                    Ok(_) => {}
                }
                let _ = file.write_all(&piece);
                let text = piece.strip_suffix(b"\n").unwrap_or(&piece);
                let mut line = String::from_utf8_lossy(&text[..text.len().min(TAIL_LINE_BYTES)]).into_owned();
                if text.len() > TAIL_LINE_BYTES {
                    line.push_str(" …");
                }
                let mut t = keep.lock().expect("no panic holding the lock");
                if t.len() == TAIL_LINES {
                    t.pop_front();
                }
                t.push_back(line);
            }
        });
        Ok(Self { name, child, pid, tail, drain })
    }

    /// Sends `signal` to the process's whole group (the process and any child it started).
    fn signal_group(&self, signal: libc::c_int) {
        if let Some(pid) = self.pid {
            // SAFETY: killpg(2) on the group our own child leads has no memory effects.
            unsafe {
                libc::killpg(pid as libc::pid_t, signal);
            }
        }
    }

    /// Whether the process is stopped (SIGSTOP): it cannot end by itself.
    fn is_stopped(&self) -> bool {
        let Some(pid) = self.pid else { return false };
        std::fs::read_to_string(format!("/proc/{pid}/stat"))
            .ok()
            .and_then(|stat| stat.rsplit(')').next().map(|rest| rest.trim_start().starts_with('T')))
            .unwrap_or(false)
    }

    /// Waits up to `limit` for the process (not at all if it is stopped), then kills its group;
    /// never waits for its pipe to close: a child it left behind may hold it open.
    async fn end(mut self, limit: Duration) -> Ended {
        let stopped = self.is_stopped();
        let waited =
            if stopped { None } else { tokio::time::timeout(limit, self.child.wait()).await.ok().and_then(Result::ok) };
        self.signal_group(libc::SIGKILL);
        let (status, code, ok) = match waited {
            Some(s) => (describe(&s), s.code(), s.success()),
            None => {
                let _ = self.child.wait().await;
                let why = match stopped {
                    true => "was stopped (SIGSTOP) and was killed at once".to_string(),
                    false => format!("did not end within {:.1} s and was killed", limit.as_secs_f64()),
                };
                (why, None, false)
            }
        };
        let _ = tokio::time::timeout(Duration::from_millis(500), &mut self.drain).await;
        self.drain.abort();
        let tail = self.tail.lock().expect("no panic holding the lock").iter().cloned().collect::<Vec<_>>().join(" | ");
        Ended { status, ok, code, tail }
    }
}

fn describe(status: &std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    match (status.code(), status.signal()) {
        (Some(0), _) => "finished".into(),
        (Some(c), _) => format!("exited with code {c}"),
        (None, Some(s)) => format!("was killed by signal {s}"),
        _ => "ended".into(),
    }
}

/// Runs an active scenario as two processes into `out`.
pub fn run_two_process(
    s: &Scenario,
    config: ControllerConfig,
    scenario_file: &Path,
    out: &Path,
    options: &CosimOptions,
) -> anyhow::Result<RunMetrics> {
    // The command's watch took the signal before this run's supervisor could see it.
    crate::signals::check("the co-simulation started")?;
    std::fs::create_dir_all(out).with_context(|| format!("cannot create {}", out.display()))?;
    let scenario_path = out.join("scenario.toml");
    plant::files::write_file(&scenario_path, setup::resolved(s)?.to_toml().as_bytes())?;
    let params = out.join("controller.toml");
    plant::files::write_file(
        &params,
        ControllerFile { periods: s.periods(), config, custom: setup::controller_custom(s) }.to_toml().as_bytes(),
    )?;
    let prefix = run_prefix();
    let plant_bin = sibling("rubsim-plant")?;
    let controller_bin = match &options.controller {
        Some(p) => p.clone(),
        None => sibling("rubsim-controller")?,
    };
    let (plant_cpu, controller_cpu) = if options.pin { cores() } else { (None, None) };
    if let Some(warning) = shared_cpu_warning(available_cpus(), options.wait) {
        eprintln!("warning: {warning}");
    }
    let common = |cpu: Option<usize>| {
        let mut a = vec!["--service".to_string(), prefix.clone(), "--wait".into(), options.wait.name().into()];
        a.extend(["--peer-timeout".into(), options.peer_timeout.as_secs_f64().to_string()]);
        if let Some(c) = cpu {
            a.extend(["--cpu".into(), c.to_string()]);
        }
        a
    };
    let mut plant_args =
        vec!["--scenario".to_string(), scenario_path.display().to_string(), "--out".into(), out.display().to_string()];
    plant_args.extend(["--label".into(), scenario_file.display().to_string()]);
    // A plant and its controller for each co-simulation the caller's maps run at once.
    plant_args.extend(["--cores-taken".into(), (2 * crate::parallel::running()).to_string()]);
    plant_args.extend(common(plant_cpu));
    plant_args.extend(options.plant_args.iter().cloned());
    let mut controller_args = vec!["--params".to_string(), params.display().to_string()];
    controller_args.extend(common(controller_cpu));
    let runtime = tokio::runtime::Builder::new_current_thread().enable_all().build()?;
    let started = std::time::Instant::now();
    let outcome = runtime.block_on(async {
        let plant = Process::spawn("plant", &plant_bin, &plant_args, &out.join("plant.log"))?;
        let controller = Process::spawn("controller", &controller_bin, &controller_args, &out.join("controller.log"))?;
        supervise(plant, controller, out).await
    });
    // Whatever happened, leave no shared-memory residue of a process that died.
    let _ = protocol::ipc::cleanup_dead_nodes();
    let transport = format!("two-process {prefix}");
    if let Err(e) = &outcome {
        ensure_summary(s, scenario_file, out, &transport, &format!("{e:#}"), started.elapsed().as_secs_f64())?;
    }
    outcome?;
    Ok(Summary::read(out).context("the plant wrote no summary")?.metrics)
}

/// Writes `summary.json` from the rows of `timeseries.csv` when the plant did not write one
/// (it was killed): every exit path leaves a summary.
fn ensure_summary(
    s: &Scenario,
    scenario_file: &Path,
    out: &Path,
    transport: &str,
    error: &str,
    wall_s: f64,
) -> anyhow::Result<()> {
    if out.join("summary.json").is_file() {
        return Ok(());
    }
    // The rows up to the first one that cannot be read, one at a time (memory constant in t_end).
    let rows = plant::record::timeseries_rows(&out.join("timeseries.csv")).into_iter().flatten().map_while(Result::ok);
    let summary = Summary::of_recorded(s, scenario_file, transport, rows, error.to_string(), wall_s);
    plant::files::write_json(&out.join("summary.json"), &summary)?;
    Ok(())
}

/// One line on who set the pace of a lock-step run: of the periods whose u_k the plant looked
/// for (the last of a failed run included), those in which it found none yet and waited for the
/// controller, and what the exchange cost the plant in the others (docs/protocol.md).
pub fn report_pace(summary: &Summary) {
    let Some(t) = summary.performance.transport else { return };
    let periods = t.collected_periods;
    println!(
        "pace: the plant waited for the controller in {} of {periods} periods, {:.3} s of the run's {:.3} s; \
         publishing y_k took it {:.2} µs a period, taking u_k {:.2} µs; it woke the controller in {} periods",
        t.waited_periods,
        t.wait_s,
        summary.performance.wall_s,
        t.publish_s * 1e6,
        t.take_s * 1e6,
        t.woken_periods
    );
}

/// Periods recorded so far: the complete rows of `timeseries.csv`, counted through a buffer of
/// fixed size (memory constant in t_end).
fn recorded_periods(out: &Path) -> usize {
    let Ok(file) = std::fs::File::open(out.join("timeseries.csv")) else { return 0 };
    let mut input = std::io::BufReader::with_capacity(1 << 16, file);
    let mut lines = 0;
    while let Ok(chunk) = std::io::BufRead::fill_buf(&mut input) {
        if chunk.is_empty() {
            break;
        }
        lines += chunk.iter().filter(|&&c| c == b'\n').count();
        let n = chunk.len();
        std::io::BufRead::consume(&mut input, n);
    }
    lines.saturating_sub(1)
}

/// What ended first.
enum First {
    Plant,
    Controller,
    Signal(&'static str),
}

/// Waits for both processes and names what failed: the first process to end, how, and the
/// period the run had reached. Ctrl-C, SIGTERM and SIGHUP stop both.
async fn supervise(mut plant: Process, mut controller: Process, out: &Path) -> anyhow::Result<()> {
    use tokio::signal::unix::{signal, SignalKind};
    let mut terminate = signal(SignalKind::terminate())?;
    let mut hangup = signal(SignalKind::hangup())?;
    let first = tokio::select! {
        _ = plant.child.wait() => First::Plant,
        _ = controller.child.wait() => First::Controller,
        _ = tokio::signal::ctrl_c() => First::Signal("Ctrl-C (SIGINT)"),
        _ = terminate.recv() => First::Signal("SIGTERM"),
        _ = hangup.recv() => First::Signal("SIGHUP"),
    };
    if let First::Signal(name) = first {
        plant.signal_group(libc::SIGTERM);
        controller.signal_group(libc::SIGTERM);
        let _ = plant.end(SECOND_GRACE).await;
        let _ = controller.end(SECOND_GRACE).await;
        let periods = recorded_periods(out);
        let why = format!("interrupted by {name}: both processes stopped after {periods} periods");
        return Err(crate::signals::Interrupted(why).into());
    }
    let (plant_name, controller_name) = (plant.name, controller.name);
    let (p, c) = match first {
        First::Plant => {
            let p = plant.end(Duration::ZERO).await;
            (p, controller.end(SECOND_GRACE).await)
        }
        _ => {
            let c = controller.end(Duration::ZERO).await;
            (plant.end(SECOND_GRACE).await, c)
        }
    };
    if p.ok && c.ok {
        return Ok(());
    }
    let periods = recorded_periods(out);
    let said = |e: &Ended| if e.tail.is_empty() { String::new() } else { format!(": {}", e.tail) };
    match (p.ok, c.ok, first) {
        (true, _, _) => {
            anyhow::bail!("the {controller_name} process {} after the plant finished{}", c.status, said(&c))
        }
        (false, _, First::Controller) if c.code == Some(0) => anyhow::bail!(
            "the {controller_name} process exited with code 0 after {periods} periods, before the run ended; \
             the {plant_name} process then {}{}",
            p.status,
            said(&p)
        ),
        (false, false, First::Controller) => anyhow::bail!(
            "the {controller_name} process {} after {periods} periods{}; the {plant_name} process then {}{}",
            c.status,
            said(&c),
            p.status,
            said(&p)
        ),
        (false, _, _) => {
            let mut message = format!("the {plant_name} process {} after {periods} periods{}", p.status, said(&p));
            if !c.ok {
                message.push_str(&format!("; the {controller_name} process {}{}", c.status, said(&c)));
            }
            anyhow::bail!(message)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use protocol::ipc::WaitMode;

    #[test]
    fn a_shared_cpu_is_warned_of_only_for_the_busy_polling_waits() {
        assert!(shared_cpu_warning(1, WaitMode::Hybrid).is_some_and(|w| w.contains("`hybrid` wait")));
        assert!(shared_cpu_warning(1, WaitMode::Spin).is_some());
        assert_eq!(shared_cpu_warning(1, WaitMode::Block), None);
        assert_eq!(shared_cpu_warning(2, WaitMode::Spin), None);
    }
}
