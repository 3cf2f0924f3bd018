//! Deterministic particle sets for tests and benchmarks (no external RNG crate).

use crate::particles::{Particles, Vec3};

/// SplitMix64: tiny, fast, good enough for placing test particles reproducibly.
#[derive(Clone, Debug)]
pub struct Rng(u64);

impl Rng {
    pub fn new(seed: u64) -> Self {
        Rng(seed.wrapping_add(0x9E37_79B9_7F4A_7C15))
    }
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    /// Uniform in [0, 1).
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
    /// Standard normal (Box–Muller).
    pub fn normal(&mut self) -> f64 {
        let u = self.uniform().max(1e-300);
        let v = self.uniform();
        (-2.0 * u.ln()).sqrt() * (2.0 * std::f64::consts::PI * v).cos()
    }
    /// Uniform point in the unit ball.
    pub fn in_ball(&mut self) -> Vec3 {
        loop {
            let p = [2.0 * self.uniform() - 1.0, 2.0 * self.uniform() - 1.0, 2.0 * self.uniform() - 1.0];
            if p[0] * p[0] + p[1] * p[1] + p[2] * p[2] <= 1.0 {
                return p;
            }
        }
    }
}

/// Smoothing length that puts about `n_within` particles inside radius `factor·h` for
/// `n` particles spread uniformly over a ball of radius `radius`.
pub fn uniform_h(n: usize, radius: f64, n_within: f64, factor: f64) -> f64 {
    radius * (n_within / n as f64).cbrt() / factor
}

/// `n` equal-mass particles (total mass `mass`) uniformly in a ball, at rest.
pub fn uniform_ball(n: usize, radius: f64, mass: f64, centre: Vec3, h: f64, tag: i32, seed: u64) -> Particles {
    let mut rng = Rng::new(seed);
    let pos = (0..n)
        .map(|_| {
            let p = rng.in_ball();
            [centre[0] + radius * p[0], centre[1] + radius * p[1], centre[2] + radius * p[2]]
        })
        .collect();
    Particles::new(pos, vec![[0.0; 3]; n], vec![mass / n as f64; n], vec![h; n], vec![tag; n]).expect("valid sample")
}

/// Concatenates particle sets (ids renumbered in order).
pub fn concat(parts: &[Particles]) -> Particles {
    let mut pos = Vec::new();
    let mut vel = Vec::new();
    let mut mass = Vec::new();
    let mut h = Vec::new();
    let mut tag = Vec::new();
    for p in parts {
        pos.extend_from_slice(&p.pos);
        vel.extend_from_slice(&p.vel);
        mass.extend_from_slice(&p.mass);
        h.extend_from_slice(&p.h);
        tag.extend_from_slice(&p.tag);
    }
    Particles::new(pos, vel, mass, h, tag).expect("valid sample")
}

/// The benchmark configuration of the engine issue: a 1.0-mass ball of radius 1 and a
/// 0.06-mass ball of radius 0.4949 (particle ratio 20 : 1.2) 1.6 apart, with h set for
/// `n_within` neighbours inside `factor·h`.
pub fn two_spheres(n: usize, n_within: f64, factor: f64, seed: u64) -> Particles {
    let n_i = ((n as f64) * 1.2 / 21.2).round() as usize;
    let n_t = n - n_i;
    let r_i = 0.06f64.powf(0.25);
    let t = uniform_ball(n_t, 1.0, 1.0, [0.0; 3], uniform_h(n_t, 1.0, n_within, factor), 0, seed);
    let i = uniform_ball(n_i, r_i, 0.06, [1.6, 0.3, 0.0], uniform_h(n_i, r_i, n_within, factor), 1, seed + 1);
    concat(&[t, i])
}

/// Random points in a few Gaussian clumps plus a uniform background, with h varying
/// over two decades: a hard case for neighbour searches.
pub fn clustered_particles(n: usize, seed: u64) -> Particles {
    let mut rng = Rng::new(seed);
    let centres: Vec<Vec3> = (0..5).map(|_| [rng.uniform() * 4.0, rng.uniform() * 4.0, rng.uniform() * 4.0]).collect();
    let mut pos = Vec::with_capacity(n);
    let mut h = Vec::with_capacity(n);
    for i in 0..n {
        if i % 5 == 4 {
            pos.push([rng.uniform() * 4.0, rng.uniform() * 4.0, rng.uniform() * 4.0]);
            h.push(0.3 + 0.3 * rng.uniform());
        } else {
            let c = centres[i % 5];
            let s = 0.05 + 0.1 * (i % 3) as f64;
            pos.push([c[0] + s * rng.normal(), c[1] + s * rng.normal(), c[2] + s * rng.normal()]);
            h.push(0.005 + 0.05 * rng.uniform());
        }
    }
    let vel = (0..n).map(|_| [rng.normal(), rng.normal(), rng.normal()]).collect();
    Particles::new(pos, vel, vec![1.0 / n as f64; n], h, vec![0; n]).expect("valid sample")
}
