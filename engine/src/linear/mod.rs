//! Stage four (an alternative to running): linear models of a compiled diagram.
//!
//! This folder owns the linearisation at an operating point ([`linearize`]: each block's
//! linear model assembled into one system with its transport delays kept exact, and the
//! `linearize` document), the analyses' JSON layout ([`json`]: serde_json with a formatter of
//! ours), frequency responses and loop measures on top of it ([`freq`]),
//! rational transfer functions in `s` ([`tf`], also what a block's `tf:` parameter is
//! evaluated to) and truncated power series for the paper's dead-time identities ([`series`]).
//! The items of [`linearize`] are re-exported here, so `linear::Linearization` is the path.

pub mod freq;
pub mod json;
pub mod linearize;
pub mod series;
pub mod tf;

pub use linearize::*;
