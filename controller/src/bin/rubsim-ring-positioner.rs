//! `rubsim-ring-positioner`: a second controller that speaks the protocol. It holds the ring at
//! a fixed target with the ring loop of the two-phase controller and never looks at the rotor,
//! so with it the active ring behaves like a controlled, centred, soft ring.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use rubsim_controller::process::{run, ControllerArgs};
use rubsim_controller::ControllerFile;
use rubsim_controller::RingPositioner;

fn main() -> ExitCode {
    let args = ControllerArgs::parse();
    let file = match ControllerFile::read_for("rubsim-ring-positioner", &args) {
        Ok(f) => f,
        Err(code) => return code,
    };
    let positioner = RingPositioner {
        ring_loop: file.config.parameters.ring_loop(),
        model: file.config.model,
        target: (0.0, 0.0),
        dt: file.config.dt,
    };
    let mut previous = None;
    run("rubsim-ring-positioner", &args, &file, |frame| {
        let (command, ring) = positioner.step(previous, frame);
        previous = Some(ring);
        command
    })
}
