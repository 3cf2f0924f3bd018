//! protoimpact-engine: SPH with tree self-gravity for colliding polytropes
//! (Nouda, Emori & Nakazawa 2009; SPEC §4).  Pure Rust, parallel with rayon, f64.
//! The engine knows particles, kernels, EOS and gravity — nothing about planets.
//!
//! Layers, each depending only on the ones above it:
//! kernel, eos → particles, tree → neighbours, gravity → sph → simulation.

pub mod diagnostics;
pub mod eos;
pub mod error;
pub mod gravity;
pub mod kernel;
pub mod neighbours;
pub mod params;
pub mod particles;
pub mod sample;
pub mod simd;
pub mod simulation;
pub mod sph;
pub mod tree;

pub use diagnostics::Diagnostics;
pub use eos::{Eos, Polytrope};
pub use error::{EngineError, Result};
pub use params::{schema, GravityMethod, GravityParams, Kind, NeighbourCount, Params, Spec, SphParams, StepParams, TreeParams, Value};
pub use particles::{Fields, Particles, Vec3};
pub use simulation::{evaluate, hydro_accelerations, least_particles, snapshot_hydro, Checkpoint, Simulation, Timers};
