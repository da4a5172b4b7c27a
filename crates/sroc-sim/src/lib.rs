//! Closed-loop simulation of sroc controllers: a plant integrating the forward dynamics
//! ([`plant`]), Cartesian and joint trajectories with quintic time scaling ([`trajectory`]),
//! the simulation loop with its online metrics ([`run`]), where its records go ([`sink`]) and
//! TOML scenario files ([`scenario`]).
//!
//! Short runs: [`simulate`] returns every record. Long runs: [`simulate_streamed`] hands each
//! record to a [`RecordSink`] as it is computed, in memory that does not grow with the duration;
//! [`Simulation::validate`] bounds the cost of any run ([`run`] module docs).
#![forbid(unsafe_code)]
#![warn(missing_docs)]

pub mod campaign;
pub mod plant;
pub mod run;
pub mod scenario;
pub mod sink;

pub mod trajectory;

pub use run::{simulate, simulate_streamed, Metrics, Record, SimError, Simulation, Summary, Timing};
pub use scenario::{Scenario, ScenarioError};
pub use sink::{Decimated, RecordSink};
