//! blocksim-engine: the simulation engine of blocksim.
//!
//! It knows no concrete block: it compiles a diagram of `dyn Block`s (the contract in
//! [`block`]) into flat arrays and runs them with exact breakpoints, located zero crossings and
//! error-controlled transport-delay histories. See ARCHITECTURE.md for the map.
//!
//! # The front door
//!
//! A host needs the names re-exported here: a [`Simulation`] built from a diagram given as a
//! string ([`Simulation::from_str`]) or read through a [`DiagramSource`] ([`FileSystem`] with a
//! search path, [`MemorySource`] for files held in memory), with the block types of a
//! [`Registry`] (the `blocksim` crate's `registry()` has every shipped one, and its crate
//! documentation runs the paper's Fig. 3 loop from a string). New block types implement
//! [`Block`] (its [`Ports`], [`SampleTime`]) and register a [`BlockType`]; numeric functions
//! diagram expressions may call are a [`Function`] (its [`Arity`]) given to
//! [`Registry::register_function`], polynomials in `s` for transfer functions a
//! [`PolynomialFunction`] given to [`Registry::register_polynomial`] (both listed as a
//! [`FunctionEntry`] of [`Functions`]). Results come as a
//! [`MemoryRecorder`] or through any [`Recorder`]; failures as an [`Error`] naming the file,
//! line, block and port. The modules stay public for the CLI and the analyses; their items are
//! not all meant for hosts.

// Our one error type carries the file, line, block and message of a fault; it lives on the cold
// path, and keeping it a plain enum keeps construction and matching simple.
#![allow(clippy::result_large_err)]
#![warn(missing_docs)]

pub mod block;
pub mod compile;
pub mod error;
pub mod linear;
pub mod load;
/// The block registry, where block authors register their types: [`load::registry`].
pub use load::registry;
pub mod run;
pub mod schema;
pub mod simulation;
pub mod suggest;

pub use block::{Block, Ports, SampleTime};
pub use compile::Model;
pub use error::{Error, Result};
pub use load::expr::{Arity, Function, FunctionEntry, Functions, PolynomialFunction};
pub use load::source::{DiagramSource, FileSystem, MemorySource};
pub use registry::{BlockType, Registry};
pub use run::record::{MemoryRecorder, Recorder};
pub use run::sim::RunStats;
pub use simulation::Simulation;
