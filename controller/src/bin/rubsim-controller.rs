//! `rubsim-controller`: the two-phase controller as a process, over iceoryx2.

use std::process::ExitCode;

use clap::Parser;
use rubsim_controller::process::{run, ControllerArgs, ControllerFile};
use rubsim_controller::ControllerState;

fn main() -> ExitCode {
    let args = ControllerArgs::parse();
    let file = match ControllerFile::read(&args.params) {
        Ok(f) => f,
        Err(e) => {
            eprintln!("rubsim-controller: {e}");
            return ExitCode::from(2);
        }
    };
    let config = file.config;
    let mut state = ControllerState::default();
    run("rubsim-controller", &args, &file, |frame| {
        let (next, command, _) = config.step(&state, frame);
        state = next;
        command
    })
}
