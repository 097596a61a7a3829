//! Non-smooth contact: links (kinematics), set-valued laws, and the prox solver.

pub mod laws;
pub mod links;
pub mod solver;

pub use laws::SetValuedLaw;
pub use links::{Constraint, LinearContact, LinearFriction, Link, LinkInput, RingContact, SparseRow};
pub use solver::{ActiveLaw, DelassusProblem, NotConverged, SolverParameters};
