//! Closed-loop simulation of sroc controllers: a plant integrating the forward dynamics
//! ([`plant`]), Cartesian and joint trajectories with quintic time scaling ([`trajectory`]),
//! the simulation loop with its metrics ([`run`]) and TOML scenario files ([`scenario`]).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod plant;
pub mod run;
pub mod scenario;

pub mod trajectory;

pub use run::{simulate, Record, SimError, Simulation, Summary, Timing};
pub use scenario::{Scenario, ScenarioError};
