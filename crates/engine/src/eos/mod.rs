//! Equations of state.  The engine only needs P(ρ), c(ρ) and the specific internal
//! energy u(ρ) for the energy diagnostic; a barotropic EOS has no energy equation
//! (SPEC §2).  New EOS (Tillotson, ANEOS tables, …) implement the same trait.

mod polytrope;

pub use polytrope::Polytrope;

/// A barotropic equation of state P = P(ρ).
pub trait Eos: Send + Sync {
    /// Pressure at density `rho`.
    fn pressure(&self, rho: f64) -> f64;
    /// Adiabatic sound speed at density `rho` and pressure `p`.
    fn sound_speed(&self, rho: f64, p: f64) -> f64;
    /// Specific internal energy u(ρ) with du/dρ = P/ρ² (so that Σ m u is the energy
    /// that the pressure forces exchange with the kinetic energy).
    fn specific_internal_energy(&self, rho: f64) -> f64;
    /// A short human-readable name for logs.
    fn name(&self) -> String;
}
