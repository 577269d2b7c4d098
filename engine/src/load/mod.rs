//! Stage one: diagram text -> a flat list of built blocks with resolved wiring.
//!
//! This folder owns everything that reads what a user wrote: the YAML reader ([`yaml`], the
//! only file that touches serde_yaml), the file model ([`spec`]), where files come from
//! ([`source`]), the `params:` section ([`params`]), numeric expressions ([`expr`]) and their
//! evaluation over rational functions in `s` ([`tf`], with the power series of [`series`]: what a
//! block's `tf:` field becomes), the block registry ([`registry`]: what each type's fields are,
//! how a block is built from them) and the loader itself (`diagram`, private, its [`Diagram`] and [`register_structural`] re-exported here: subsystems flattened,
//! ports resolved, blocks built through the [`Registry`](crate::Registry)). Nothing here knows
//! about time or solvers; its output, a [`Diagram`], is what [`crate::compile`] turns into a
//! runnable model.

mod diagram;
pub mod expr;
pub mod params;
pub mod registry;
pub mod series;
pub mod source;
pub mod spec;
pub mod tf;
pub mod yaml;

pub use diagram::*;
