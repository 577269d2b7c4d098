//! blocksim-blocks: the standard block library of blocksim and its registry.
//!
//! # Why a separate crate
//!
//! The engine (`blocksim-engine`) knows no concrete block: it compiles a diagram into a graph of
//! `dyn Block` and runs solvers, events, delays and linear analysis against the
//! [`Block`](blocksim_engine::block::Block) contract alone. Blocks know no solver: they answer
//! questions about themselves (ports, states, outputs, derivatives, zero crossings, modes,
//! breakpoints, sample hits, linear models). This crate is the blocks' side of that split; it
//! depends on the engine's contract and registry types only, so a new block never touches the
//! engine, and the engine can change its solvers without touching a block. Other libraries (the
//! hardware block in `blocksim-hw`, the engine's own `subsystem`) register into the same
//! [`Registry`].
//!
//! # What is here
//!
//! One module per family (private but for the four whose blocks are driven directly in
//! tests: [`continuous`], [`sources`], [`rate_backlash`], [`from_file`]), each with its [`BlockType`](blocksim_engine::registry::BlockType)
//! statics (the YAML name, a summary, the ports and every parameter as a
//! [`ParamDoc`](blocksim_engine::registry::ParamDoc); that list *is* the validation of a
//! block's fields) and its block structs:
//!
//! * [`sources`] — `constant`, `step`, `ramp`, `sine`, `pulse`, `clock`, `uniform_noise`,
//!   `gaussian_noise`, `chirp`;
//! * `math` — `gain`, `sum`, `product`, `abs`, `sign`, `min_max`;
//! * [`continuous`] — `integrator`, `integrator_limited`, `transfer_fcn`, `state_space`,
//!   `transport_delay`, `variable_transport_delay`;
//! * `nonlinear` — `saturation`, `saturation_dynamic`;
//! * `discontinuities` — `dead_zone`, `relay`, `quantizer`, `coulomb_viscous_friction`;
//! * [`rate_backlash`] — `rate_limiter`, `backlash` (corners that depend on the input's rate);
//! * `routing` — `switch`;
//! * `lookup` — `lookup_1d`, `lookup_2d`;
//! * `fcn` — `fcn` (an expression of the inputs);
//! * `pid` — `pid` (continuous or, with `sample_time`, discrete; 1DOF or 2DOF) and
//!   `discrete_pid` (the same block, `sample_time` required);
//! * [`from_file`] — `from_file` (CSV data as signals);
//! * `discrete` — `zero_order_hold`, `unit_delay`, `discrete_transfer_fcn`,
//!   `discrete_state_space`, `discrete_integrator`;
//! * `structural` — `inport`, `outport` (subsystem markers the loader resolves into wires).
//!
//! # Conventions
//!
//! * Single-input blocks name their input `u`, single-output blocks their output `y`;
//!   multi-input blocks use `in1..inN`, `state_space` outputs `out1..outP`.
//! * Anything with a corner or a switch keeps a *mode* that only `update_mode` changes; within a
//!   solver step the mode is frozen and `output`/`derivative`/`zero_crossings` are smooth. Sources
//!   with switching times (`step`, `ramp`, `pulse`) decide their branch from the mode too, which
//!   only `take_breakpoint` changes, from the switching time they declared, never by comparing
//!   `t` with it (see [`sources`]).
//! * Nonlinear blocks' linear models are the slope of the current mode, named in
//!   `LinearModel::mode`; sources have empty models (exogenous signals).
//! * No allocation in `output`, `derivative` or `zero_crossings`.

#![warn(missing_docs)]

use blocksim_engine::registry::Registry;

// Public only where a block is driven directly from outside the crate (its tests, the
// rate-limiter/backlash property tests of the workspace); everything else is reached through
// the registry.
pub mod continuous;
mod discontinuities;
mod discrete;
mod fcn;
pub mod from_file;
mod lookup;
mod math;
mod nonlinear;
mod pid;
pub mod rate_backlash;
mod routing;
pub mod sources;
mod structural;
mod util;

/// Register every standard block type, in the order `blocksim blocks` lists them.
pub fn register_standard(registry: &mut Registry) {
    sources::register(registry);
    math::register(registry);
    continuous::register(registry);
    nonlinear::register(registry);
    discontinuities::register(registry);
    rate_backlash::register(registry);
    routing::register(registry);
    lookup::register(registry);
    fcn::register(registry);
    pid::register(registry);
    from_file::register(registry);
    discrete::register(registry);
    structural::register(registry);
}

/// A registry holding the standard block types only.
pub fn standard_registry() -> Registry {
    let mut registry = Registry::new();
    register_standard(&mut registry);
    registry
}
