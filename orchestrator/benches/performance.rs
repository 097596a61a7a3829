//! The table of BENCHMARKS.md in one run: the plant's cost per fine step and real-time factor
//! (free flight, passive rub, active rub with the controller library; reduced and full model),
//! the lock-step round trip of one period (iceoryx2 in its three waits against a Unix-socket pair
//! and a pipe pair carrying the same frames), co-simulation over in-process wall time, and the
//! cost per step over the number of shaft elements (with the reference's modal damping, and
//! banded with Rayleigh damping).
//! `cargo bench -p rubsim-orchestrator --bench performance`

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use plant::closed_loop::run_closed_loop;
use plant::link::{passive, Computed};
use plant::record::Writing;
use plant::rig::Rig;
use plant::scenario::Scenario;
use plant::timestepping::FreeFlightForm;
use protocol::ipc::{Hello, PlantEndpoint, Timeouts, WaitMode};
use protocol::{ActuatorCommand, SensorFrame};

const ROUND_TRIPS: u64 = 20_000;

fn scenario(file: &str, overrides: &[&str]) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios").join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    rubsim_orchestrator::setup::load(&path, &o).expect("bench scenario")
}

/// ns per fine step over `periods` controller periods after `warmup` periods, best of three, the
/// plant's DOFs and how its free flight was evaluated; the controller library in the loop if
/// the scenario is active.
fn per_step(s: &Scenario, warmup: u64, periods: u64) -> (f64, usize, FreeFlightForm) {
    let mut rig = Rig::from_scenario(s).expect("rig");
    let config = rubsim_orchestrator::setup::controller_config(s).expect("controller");
    let mut state = controller::ControllerState::default();
    let mut run = |rig: &mut Rig, n: u64| match &config {
        Some(c) => {
            let mut link = Computed::new(|frame: &SensorFrame| {
                let (next, command, _) = c.step(&state, frame);
                state = next;
                command
            });
            run_closed_loop(rig, n, &mut link, |_| Ok(())).expect("run");
        }
        None => run_closed_loop(rig, n, &mut passive(), |_| Ok(())).expect("run"),
    };
    run(&mut rig, warmup);
    let mut best = f64::INFINITY;
    for _ in 0..3 {
        let start = Instant::now();
        run(&mut rig, periods);
        best = best.min(start.elapsed().as_secs_f64() * 1e9 / (periods * rig.steps_per_period()) as f64);
    }
    (best, rig.integrator().q().len(), rig.integrator().free_flight_form())
}

/// The same case with the dense map (the reference, and the "before") and the modal one.
const MAPS: [&str; 2] = ["solver.free_flight=\"dense\"", "solver.free_flight=\"modal\""];

fn plant_table() {
    println!("## Plant per fine step (in process, ΔtS = 1e-5 s, best of 3)\n");
    println!("| case | model | DOF | dense map ns | modal ns | real-time factor (dense → modal) |");
    println!("|---|---|---|---|---|---|");
    let free = ["unbalance.t_on=0.0", "ring.clearance=0.015", "timing.t_end=30"];
    let rub = ["unbalance.t_on=0.0", "timing.t_end=30"];
    let cases: [(&str, &str, &[&str]); 3] = [
        ("free flight", "passive-500rpm.toml", &free),
        ("passive rub", "passive-500rpm.toml", &rub),
        ("active rub (controller library)", "active-500rpm.toml", &rub),
    ];
    for (label, file, overrides) in cases {
        for (model, extra) in [("Craig–Bampton", None), ("full FE", Some("reduction.kind=\"full\""))] {
            let [(dense, dof, _), (modal, _, _)] = MAPS.map(|map| {
                let mut o = overrides.to_vec();
                o.extend(extra);
                o.push(map);
                per_step(&scenario(file, &o), 5_000, 5_000)
            });
            println!(
                "| {label} | {model} | {dof} | {dense:.0} | {modal:.0} | {:.1} → {:.1} |",
                1e9 / dense / 1e5,
                1e9 / modal / 1e5
            );
        }
    }
}

/// Median and 99th percentile [µs] of round-trip samples [ns].
fn quantiles(mut ns: Vec<u64>) -> (f64, f64) {
    ns.sort_unstable();
    let at = |q: f64| ns[((ns.len() - 1) as f64 * q).round() as usize] as f64 * 1e-3;
    (at(0.5), at(0.99))
}

/// The peer side of a transport, in a child process: answers every frame with a command.
fn peer(transport: &str, name: &str) {
    protocol::ipc::pin_to_cpu(1);
    let mode = match transport {
        "spin" => Some(WaitMode::Spin),
        "hybrid" => Some(WaitMode::Hybrid),
        "block" => Some(WaitMode::Block),
        _ => None,
    };
    if let Some(mode) = mode {
        let hello = Hello::new(1e-4, ROUND_TRIPS);
        protocol::ipc::serve(name, mode, Timeouts::for_peer(Duration::from_secs(10)), &hello, |f| ActuatorCommand {
            k: f.k,
            ..Default::default()
        })
        .expect("serve");
        return;
    }
    // Unix socket or pipe: the frames on stdin, the commands on stdout (the parent's ends).
    let (mut input, mut output): (Box<dyn Read>, Box<dyn Write>) =
        (Box::new(std::io::stdin().lock()), Box::new(std::io::stdout().lock()));
    let mut frame = [0u8; std::mem::size_of::<SensorFrame>()];
    let command = [0u8; std::mem::size_of::<ActuatorCommand>()];
    for _ in 0..ROUND_TRIPS {
        input.read_exact(&mut frame).expect("frame");
        output.write_all(&command).expect("command");
        output.flush().expect("flush");
    }
}

fn spawn_peer(transport: &str, name: &str, stdin: Stdio, stdout: Stdio) -> Child {
    Command::new(std::env::current_exe().expect("bench binary"))
        .args(["--peer", transport, name])
        .stdin(stdin)
        .stdout(stdout)
        .spawn()
        .expect("peer")
}

/// One lock-step exchange per period over a byte stream: 56 bytes out, 32 back.
fn stream_round_trips(mut tx: impl Write, mut rx: impl Read) -> Vec<u64> {
    let frame = [0u8; std::mem::size_of::<SensorFrame>()];
    let mut command = [0u8; std::mem::size_of::<ActuatorCommand>()];
    (0..ROUND_TRIPS)
        .map(|_| {
            let start = Instant::now();
            tx.write_all(&frame).expect("frame");
            tx.flush().expect("flush");
            rx.read_exact(&mut command).expect("command");
            start.elapsed().as_nanos() as u64
        })
        .collect()
}

/// The round trips, measured on a thread of their own: its pinning to core 0 must not pass to
/// the processes later tables start (a child inherits its parent thread's CPU set, and two
/// spinning processes on one core run ten times slower).
fn ipc_table() {
    std::thread::spawn(ipc_round_trips).join().expect("round trips");
}

fn ipc_round_trips() {
    println!("\n## Lock-step round trip of one period ({ROUND_TRIPS} periods, plant side on core 0, peer on core 1)\n");
    println!("| transport | median µs | p99 µs |");
    println!("|---|---|---|");
    protocol::ipc::pin_to_cpu(0);
    for (label, mode, transport) in [
        ("iceoryx2, spin", WaitMode::Spin, "spin"),
        ("iceoryx2, hybrid", WaitMode::Hybrid, "hybrid"),
        ("iceoryx2, block", WaitMode::Block, "block"),
    ] {
        let name = format!("rubsim-bench-{}-{transport}", std::process::id());
        let mut child = spawn_peer(transport, &name, Stdio::null(), Stdio::null());
        let hello = Hello::new(1e-4, ROUND_TRIPS);
        let plant =
            PlantEndpoint::connect(&name, mode, Timeouts::for_peer(Duration::from_secs(10)), &hello).expect("connect");
        let samples: Vec<u64> = (0..ROUND_TRIPS)
            .map(|k| {
                let start = Instant::now();
                plant.send(SensorFrame { k, ..Default::default() }).expect("send");
                plant.receive(k, |c| c.k).expect("receive");
                start.elapsed().as_nanos() as u64
            })
            .collect();
        child.wait().expect("peer ends");
        let (median, p99) = quantiles(samples);
        println!("| {label} | {median:.2} | {p99:.2} |");
    }
    let (ours, theirs) = UnixStream::pair().expect("socket pair");
    let mut child = spawn_peer(
        "stream",
        "-",
        Stdio::from(std::os::fd::OwnedFd::from(theirs.try_clone().expect("clone"))),
        Stdio::from(std::os::fd::OwnedFd::from(theirs)),
    );
    let (median, p99) = quantiles(stream_round_trips(&ours, &ours));
    child.wait().expect("peer ends");
    println!("| Unix socket pair, blocking | {median:.2} | {p99:.2} |");
    let mut child = spawn_peer("stream", "-", Stdio::piped(), Stdio::piped());
    let (tx, rx) = (child.stdin.take().expect("stdin"), child.stdout.take().expect("stdout"));
    let (median, p99) = quantiles(stream_round_trips(tx, rx));
    child.wait().expect("peer ends");
    println!("| pipe pair, blocking | {median:.2} | {p99:.2} |");
}

/// Wall time of `rubsim run` on the active reference with `extra` arguments [s], best of 3,
/// with that run's transport costs (two processes).
fn rubsim_wall(extra: &[&str]) -> (f64, Option<plant::link::Transport>) {
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/active-500rpm.toml");
    let out = std::env::temp_dir().join(format!("rubsim-bench-run-{}", std::process::id()));
    let (mut best, mut transport) = (f64::INFINITY, None);
    for _ in 0..3 {
        let mut args = vec!["run".to_string(), scenario.display().to_string(), "--force".into(), "--out".into()];
        args.push(out.display().to_string());
        args.extend(extra.iter().map(|s| s.to_string()));
        let status =
            Command::new(env!("CARGO_BIN_EXE_rubsim")).args(&args).stdout(Stdio::null()).status().expect("rubsim");
        assert!(status.success(), "rubsim {args:?}");
        let summary = plant::record::Summary::read(&out).expect("summary");
        if summary.performance.wall_s < best {
            (best, transport) = (summary.performance.wall_s, summary.performance.transport);
        }
    }
    let _ = std::fs::remove_dir_all(&out);
    (best, transport)
}

/// The active reference run in this process with its records written on the run's thread, as
/// a plant in two processes on a 2-core machine writes them: wall s, best of 3.
fn inline_wall() -> f64 {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/active-500rpm.toml");
    let s = rubsim_orchestrator::setup::load(&file, &[]).expect("the active reference");
    let out = std::env::temp_dir().join(format!("rubsim-bench-inline-{}", std::process::id()));
    let best = (0..3)
        .map(|_| {
            let config = rubsim_orchestrator::setup::controller_config(&s).expect("controller");
            rubsim_orchestrator::in_process::run_scenario_writing(
                &s,
                config,
                &file,
                &out,
                Writing::Inline,
                &Default::default(),
            )
            .expect("run");
            plant::record::Summary::read(&out).expect("summary").performance.wall_s
        })
        .fold(f64::INFINITY, f64::min);
    let _ = std::fs::remove_dir_all(&out);
    best
}

fn cosim_table() {
    println!("\n## The active reference run (8 s simulated), best of 3\n");
    println!(
        "| mode | wall s | real-time factor | periods the plant waited for u_k, s | publish y_k µs | take u_k µs | periods it woke the controller | transport bound s (wall / bound) |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    let (dense, _) = rubsim_wall(&["--in-process", "--set", MAPS[0]]);
    println!("| in process, dense map | {dense:.3} | {:.2} | | | | | |", 8.0 / dense);
    let (inside, _) = rubsim_wall(&["--in-process"]);
    println!("| in process, modal | {inside:.3} | {:.2} | | | | | |", 8.0 / inside);
    let alone = inline_wall();
    println!(
        "| in process, modal, records on the run's thread | {alone:.3} | {:.2} (× {:.3} of in process) | | | | | |",
        8.0 / alone,
        alone / inside
    );
    for wait in ["hybrid", "spin", "block"] {
        let (apart, transport) = rubsim_wall(&["--wait", wait]);
        let t = transport.expect("a two-process run reports its transport");
        // What the plant cannot leave out: its work placed as two processes place it here, and
        // its own publish and take in each period (each side's wait for the other excluded).
        let bound = alone + PERIODS as f64 * (t.publish_s + t.take_s);
        println!(
            "| two processes, modal, {wait} | {apart:.3} | {:.2} (× {:.3} of in process, × {:.3} of it with the records on its thread) | {} of 80 000, {:.3} | {:.2} | {:.2} | {} | {bound:.3} (× {:.3}) |",
            8.0 / apart,
            apart / inside,
            apart / alone,
            t.waited_periods,
            t.wait_s,
            t.publish_s * 1e6,
            t.take_s * 1e6,
            t.woken_periods,
            apart / bound
        );
    }
}

/// Control periods of the active reference run (8 s at ΔtC = 1e-4 s) [-].
const PERIODS: u64 = 80_000;

/// The shaft meshes of the two scaling tables [elements].
const MESHES: [usize; 6] = [8, 16, 32, 64, 128, 256];

fn scaling_table() {
    println!("\n## Passive rub per fine step over shaft elements (best of 3)\n");
    println!("| elements | Craig–Bampton DOF | dense ns | modal ns | full FE DOF | dense ns | modal ns |");
    println!("|---|---|---|---|---|---|---|");
    for elements in MESHES {
        let e = format!("shaft.elements={elements}");
        let base = ["unbalance.t_on=0.0", "timing.t_end=30", e.as_str()];
        let [reduced_dense, reduced_modal] = MAPS.map(|map| {
            let mut o = base.to_vec();
            o.push(map);
            per_step(&scenario("passive-500rpm.toml", &o), 2_000, 1_000)
        });
        let periods = if elements >= 128 { 20 } else { 200 };
        let [full_dense, full_modal] = MAPS.map(|map| {
            let mut o = base.to_vec();
            o.extend(["reduction.kind=\"full\"", map]);
            per_step(&scenario("passive-500rpm.toml", &o), periods, periods)
        });
        println!(
            "| {elements} | {} | {:.0} | {:.0} | {} | {:.0} | {:.0} |",
            reduced_dense.1, reduced_dense.0, reduced_modal.0, full_dense.1, full_dense.0, full_modal.0
        );
    }
}

/// The full FE model with Rayleigh damping over shaft elements: modal blocks where the default
/// keeps them, the banded step everywhere.
fn banded_table() {
    println!("\n## The full FE model with Rayleigh damping, passive rub per fine step (best of 3)\n");
    println!("| elements | DOF | half-bandwidth | modal ns | banded ns | default |");
    println!("|---|---|---|---|---|---|");
    for elements in MESHES {
        let e = format!("shaft.elements={elements}");
        let base = ["unbalance.t_on=0.0", "timing.t_end=30", e.as_str()];
        let rig = |map: &str| {
            let mut o = base.to_vec();
            o.extend(RAYLEIGH);
            o.push(map);
            scenario("passive-500rpm.toml", &o)
        };
        let periods = if elements >= 128 { 100 } else { 200 };
        // The default; where it keeps no modal block it is the banded step itself.
        let (default_ns, dofs, default) = per_step(&rig("solver.free_flight=\"modal\""), periods, periods);
        let (choice, modal_ns, (banded_ns, _, banded)) = if default.modal_dofs > 0 {
            let banded = per_step(&rig("solver.free_flight=\"banded\""), periods, periods);
            ("modal", format!("{default_ns:.0}"), banded)
        } else {
            ("banded", "—".to_string(), (default_ns, dofs, default))
        };
        let half = banded.half_bandwidth;
        println!("| {elements} | {dofs} | {half} | {modal_ns} | {banded_ns:.0} | {choice} |");
    }
}

/// Rayleigh damping of 1 % at the reference rotor's first mode (11.5 Hz) and at 600 Hz:
/// α = 2ζ ω₁ω₂/(ω₁ + ω₂) [1/s], β = 2ζ/(ω₁ + ω₂) [s], on the full FE model.
const RAYLEIGH: [&str; 4] =
    ["reduction.kind=\"full\"", "damping.kind=\"rayleigh\"", "damping.alpha=1.417", "damping.beta=5.2e-6"];

fn main() {
    let args: Vec<String> = std::env::args().collect();
    if let Some(i) = args.iter().position(|a| a == "--peer") {
        peer(&args[i + 1], &args[i + 2]);
        return;
    }
    // `cargo bench` passes --bench; any other argument names the sections to run.
    let only: Vec<&str> = args[1..].iter().map(String::as_str).filter(|a| !a.starts_with('-')).collect();
    let want = |s: &str| only.is_empty() || only.contains(&s);
    if want("plant") {
        plant_table();
    }
    if want("ipc") {
        ipc_table();
    }
    if want("cosim") {
        cosim_table();
    }
    if want("scaling") {
        scaling_table();
    }
    if want("banded") {
        banded_table();
    }
}
