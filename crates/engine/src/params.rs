//! Run parameters with the paper's values as defaults (SPEC: every number the paper
//! fixes is a default, never a constant), and their validation.

use crate::error::{EngineError, Result};

/// Which sphere n_SPH of eq. 5 is counted in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum NeighbourCount {
    /// Particles within radius h of the particle: the paper's words (SPEC §4). With
    /// N_SPH = 32 the kernel then reaches ~8·32 = 256 neighbours within 2h.
    WithinH,
    /// Particles within the kernel support 2h (the common modern convention, N_SPH ≈ 50).
    Within2H,
}

impl NeighbourCount {
    /// Radius (in units of h) of the counting sphere.
    #[inline]
    pub fn radius_factor(self) -> f64 {
        match self {
            NeighbourCount::WithinH => 1.0,
            NeighbourCount::Within2H => 2.0,
        }
    }
}

/// SPH settings (SPEC §4, paper Sec. 2.2).
#[derive(Clone, Debug, PartialEq)]
pub struct SphParams {
    /// Compute pressure (and viscosity) forces at all.
    pub hydro: bool,
    /// Target neighbour number N_SPH of eq. 5.
    pub n_sph: f64,
    /// Convergence parameter h_α of eq. 5.
    pub h_alpha: f64,
    /// Counting sphere of n_SPH.
    pub count: NeighbourCount,
    /// Largest factor by which h may grow in one step (eq. 5 diverges for n_SPH → 0).
    pub h_growth_max: f64,
    /// Upper cap on h (length units); keeps ejected lone particles from blowing up the
    /// neighbour search.  Infinite by default in the engine; the run layer sets it.
    pub h_max: f64,
    /// Artificial viscosity on/off and its parameters (eqs. 9–13).
    pub viscosity: bool,
    pub alpha: f64,
    pub beta: f64,
    /// The 0.01 of eq. 10 (η² h_jk² regularises μ_jk).
    pub eta2: f64,
}

impl Default for SphParams {
    fn default() -> Self {
        Self {
            hydro: true,
            n_sph: 32.0,
            h_alpha: 0.2,
            count: NeighbourCount::WithinH,
            h_growth_max: 2.0,
            h_max: f64::INFINITY,
            viscosity: true,
            alpha: 1.0,
            beta: 2.0,
            eta2: 0.01,
        }
    }
}

/// How self-gravity is summed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GravityMethod {
    /// Octree, Barnes–Hut with quadrupoles and a group walk.
    Tree,
    /// Direct O(N²) summation: the reference oracle.
    Direct,
}

#[derive(Clone, Debug, PartialEq)]
pub struct GravityParams {
    pub enabled: bool,
    /// Gravitational constant (1 in the internal units of SPEC §1).
    pub g: f64,
    pub method: GravityMethod,
    /// Opening angle θ: a cell of extent b (distance from its centre of mass to its
    /// farthest corner) is used as a multipole when b < θ·d, d the distance from the
    /// centre of mass to the nearest point of the receiving group's box.
    pub theta: f64,
}

impl Default for GravityParams {
    fn default() -> Self {
        Self { enabled: true, g: 1.0, method: GravityMethod::Tree, theta: 0.5 }
    }
}

/// Tree shape.
#[derive(Clone, Debug, PartialEq)]
pub struct TreeParams {
    /// Largest number of particles in a leaf.
    pub leaf_size: usize,
    /// Largest number of particles in a group (one interaction list per group).
    pub group_size: usize,
}

impl Default for TreeParams {
    fn default() -> Self {
        Self { leaf_size: 8, group_size: 64 }
    }
}

/// Time-step criteria of the kick–drift–kick leapfrog (SPEC §4; paper silent).
#[derive(Clone, Debug, PartialEq)]
pub struct StepParams {
    /// Courant factor C in dt ≤ C h / (c + 0.6(α c + β max μ)) (Monaghan 1992).
    pub courant: f64,
    /// Factor C_a in dt ≤ C_a √(h/|a|).
    pub accel: f64,
    /// Largest step allowed.
    pub dt_max: f64,
    /// A step below this is a breakdown (reported as an error, never an endless loop).
    pub dt_min: f64,
    /// Velocity damping time τ for relaxing bodies: each half kick multiplies v by
    /// exp(−dt/(2τ)).  ∞ (the default) is no damping — the physical runs.
    pub damping_time: f64,
}

impl Default for StepParams {
    fn default() -> Self {
        Self { courant: 0.3, accel: 0.3, dt_max: f64::INFINITY, dt_min: 1e-12, damping_time: f64::INFINITY }
    }
}

#[derive(Clone, Debug, PartialEq, Default)]
pub struct Params {
    pub sph: SphParams,
    pub gravity: GravityParams,
    pub tree: TreeParams,
    pub step: StepParams,
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(EngineError::invalid(format!("{name} must be finite and > 0, got {v}")))
    }
}

fn non_negative(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(EngineError::invalid(format!("{name} must be finite and >= 0, got {v}")))
    }
}

impl Params {
    /// Rejects every out-of-range parameter with a message naming it.
    pub fn validate(&self) -> Result<()> {
        let s = &self.sph;
        positive("n_sph", s.n_sph)?;
        if !(s.h_alpha.is_finite() && (0.0..1.0).contains(&s.h_alpha)) {
            return Err(EngineError::invalid(format!("h_alpha must be in [0, 1), got {}", s.h_alpha)));
        }
        if !(s.h_growth_max.is_finite() && s.h_growth_max > 1.0) {
            return Err(EngineError::invalid(format!("h_growth_max must be finite and > 1, got {}", s.h_growth_max)));
        }
        if !(s.h_max > 0.0) {
            return Err(EngineError::invalid(format!("h_max must be > 0 (may be infinite), got {}", s.h_max)));
        }
        non_negative("alpha", s.alpha)?;
        non_negative("beta", s.beta)?;
        positive("eta2", s.eta2)?;
        let g = &self.gravity;
        positive("G", g.g)?;
        if !(g.theta.is_finite() && g.theta > 0.0 && g.theta < 1.0) {
            return Err(EngineError::invalid(format!("theta must be in (0, 1), got {}", g.theta)));
        }
        let t = &self.tree;
        if t.leaf_size == 0 || t.leaf_size > 1024 {
            return Err(EngineError::invalid(format!("leaf_size must be in 1..=1024, got {}", t.leaf_size)));
        }
        if t.group_size < t.leaf_size || t.group_size > 4096 {
            return Err(EngineError::invalid(format!(
                "group_size must be in leaf_size..=4096, got {} (leaf_size {})",
                t.group_size, t.leaf_size
            )));
        }
        let st = &self.step;
        if !(st.courant.is_finite() && st.courant > 0.0 && st.courant <= 1.0) {
            return Err(EngineError::invalid(format!("courant must be in (0, 1], got {}", st.courant)));
        }
        if !(st.accel.is_finite() && st.accel > 0.0 && st.accel <= 1.0) {
            return Err(EngineError::invalid(format!("accel must be in (0, 1], got {}", st.accel)));
        }
        if !(st.dt_max > 0.0) {
            return Err(EngineError::invalid(format!("dt_max must be > 0, got {}", st.dt_max)));
        }
        non_negative("dt_min", st.dt_min)?;
        if st.dt_max < st.dt_min {
            return Err(EngineError::invalid(format!("dt_max ({}) must not be below dt_min ({})", st.dt_max, st.dt_min)));
        }
        if !self.sph.hydro && !self.gravity.enabled && !st.dt_max.is_finite() {
            // nothing else limits the step: it would be infinite
            return Err(EngineError::invalid("dt_max must be finite when neither hydro nor gravity limits the step"));
        }
        if !(st.damping_time > 0.0) {
            return Err(EngineError::invalid(format!("damping_time must be > 0 (may be infinite), got {}", st.damping_time)));
        }
        Ok(())
    }
}
