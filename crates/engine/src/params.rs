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
    /// Largest number of hydro steps per evaluation of the far field of gravity (the
    /// multiple-time-step scheme of `simulation`); 1 evaluates all of gravity every step.
    pub far_ratio: usize,
    /// Largest rms change of the far-field acceleration between two of its evaluations, as a
    /// fraction of its rms: the step controller's bound.
    pub far_tolerance: f64,
}

impl Default for GravityParams {
    fn default() -> Self {
        Self { enabled: true, g: 1.0, method: GravityMethod::Tree, theta: 0.5, far_ratio: 16, far_tolerance: 0.01 }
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
    /// Courant factor C in dt ≤ C h / (c + 0.6(α c + β max μ)) (Monaghan 1992).  0.6: the largest
    /// factor that leaves the Table 2 census in place at 21,200 particles (docs/engine.md).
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
        Self { courant: 0.6, accel: 0.3, dt_max: f64::INFINITY, dt_min: 1e-12, damping_time: f64::INFINITY }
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
        if g.far_ratio == 0 || g.far_ratio > 1024 {
            return Err(EngineError::invalid(format!("far_ratio must be in 1..=1024, got {}", g.far_ratio)));
        }
        if !(g.far_tolerance.is_finite() && g.far_tolerance > 0.0 && g.far_tolerance < 1.0) {
            return Err(EngineError::invalid(format!("far_tolerance must be in (0, 1), got {}", g.far_tolerance)));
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

/// A parameter's value, as the schema reads and writes it.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Number(f64),
    Flag(bool),
    Count(usize),
    Choice(String),
}

/// The kind of value a parameter takes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Number,
    Flag,
    Count,
    /// one of the listed names
    Choice(&'static [&'static str]),
}

/// One parameter: its name (the binding's keyword), kind, meaning, and how to read it
/// from and write it into `Params`.
pub struct Spec {
    pub name: &'static str,
    pub kind: Kind,
    pub doc: &'static str,
    pub get: fn(&Params) -> Value,
    pub set: fn(&mut Params, &Value),
}

macro_rules! specs {
    ($( $name:literal, $kind:ident, $($field:ident).+, $doc:literal; )*) => {
        &[ $( Spec {
            name: $name,
            kind: Kind::$kind,
            doc: $doc,
            get: |p| Value::$kind(p.$($field).+),
            set: |p, v| if let Value::$kind(x) = v { p.$($field).+ = *x },
        }, )* ]
    };
}

const NUMBERS_AND_FLAGS: &[Spec] = specs! {
    "hydro", Flag, sph.hydro, "pressure + viscosity forces";
    "n_sph", Number, sph.n_sph, "N_SPH of eq. 5";
    "h_alpha", Number, sph.h_alpha, "h_α of eq. 5";
    "h_growth_max", Number, sph.h_growth_max, "largest growth factor of h per step";
    "h_max", Number, sph.h_max, "cap on h (length units)";
    "viscosity", Flag, sph.viscosity, "Monaghan viscosity (eqs. 9–13)";
    "alpha", Number, sph.alpha, "viscosity coefficient α";
    "beta", Number, sph.beta, "viscosity coefficient β";
    "eta2", Number, sph.eta2, "the 0.01 h² of eq. 10";
    "gravity", Flag, gravity.enabled, "self-gravity";
    "G", Number, gravity.g, "gravitational constant";
    "theta", Number, gravity.theta, "opening angle of the tree";
    "far_ratio", Count, gravity.far_ratio, "largest number of hydro steps per far-field gravity step (1: gravity every step)";
    "far_tolerance", Number, gravity.far_tolerance, "largest rms change of the far field between its evaluations, over its rms";
    "leaf_size", Count, tree.leaf_size, "particles per tree leaf";
    "group_size", Count, tree.group_size, "particles per interaction group";
    "courant", Number, step.courant, "Courant factor C of the time step";
    "accel", Number, step.accel, "factor C_a of the √(h/|a|) time step";
    "dt_max", Number, step.dt_max, "largest step";
    "dt_min", Number, step.dt_min, "a smaller step is a breakdown (error)";
    "damping_time", Number, step.damping_time, "velocity damping time τ (relaxation only)";
};

const CHOICES: &[Spec] = &[
    Spec {
        name: "count",
        kind: Kind::Choice(&["h", "2h"]),
        doc: "n_SPH counted within h (the paper's words) or within 2h",
        get: |p| Value::Choice(match p.sph.count {
            NeighbourCount::WithinH => "h".into(),
            NeighbourCount::Within2H => "2h".into(),
        }),
        set: |p, v| if let Value::Choice(c) = v {
            p.sph.count = if *c == "h" { NeighbourCount::WithinH } else { NeighbourCount::Within2H }
        },
    },
    Spec {
        name: "gravity_method",
        kind: Kind::Choice(&["tree", "direct"]),
        doc: "tree (Barnes–Hut, quadrupoles) or direct summation",
        get: |p| Value::Choice(match p.gravity.method {
            GravityMethod::Tree => "tree".into(),
            GravityMethod::Direct => "direct".into(),
        }),
        set: |p, v| if let Value::Choice(c) = v {
            p.gravity.method = if *c == "tree" { GravityMethod::Tree } else { GravityMethod::Direct }
        },
    },
];

/// The options of a choice as a message lists them: 'a', 'b' or 'c'.
pub fn choice_text(options: &[&str]) -> String {
    let quoted: Vec<String> = options.iter().map(|o| format!("'{o}'")).collect();
    match quoted.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} or {last}", rest.join(", ")),
        _ => quoted.join(""),
    }
}

/// Every parameter of `Params`, declared once: the Python binding parses its keywords and
/// builds its documentation from this list.
pub fn schema() -> impl Iterator<Item = &'static Spec> {
    NUMBERS_AND_FLAGS.iter().chain(CHOICES.iter())
}

impl Params {
    /// Sets the parameter `name` (a `schema()` name); the value's kind must match, and a
    /// choice must be one of the listed names.
    pub fn set(&mut self, name: &str, value: Value) -> Result<()> {
        let spec = schema().find(|s| s.name == name).ok_or_else(|| {
            let known: Vec<&str> = schema().map(|s| s.name).collect();
            EngineError::invalid(format!("unknown parameter '{name}' (known: {})", known.join(", ")))
        })?;
        let value = match (spec.kind, value) {
            (Kind::Number, Value::Number(x)) => Value::Number(x),
            (Kind::Flag, Value::Flag(x)) => Value::Flag(x),
            (Kind::Count, Value::Count(x)) => Value::Count(x),
            (Kind::Choice(options), Value::Choice(c)) if options.contains(&c.as_str()) => Value::Choice(c),
            (Kind::Choice(options), Value::Choice(c)) => {
                return Err(EngineError::invalid(format!("parameter '{name}' must be {}, got '{c}'", choice_text(options))))
            }
            (kind, v) => return Err(EngineError::invalid(format!("parameter '{name}' takes a {kind:?}, got {v:?}"))),
        };
        (spec.set)(self, &value);
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field the schema names reads back what was set, and names are unique.
    #[test]
    fn schema_round_trips() {
        let mut names = std::collections::HashSet::new();
        for spec in schema() {
            assert!(names.insert(spec.name), "duplicate parameter {}", spec.name);
            let mut p = Params::default();
            let v = match spec.kind {
                Kind::Number => Value::Number(0.123),
                Kind::Flag => Value::Flag(!matches!((spec.get)(&p), Value::Flag(true))),
                Kind::Count => Value::Count(7),
                Kind::Choice(o) => Value::Choice(o[o.len() - 1].into()),
            };
            p.set(spec.name, v.clone()).unwrap();
            assert_eq!((spec.get)(&p), v, "{}", spec.name);
            assert_ne!(p, Params::default(), "{} did not change Params", spec.name);
        }
        assert!(Params::default().set("nope", Value::Flag(true)).is_err());
        assert!(Params::default().set("count", Value::Choice("3h".into())).is_err());
        assert!(Params::default().set("theta", Value::Flag(true)).is_err());
    }
}
