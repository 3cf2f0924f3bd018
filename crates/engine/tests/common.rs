//! Shared helpers of the engine's integration tests.
#![allow(dead_code)]

use protoimpact_engine::sample::{self, Rng};
use protoimpact_engine::{Checkpoint, Diagnostics, Material, NeighbourCount, Params, Particles, Polytrope, Simulation, Vec3};
use std::path::PathBuf;

/// P = (γ − 1) ρ u, c = √(γ (γ − 1) u): the ideal gas of the tests (made here, independent of
/// the library's materials).
pub struct Gas(pub f64);

impl Material for Gas {
    fn id(&self) -> u32 {
        0
    }
    fn pressure_and_sound_speed(&self, rho: f64, u: f64) -> (f64, f64) {
        ((self.0 - 1.0) * rho * u, (self.0 * (self.0 - 1.0) * u).sqrt())
    }
    fn cold_energy(&self, _rho: f64) -> f64 {
        0.0
    }
    fn temperature(&self, _rho: f64, _u: f64) -> f64 {
        f64::NAN
    }
    fn name(&self) -> String {
        format!("ideal gas (γ = {})", self.0)
    }
}

/// An n = 1 (γ = 2) polytrope of mass 1 and radius 1 (G = 1): ρ ∝ sin ξ / ξ with
/// ξ = π r, so the enclosed mass fraction is (sin ξ − ξ cos ξ)/π.  Particles are
/// drawn uniformly in mass and mapped to radius by inverting that fraction; h gives
/// ≈ `n_within` neighbours inside h.  K = 2/π makes the radius 1 (R = π √(K/2πG)).
pub const N1_K: f64 = 2.0 / std::f64::consts::PI;

/// The same polytrope from a cubic lattice stretched radially to the n = 1 profile
/// (equal masses; a quiet start, close to static).  About `n` particles.
pub fn n1_polytrope_lattice(n: usize, n_within: f64) -> Particles {
    let pi = std::f64::consts::PI;
    stretched_lattice_ball(
        n,
        |ru| mass_fraction_to_xi(ru * ru * ru) / pi,
        |r| {
            let xi = pi * r;
            let rho = if xi > 1e-6 { (pi / 4.0) * xi.sin() / xi } else { pi / 4.0 };
            rho.max(0.05)
        },
        n_within,
        1.0,
    )
}

/// About `n` equal-mass particles (total mass 1) of a unit-ball cubic lattice (offset by half a
/// spacing, so that no particle sits at the centre), each moved radially from r_u to
/// `radius(r_u)`: the map r_u³ = M(r) makes the enclosed mass M(r).  h puts `n_within`
/// neighbours within `factor`·h of a particle at `density(r)`.  At rest.
pub fn stretched_lattice_ball(n: usize, radius: impl Fn(f64) -> f64, density: impl Fn(f64) -> f64, n_within: f64, factor: f64) -> Particles {
    let pi = std::f64::consts::PI;
    let spacing = (4.0 * pi / 3.0 / n as f64).cbrt();
    let k = (1.0 / spacing).ceil() as i64 + 1;
    let mut unit = Vec::new();
    for i in -k..=k {
        for j in -k..=k {
            for l in -k..=k {
                let p = [(i as f64 + 0.5) * spacing, (j as f64 + 0.5) * spacing, (l as f64 + 0.5) * spacing];
                let r2 = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
                if r2 < 1.0 {
                    unit.push(p);
                }
            }
        }
    }
    let m = 1.0 / unit.len() as f64;
    let mut pos = Vec::with_capacity(unit.len());
    let mut h = Vec::with_capacity(unit.len());
    for p in &unit {
        let ru = norm(p);
        let r = radius(ru);
        let s = if ru > 0.0 { r / ru } else { 0.0 };
        pos.push([p[0] * s, p[1] * s, p[2] * s]);
        h.push((3.0 * n_within * m / (4.0 * pi * density(r))).cbrt() / factor);
    }
    let n = pos.len();
    Particles::new(pos, vec![[0.0; 3]; n], vec![m; n], h, vec![0; n]).unwrap()
}

/// ξ ∈ [0, π] with enclosed mass fraction (sin ξ − ξ cos ξ)/π = u.
fn mass_fraction_to_xi(u: f64) -> f64 {
    let pi = std::f64::consts::PI;
    let (mut lo, mut hi) = (0.0f64, pi);
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if (mid.sin() - mid * mid.cos()) / pi < u {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    0.5 * (lo + hi)
}

pub fn n1_polytrope(n: usize, n_within: f64, seed: u64) -> Particles {
    let pi = std::f64::consts::PI;
    let mut rng = Rng::new(seed);
    let mut pos = Vec::with_capacity(n);
    let mut h = Vec::with_capacity(n);
    let m = 1.0 / n as f64;
    for _ in 0..n {
        let xi = mass_fraction_to_xi(rng.uniform());
        let r = xi / pi;
        let dir = loop {
            let d = [rng.normal(), rng.normal(), rng.normal()];
            let l = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
            if l > 1e-9 {
                break [d[0] / l, d[1] / l, d[2] / l];
            }
        };
        pos.push([r * dir[0], r * dir[1], r * dir[2]]);
        let rho = if xi > 1e-6 { (pi / 4.0) * xi.sin() / xi } else { pi / 4.0 };
        let rho = rho.max(0.05);
        h.push((3.0 * n_within * m / (4.0 * pi * rho)).cbrt());
    }
    Particles::new(pos, vec![[0.0; 3]; n], vec![m; n], h, vec![0; n]).unwrap()
}

pub fn norm(v: &Vec3) -> f64 {
    (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt()
}

pub fn sub(a: &Vec3, b: &Vec3) -> Vec3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

/// A uniform ball of radius 1 and mass 1 on a cubic lattice of `spacing`, at rest, h giving
/// `n_within_2h` neighbours within 2h: a quiet start for analytic velocity fields.
pub fn lattice_ball(spacing: f64, n_within_2h: f64) -> Particles {
    let k = (1.0 / spacing) as i64 + 1;
    let mut pos = Vec::new();
    for i in -k..=k {
        for j in -k..=k {
            for l in -k..=k {
                let x = [i as f64 * spacing, j as f64 * spacing, l as f64 * spacing];
                if norm(&x) < 1.0 {
                    pos.push(x);
                }
            }
        }
    }
    let n = pos.len();
    let h = spacing * (3.0 * n_within_2h / (4.0 * std::f64::consts::PI)).cbrt() / 2.0;
    Particles::new(pos, vec![[0.0; 3]; n], vec![1.0 / n as f64; n], vec![h; n], vec![0; n]).unwrap()
}

/// The command line of the validation examples, `[N] [out_dir]` (`default_n`, "."), with the
/// environment's PI_COURANT, the Courant factor, set into `params` (convergence checks).
pub fn example_args(default_n: usize, params: &mut Params) -> (usize, PathBuf) {
    let args: Vec<String> = std::env::args().collect();
    let n = args.get(1).map(|s| s.parse().expect("N: a number of particles")).unwrap_or(default_n);
    if let Some(c) = std::env::var("PI_COURANT").ok().and_then(|v| v.parse().ok()) {
        params.step.courant = c;
    }
    let out = PathBuf::from(args.get(2).cloned().unwrap_or_else(|| ".".into()));
    std::fs::create_dir_all(&out).expect("the output folder");
    (n, out)
}

/// Two touching spheres of `n` particles with random thermal velocities (σ = 0.3) and the
/// impactor (tag 1) sent into the target at 2 along −x, so that the viscosity acts: the
/// collision of the momentum-conservation tests.
pub fn colliding_spheres(n: usize) -> Particles {
    let mut parts = sample::two_spheres(n, 32.0, 1.0, 4);
    let mut rng = Rng::new(8);
    for v in parts.vel.iter_mut() {
        *v = [0.3 * rng.normal(), 0.3 * rng.normal(), 0.3 * rng.normal()];
    }
    for i in 0..parts.len() {
        if parts.tag[i] == 1 {
            parts.vel[i][0] -= 2.0;
        }
    }
    parts
}

/// The scales the momentum drifts are measured against: Σ m|v| and Σ m|x||v| of `sim` now.
pub fn momentum_scales(sim: &Simulation) -> (f64, f64) {
    let p = &sim.particles;
    let scale_p = (0..p.len()).map(|i| p.mass[i] * norm(&p.vel[i])).sum();
    let scale_l = (0..p.len()).map(|i| p.mass[i] * norm(&p.pos[i]) * norm(&p.vel[i])).sum();
    (scale_p, scale_l)
}

/// Total linear and angular momentum of `d` equal to those of `d0` within `tol` of `scales`
/// (from [`momentum_scales`]), axis by axis.
pub fn assert_momentum_kept(d0: &Diagnostics, d: &Diagnostics, scales: (f64, f64), tol: f64) {
    for a in 0..3 {
        let dp = (d.momentum[a] - d0.momentum[a]).abs() / scales.0;
        let dl = (d.angular_momentum[a] - d0.angular_momentum[a]).abs() / scales.1;
        println!("axis {a}: |dP|/sum m|v| = {dp:.2e}, |dL|/sum m|x||v| = {dl:.2e}");
        assert!(dp < tol, "linear momentum drift {dp:.2e} on axis {a}");
        assert!(dl < tol, "angular momentum drift {dl:.2e} on axis {a}");
    }
}

/// An n = 1 polytrope of 2,000 particles (common.rs; unit mass and radius) and one of a tenth
/// of its mass (200 particles of the same mass; n = 1 bodies of one K have one radius), calmed
/// by a damped run while 8 apart, then set 2.6 apart (a gap of 0.6), the small one approaching
/// at 1.2 (about the mutual escape speed, √(2·1.1/2) ≈ 1.05): the state both runs start from.
pub fn encounter() -> Checkpoint {
    let target = n1_polytrope_lattice(2000, 4.0); // 4 within h: 32 within 2h
    let mut impactor = n1_polytrope_lattice(200, 4.0);
    let scale = 0.1 * impactor.len() as f64 / target.len() as f64; // equal particle masses
    impactor.mass.iter_mut().for_each(|m| *m *= scale);
    impactor.h.iter_mut().for_each(|h| *h /= scale.cbrt());
    impactor.tag.iter_mut().for_each(|t| *t = 1);
    impactor.pos.iter_mut().for_each(|x| x[0] += 8.0);
    let parts = sample::concat(&[target, impactor]);
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H;
    params.step.damping_time = 0.2;
    let eos = Polytrope::new(N1_K, 2.0).unwrap();
    let mut sim = Simulation::new(parts, params, Box::new(eos), 0.0).unwrap();
    sim.advance_to(8.0, |_| true).unwrap();
    let mut state = sim.checkpoint();
    let (m_t, m_all): (f64, f64) = (
        (0..state.particles.len()).filter(|&i| state.particles.tag[i] == 0).map(|i| state.particles.mass[i]).sum(),
        state.particles.mass.iter().sum(),
    );
    // centre of mass at rest: the target moves at −1.2 m_i/M, the impactor at +1.2 m_t/M … towards −x
    for i in 0..state.particles.len() {
        let (shift, v) = if state.particles.tag[i] == 0 { (0.0, 1.2 * (m_all - m_t) / m_all) } else { (-5.4, -1.2 * m_t / m_all) };
        state.particles.pos[i][0] += shift;
        state.particles.vel[i] = [v, 0.0, 0.0];
    }
    // a new start: the first gravity step is one hydro step (as in Simulation::new), not the
    // long one the damped run had planned for its quiet bodies
    state.dt_far = state.dt;
    state
}
