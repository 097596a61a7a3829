//! What the `rubsim` binary and the end-to-end tests share: turning a scenario into a run's
//! configuration.

pub mod setup;
