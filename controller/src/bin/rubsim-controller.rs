//! `rubsim-controller`: the two-phase controller as a process, over iceoryx2.

#![forbid(unsafe_code)]

use std::process::ExitCode;

use clap::Parser;
use rubsim_controller::process::{run, ControllerArgs};
use rubsim_controller::ControllerFile;
use rubsim_controller::ControllerState;

fn main() -> ExitCode {
    let args = ControllerArgs::parse();
    let file = match ControllerFile::read_for("rubsim-controller", &args) {
        Ok(f) => f,
        Err(code) => return code,
    };
    let config = file.config;
    let mut state = ControllerState::default();
    run("rubsim-controller", &args, &file, |frame| {
        let (next, command, _) = config.step(&state, frame);
        state = next;
        command
    })
}
