//! Stage three: running a compiled [`Model`](crate::Model) through time.
//!
//! This folder owns the run loop ([`sim`]: step limits, breakpoints, located zero crossings,
//! sample hits, recording; the step's phases in `sim/step.rs`, zero-crossing location in
//! `sim/events.rs`), the integration methods behind their own trait ([`solver`]; the stiff method in `rosenbrock`, its Jacobian from the blocks' linear models in [`jacobian`], dense or sparse by size, with the sparse LU in `sparse_lu`, and `auto`, which switches between dopri5 and it; those three are crate-private, chosen through [`SolverKind`](crate::compile::options::SolverKind)), the
//! transport-delay histories ([`delay`]) and where rows go ([`record`]). The options a run is
//! held to are the compiled model's ([`crate::compile::options`]).

pub(crate) mod auto;
pub mod delay;
pub mod jacobian;
mod rates;
pub mod record;
pub(crate) mod rosenbrock;
pub mod sim;
pub mod solver;
pub(crate) mod sparse_lu;
