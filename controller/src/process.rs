//! A controller as a process (feature `ipc`): its command line, the contract for any controller
//! binary (README "Writing a controller"), and the common life of one over iceoryx2.

use std::path::PathBuf;
use std::process::ExitCode;

use protocol::ipc::{serve, Hello, Timeouts};
use protocol::{ActuatorCommand, SensorFrame};

use crate::params_file::ControllerFile;

impl ControllerFile {
    /// Reads `--params` for the binary `name`, or says why not (exit code 2).
    pub fn read_for(name: &str, args: &ControllerArgs) -> Result<Self, ExitCode> {
        Self::read(&args.params).map_err(|e| {
            eprintln!("{name}: {e}");
            ExitCode::from(2)
        })
    }
}

/// The command line every controller binary takes.
#[derive(Debug, Clone, clap::Parser)]
pub struct ControllerArgs {
    /// Service prefix of the run (all services are PREFIX/...).
    #[arg(long)]
    pub service: String,
    /// Parameter file written by the orchestrator.
    #[arg(long)]
    pub params: PathBuf,
    /// How to wait for the next sensor frame.
    #[arg(long, value_enum, default_value_t = protocol::ipc::WaitMode::Spin)]
    pub wait: protocol::ipc::WaitMode,
    /// Seconds without a frame after which the plant counts as hung.
    #[arg(long, default_value = "5", value_parser = protocol::ipc::parse_peer_timeout)]
    pub peer_timeout: std::time::Duration,
    /// Pin this process to a CPU core.
    #[arg(long)]
    pub cpu: Option<usize>,
    /// Greet the plant with this protocol version instead of ours (to test the handshake).
    #[arg(long, hide = true)]
    pub protocol_version: Option<u64>,
    /// Answer period K with a non-finite current (to test the plant's command check).
    #[arg(long, hide = true, value_name = "K")]
    pub fault_nan_at: Option<u64>,
    /// Answer period K echoing k = K − 1 (to test the plant's order check).
    #[arg(long, hide = true, value_name = "K")]
    pub fault_stale_k_at: Option<u64>,
    /// Sleep before answering every period k with (k + 1) mod N = 0 (to test a real-time run's
    /// misses; docs/realtime.md).
    #[arg(long, hide = true, value_name = "N", requires = "fault_slow_by", value_parser = clap::value_parser!(u64).range(1..))]
    pub fault_slow_every: Option<u64>,
    /// How long a slow period sleeps [s].
    #[arg(long, hide = true, value_name = "SECONDS", requires = "fault_slow_every")]
    pub fault_slow_by: Option<f64>,
}

/// The common life of a controller process: parse the wait mode, pin, connect and greet, answer
/// every period with `law`, report. Exit codes: 0 done, 1 the transport failed, 2 bad arguments.
pub fn run(
    name: &str,
    args: &ControllerArgs,
    file: &ControllerFile,
    law: impl FnMut(&SensorFrame) -> ActuatorCommand,
) -> ExitCode {
    let mode = args.wait;
    if let Some(cpu) = args.cpu {
        protocol::ipc::pin_to_cpu(cpu);
    }
    let mut hello = Hello::new(file.config.dt, file.periods);
    if let Some(v) = args.protocol_version {
        hello.protocol_version = v;
    }
    let timeouts = Timeouts::for_peer(args.peer_timeout);
    let mut law = law;
    let (nan_at, stale_at) = (args.fault_nan_at, args.fault_stale_k_at);
    let slow =
        args.fault_slow_every.zip(args.fault_slow_by.and_then(|s| std::time::Duration::try_from_secs_f64(s).ok()));
    let law = move |frame: &SensorFrame| {
        let command = law(frame);
        if let Some((_, by)) = slow.filter(|(every, _)| (frame.k + 1).is_multiple_of(*every)) {
            std::thread::sleep(by);
        }
        match (nan_at, stale_at) {
            (Some(k), _) if frame.k == k => ActuatorCommand { current_x: f64::NAN, ..command },
            (_, Some(k)) if frame.k == k => ActuatorCommand { k: k.saturating_sub(1), ..command },
            _ => command,
        }
    };
    match serve(&args.service, mode, timeouts, &hello, law) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("{name}: {e}");
            ExitCode::from(1)
        }
    }
}
