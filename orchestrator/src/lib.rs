//! What the `rubsim` binary and the end-to-end tests share: turning a scenario into a run's
//! configuration, the paper's criteria, and the pool that runs maps and searches.

pub mod compare;
pub mod criteria;
pub mod parallel;
pub mod robustness;
pub mod run;
pub mod rundir;
pub mod setup;
pub mod signals;
pub mod soft_mount;
pub mod study;
