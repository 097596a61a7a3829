//! The `rubsim` command line as a library: one module per command (`commands`), and what they
//! run on: a run in this process or as two processes, the one study engine with the maps and
//! searches made on it, comparisons, replay, the figures and the FMU archive.

pub mod calibrate;
pub mod commands;
pub mod compare;
pub mod cosim;
pub mod criteria;
pub mod failure;
pub mod figures;
pub mod fmu;
pub mod in_process;
pub mod map;
pub mod modes;
pub mod paper;
pub mod parallel;
pub mod realtime_report;
pub mod replay;
pub mod report;
pub mod rundir;
pub mod setup;
pub mod signals;
pub mod study;
