//! The rubsim plant: an elastic rotor in an auxiliary-bearing ring, with rigid unilateral contact
//! and Coulomb friction, integrated by Moreau–Jean time-stepping (docs/model.md,
//! docs/numerics.md).
//!
//! A scenario (TOML, SI units, every field defaulting to the reference rig of docs/rig.md) maps
//! onto the typed [`rig::RigParameters`], which a program may change, and those assemble into a
//! [`rig::Rig`]. It steps one controller period at a time with the command held, as the
//! co-simulation does:
//!
//! ```
//! use rubsim_plant::rig::{Rig, RigParameters};
//! use rubsim_plant::scenario::Scenario;
//! use protocol::ActuatorCommand;
//!
//! // The reference rig with the stiff ring, the 30 N unbalance from the start …
//! let s = Scenario::from_toml("", "example", &["unbalance.t_on=0.0".to_string()])?;
//! let mut parameters = RigParameters::of(&s);
//! // … and a smoother ring than the file says.
//! parameters.mu = 0.2;
//! let mut rig = Rig::new(&parameters)?;
//! let mut peak_force = 0.0f64;
//! for k in 0..300 {
//!     rig.apply(&ActuatorCommand { k, ..Default::default() }); // a passive ring ignores it
//!     let period = rig.step_period()?;
//!     peak_force = peak_force.max(period.contact_impulse / rig.dt_controller());
//! }
//! let y = rig.sensor_frame(300);
//! assert_eq!(y.t, 300.0 * s.timing.dt_controller);
//! // Within 30 ms of the onset the rotor has struck the ring, and it stays inside it.
//! let (x, y_rel) = y.relative_position();
//! assert!(peak_force > 0.0 && x.hypot(y_rel) <= s.ring.clearance * (1.0 + 1e-9));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

// `timestepping::simd` alone allows it, for the AVX instructions (docs/numerics.md, "SIMD").
#![deny(unsafe_code)]

pub mod actuator;
pub mod closed_loop;
pub mod contact;
pub mod files;
pub mod linalg;
pub mod link;
pub mod metrics;
pub mod pacing;
#[cfg(feature = "ipc")]
pub mod realtime;
pub mod record;
pub mod recorded;
pub mod rig;
pub mod rotor;
pub mod scenario;
pub mod spin;
pub mod steady_rub;
pub mod timestepping;
