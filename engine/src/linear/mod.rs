//! Stage four (an alternative to running): linear models of a compiled diagram.
//!
//! This folder owns the linearisation at an operating point ([`linearize`]: each block's
//! linear model assembled into one system with its transport delays kept exact, and the
//! `linearize` document), the analyses' JSON layout ([`json`]: serde_json with a formatter of
//! ours) and frequency responses and loop measures on top of it ([`freq`]). The rational
//! transfer functions in `s` a block's `tf:` parameter is evaluated to, and the power series of
//! the paper's dead-time identities, are the loader's ([`crate::load::tf`],
//! [`crate::load::series`]): this stage reads them, the loader cannot depend on it. The items of
//! [`linearize`] are re-exported here, so `linear::Linearization` is the path.

pub mod freq;
pub mod json;
pub mod linearize;

pub use linearize::*;
