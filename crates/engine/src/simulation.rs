//! The driver: one force evaluation (tree → neighbours → density → EOS → hydro forces
//! → gravity, one timer per phase) and the kick–drift–kick leapfrog with an adaptive
//! step (SPEC §4).

use crate::diagnostics::{self, Diagnostics};
use crate::eos::Eos;
use crate::error::{EngineError, Result};
use crate::gravity::{self, GravityStats};
use crate::neighbours::{self, NeighbourLists};
use crate::params::{GravityMethod, Params};
use crate::particles::{check_finite3, Fields, Particles, Vec3};
use crate::sph;
use crate::tree::{morton_order, Tree};
use rayon::prelude::*;
use std::time::Instant;

/// Wall-clock seconds spent in each phase, accumulated over force evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timers {
    pub tree: f64,
    pub neighbours: f64,
    pub density: f64,
    pub hydro: f64,
    pub gravity: f64,
    pub integrate: f64,
    pub evaluations: u64,
}

impl Timers {
    pub fn total(&self) -> f64 {
        self.tree + self.neighbours + self.density + self.hydro + self.gravity + self.integrate
    }
}

fn timed<T>(slot: &mut f64, f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let r = f();
    *slot += t0.elapsed().as_secs_f64();
    r
}

/// Computes every field of `Fields` for the particles as they are (h is not updated).
/// `vel_visc` is the velocity the viscosity sees (the predicted velocity mid-step).
/// Sorts the particles into tree order first.
pub fn evaluate(
    p: &mut Particles,
    vel_visc: Option<&mut Vec<Vec3>>,
    params: &Params,
    eos: &dyn Eos,
    f: &mut Fields,
    timers: &mut Timers,
) -> Result<GravityStats> {
    let n = p.len();
    let (tree, order) = timed(&mut timers.tree, || {
        let (order, keys) = morton_order(&p.pos);
        p.permute(&order);
        (Tree::build(p, &keys, params.tree.leaf_size, params.tree.group_size), order)
    });
    if f.rho.len() != n {
        *f = Fields::zeros(n);
    }
    let sp = &params.sph;
    let count_factor = sp.count.radius_factor();
    // The neighbour pass also sums the density (eq. 4) and the counts (eq. 5).
    let lists = timed(&mut timers.neighbours, || -> Result<NeighbourLists> {
        if sp.hydro {
            let (lists, dens) = neighbours::build(&tree, p, count_factor, neighbours::list_budget(n, sp.n_sph))?;
            f.rho = dens.rho;
            f.n_sph = dens.n_sph;
            f.n_2h = dens.n_2h;
            Ok(lists)
        } else {
            Ok(NeighbourLists { offsets: vec![0; n + 1], indices: vec![] })
        }
    })?;
    timed(&mut timers.density, || {
        if sp.hydro {
            sph::equation_of_state(eos, &f.rho, &mut f.pressure, &mut f.sound);
        }
    });
    timed(&mut timers.hydro, || {
        if sp.hydro {
            let v_sorted: Vec<Vec3>;
            let vel: &[Vec3] = match vel_visc {
                Some(v) => {
                    v_sorted = order.iter().map(|&i| v[i as usize]).collect();
                    *v = v_sorted;
                    v
                }
                None => &p.vel,
            };
            let inp = sph::ForceInputs {
                pos: &p.pos,
                vel,
                mass: &p.mass,
                h: &p.h,
                rho: &f.rho,
                pressure: &f.pressure,
                sound: &f.sound,
            };
            sph::forces(&inp, &lists, sp, &mut f.acc_hydro, &mut f.max_mu);
        } else {
            f.acc_hydro.iter_mut().for_each(|a| *a = [0.0; 3]);
            f.max_mu.iter_mut().for_each(|m| *m = 0.0);
        }
    });
    let stats = timed(&mut timers.gravity, || {
        let gp = &params.gravity;
        if !gp.enabled {
            f.acc_grav.iter_mut().for_each(|a| *a = [0.0; 3]);
            f.potential.iter_mut().for_each(|x| *x = 0.0);
            return GravityStats::default();
        }
        match gp.method {
            GravityMethod::Tree => gravity::tree::tree_gravity(&tree, p, gp.g, gp.theta, &mut f.acc_grav, &mut f.potential),
            GravityMethod::Direct => {
                gravity::direct::direct(&p.pos, &p.mass, &p.h, gp.g, &mut f.acc_grav, &mut f.potential);
                GravityStats { cells_per_particle: 0.0, particles_per_particle: (n - 1) as f64 }
            }
        }
    });
    timers.evaluations += 1;
    Ok(stats)
}

/// A running simulation: state, the last evaluation's fields, time and step size.
pub struct Simulation {
    pub particles: Particles,
    pub fields: Fields,
    pub params: Params,
    pub eos: Box<dyn Eos>,
    pub time: f64,
    /// The step the next `step()` takes (before clipping to a target time).
    pub dt: f64,
    pub steps: u64,
    pub timers: Timers,
    pub gravity_stats: GravityStats,
}

/// With hydro, every particle must be able to find its N_SPH neighbours (eq. 5): with fewer
/// particles, h would grow every step without bound.
fn check_enough_neighbours(n: usize, params: &Params) -> Result<()> {
    if params.sph.hydro && (n as f64) < params.sph.n_sph + 1.0 {
        return Err(EngineError::invalid(format!(
            "{n} particles cannot give a particle N_SPH = {} neighbours (eq. 5): give at least {} particles",
            params.sph.n_sph,
            params.sph.n_sph.ceil() as usize + 1
        )));
    }
    Ok(())
}

/// Everything needed to continue a run bit for bit (a checkpoint), in caller order.
#[derive(Clone, Debug)]
pub struct Checkpoint {
    pub particles: Particles,
    pub acc_hydro: Vec<Vec3>,
    pub acc_grav: Vec<Vec3>,
    pub n_sph: Vec<u32>,
    pub time: f64,
    pub dt: f64,
    pub steps: u64,
}

impl Simulation {
    /// Validates the input and performs the first force evaluation.
    pub fn new(particles: Particles, params: Params, eos: Box<dyn Eos>, time: f64) -> Result<Self> {
        params.validate()?;
        check_enough_neighbours(particles.len(), &params)?;
        if !time.is_finite() {
            return Err(EngineError::invalid(format!("start time must be finite, got {time}")));
        }
        let mut sim = Simulation {
            fields: Fields::zeros(particles.len()),
            particles,
            params,
            eos,
            time,
            dt: 0.0,
            steps: 0,
            timers: Timers::default(),
            gravity_stats: GravityStats::default(),
        };
        sim.evaluate(None)?;
        sim.dt = sim.next_dt()?;
        Ok(sim)
    }

    /// Restores a checkpoint: no force evaluation, so the next step is identical to the
    /// one the interrupted run would have taken.
    pub fn restore(c: Checkpoint, params: Params, eos: Box<dyn Eos>) -> Result<Self> {
        params.validate()?;
        let n = c.particles.len();
        check_enough_neighbours(n, &params)?;
        if c.acc_hydro.len() != n || c.acc_grav.len() != n || c.n_sph.len() != n {
            return Err(EngineError::invalid("checkpoint arrays have inconsistent lengths"));
        }
        check_finite3("checkpoint acc_hydro", &c.acc_hydro)?;
        check_finite3("checkpoint acc_grav", &c.acc_grav)?;
        if !(c.dt.is_finite() && c.dt > 0.0 && c.time.is_finite()) {
            return Err(EngineError::invalid(format!("checkpoint has invalid time {} or dt {}", c.time, c.dt)));
        }
        let mut fields = Fields::zeros(n);
        fields.acc_hydro = c.acc_hydro;
        fields.acc_grav = c.acc_grav;
        fields.n_sph = c.n_sph;
        let mut particles = c.particles;
        particles.id = (0..n as u32).collect();
        Ok(Simulation { particles, fields, params, eos, time: c.time, dt: c.dt, steps: c.steps, timers: Timers::default(), gravity_stats: GravityStats::default() })
    }

    /// The state needed by `restore`, in caller order.  Derived fields (ρ, P, …) are
    /// recomputed by the next step and are not part of it.
    pub fn checkpoint(&self) -> Checkpoint {
        let p = &self.particles;
        let particles = Particles {
            pos: p.to_caller_order(&p.pos),
            vel: p.to_caller_order(&p.vel),
            mass: p.to_caller_order(&p.mass),
            h: p.to_caller_order(&p.h),
            tag: p.to_caller_order(&p.tag),
            id: (0..p.len() as u32).collect(),
        };
        Checkpoint {
            particles,
            acc_hydro: p.to_caller_order(&self.fields.acc_hydro),
            acc_grav: p.to_caller_order(&self.fields.acc_grav),
            n_sph: p.to_caller_order(&self.fields.n_sph),
            time: self.time,
            dt: self.dt,
            steps: self.steps,
        }
    }

    fn evaluate(&mut self, vel_visc: Option<&mut Vec<Vec3>>) -> Result<()> {
        self.gravity_stats = evaluate(&mut self.particles, vel_visc, &self.params, self.eos.as_ref(), &mut self.fields, &mut self.timers)?;
        let f = &self.fields;
        let bad = (0..self.particles.len()).into_par_iter().find_first(|&i| {
            !(f.acc_hydro[i].iter().chain(f.acc_grav[i].iter()).all(|x| x.is_finite()) && f.potential[i].is_finite())
        });
        if let Some(i) = bad {
            return Err(EngineError::Breakdown(format!(
                "non-finite acceleration for particle {} at t = {} (rho = {}, h = {})",
                self.particles.id[i], self.time, f.rho[i], self.particles.h[i]
            )));
        }
        Ok(())
    }

    /// Total acceleration of particle i.
    #[inline]
    pub fn acceleration(&self, i: usize) -> Vec3 {
        let (a, b) = (self.fields.acc_hydro[i], self.fields.acc_grav[i]);
        [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
    }

    /// The adaptive step: min over particles of the Courant limit
    /// C h/(c + 0.6(α c + β max μ)) (Monaghan 1992) and the force limit C_a √(h/|a|).
    pub fn next_dt(&self) -> Result<f64> {
        let p = &self.particles;
        let f = &self.fields;
        let sp = &self.params.sph;
        let st = &self.params.step;
        let dt = (0..p.len())
            .into_par_iter()
            .map(|i| {
                let h = p.h[i];
                let mut dt = f64::INFINITY;
                if sp.hydro {
                    let c = f.sound[i];
                    let visc = if sp.viscosity { 0.6 * (sp.alpha * c + sp.beta * f.max_mu[i]) } else { 0.0 };
                    let speed = c + visc;
                    if speed > 0.0 {
                        dt = dt.min(st.courant * h / speed);
                    }
                }
                let a = self.acceleration(i);
                let amag = (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt();
                if amag > 0.0 {
                    dt = dt.min(st.accel * (h / amag).sqrt());
                }
                dt
            })
            .reduce(|| f64::INFINITY, f64::min)
            .min(st.dt_max);
        if !(dt >= st.dt_min) || !dt.is_finite() {
            return Err(EngineError::Breakdown(format!("time step collapsed to {dt} at t = {} (dt_min = {})", self.time, st.dt_min)));
        }
        Ok(dt)
    }

    /// One kick–drift–kick step of at most `dt_limit` (the step is clipped so that a
    /// target time is hit exactly).  h is updated by eq. 5 from the n_SPH of the last
    /// evaluation before the new evaluation (h^{n+1} from n_SPH^n).
    pub fn step(&mut self, dt_limit: f64) -> Result<()> {
        let dt = self.dt.min(dt_limit);
        if !(dt > 0.0) {
            return Err(EngineError::invalid(format!("step size must be > 0, got {dt}")));
        }
        if self.time + dt == self.time {
            // t would not move: advance_to would never reach its end time
            return Err(EngineError::Breakdown(format!("time step {dt} is below the resolution of t = {} (f64)", self.time)));
        }
        let t0 = Instant::now();
        let half = 0.5 * dt;
        // Relaxation only (damping_time = ∞ in physical runs leaves v untouched).
        let damp = self.params.step.damping_time;
        let damp_factor = if damp.is_finite() { (-half / damp).exp() } else { 1.0 };
        let mut v_pred: Vec<Vec3> = Vec::new();
        {
            let p = &mut self.particles;
            let f = &self.fields;
            let sp = &self.params.sph;
            let hydro = sp.hydro;
            v_pred.resize(p.len(), [0.0; 3]);
            p.vel
                .par_iter_mut()
                .zip(p.pos.par_iter_mut())
                .zip(p.h.par_iter_mut())
                .zip(v_pred.par_iter_mut())
                .enumerate()
                .for_each(|(i, (((v, x), h), vp))| {
                    let a = [f.acc_hydro[i][0] + f.acc_grav[i][0], f.acc_hydro[i][1] + f.acc_grav[i][1], f.acc_hydro[i][2] + f.acc_grav[i][2]];
                    for d in 0..3 {
                        v[d] += half * a[d];
                        if damp_factor != 1.0 {
                            v[d] *= damp_factor;
                        }
                        x[d] += dt * v[d];
                        vp[d] = v[d] + half * a[d];
                    }
                    if hydro {
                        *h = sph::updated_h(*h, f.n_sph[i], sp);
                    }
                });
        }
        self.timers.integrate += t0.elapsed().as_secs_f64();
        // Mid-run, lists past their budget are a state the run cannot continue from, not
        // bad input.  After any error here the state is half-stepped: do not continue or
        // checkpoint it (the run layer keeps its last checkpoint).
        self.evaluate(Some(&mut v_pred)).map_err(|e| match e {
            EngineError::InvalidInput(m) => EngineError::Breakdown(format!("{m} at t = {}", self.time)),
            e => e,
        })?;
        let t1 = Instant::now();
        {
            let f = &self.fields;
            self.particles.vel.par_iter_mut().enumerate().for_each(|(i, v)| {
                for d in 0..3 {
                    v[d] += half * (f.acc_hydro[i][d] + f.acc_grav[i][d]);
                    if damp_factor != 1.0 {
                        v[d] *= damp_factor;
                    }
                }
            });
        }
        self.time += dt;
        self.steps += 1;
        self.dt = self.next_dt()?;
        self.timers.integrate += t1.elapsed().as_secs_f64();
        Ok(())
    }

    /// One step towards `t_end`, clipped so that `t_end` is hit exactly (and the last
    /// two steps are split evenly rather than leaving a sliver).  Returns whether
    /// `t_end` has been reached.
    pub fn step_towards(&mut self, t_end: f64) -> Result<bool> {
        if self.time >= t_end {
            return Ok(true);
        }
        let remaining = t_end - self.time;
        let limit = if remaining < 2.0 * self.dt && remaining > self.dt { 0.5 * remaining } else { remaining };
        let last = self.dt >= remaining;
        self.step(limit)?;
        if last {
            self.time = t_end; // exactly, not t + (t_end − t) rounded
        }
        Ok(self.time >= t_end)
    }

    /// Steps until `t_end`; `on_step` is called after every step and may return false
    /// to stop early (then `Err(Interrupted)` is returned, with a consistent state).
    pub fn advance_to(&mut self, t_end: f64, mut on_step: impl FnMut(&Simulation) -> bool) -> Result<()> {
        if !t_end.is_finite() {
            return Err(EngineError::invalid(format!("end time must be finite, got {t_end}")));
        }
        while self.time < t_end {
            self.step_towards(t_end)?;
            if !on_step(self) {
                return Err(EngineError::Interrupted);
            }
        }
        Ok(())
    }

    pub fn diagnostics(&self) -> Diagnostics {
        diagnostics::compute(&self.particles, &self.fields, self.eos.as_ref(), self.params.sph.hydro, self.params.gravity.enabled)
    }
}

/// Pressure + viscosity accelerations of a snapshot whose density, pressure and sound
/// speed are given (e.g. read from another code's output), in caller order.  The
/// analysis uses it for eq. 17; h is not updated and no EOS is needed.
pub fn hydro_accelerations(
    particles: &Particles,
    rho: &[f64],
    pressure: &[f64],
    sound: &[f64],
    params: &Params,
) -> Result<Vec<Vec3>> {
    snapshot_hydro(particles, rho, pressure, sound, params).map(|(acc, _)| acc)
}

/// Pressure + viscosity accelerations and the scalar eq. 17 sum (`sph::pressure_contact`)
/// of a snapshot with given density, pressure and sound speed, both in caller order.
pub fn snapshot_hydro(
    particles: &Particles,
    rho: &[f64],
    pressure: &[f64],
    sound: &[f64],
    params: &Params,
) -> Result<(Vec<Vec3>, Vec<f64>)> {
    params.validate()?;
    let n = particles.len();
    for (name, v) in [("densities", rho), ("pressures", pressure), ("sound speeds", sound)] {
        if v.len() != n {
            return Err(EngineError::invalid(format!("{name} has length {}, positions has {n}", v.len())));
        }
        if let Some(i) = v.iter().position(|x| !x.is_finite()) {
            return Err(EngineError::invalid(format!("{name}[{i}] is not finite")));
        }
    }
    if let Some(i) = rho.iter().position(|&x| x <= 0.0) {
        return Err(EngineError::invalid(format!("densities[{i}] must be > 0, got {}", rho[i])));
    }
    // (a negative pressure is allowed: tension in other codes' equations of state)
    if let Some(i) = sound.iter().position(|&x| x < 0.0) {
        return Err(EngineError::invalid(format!("sound speeds[{i}] must be >= 0, got {}", sound[i])));
    }
    let mut p = particles.clone();
    let (order, keys) = morton_order(&p.pos);
    p.permute(&order);
    let tree = Tree::build(&p, &keys, params.tree.leaf_size, params.tree.group_size);
    let count_factor = params.sph.count.radius_factor();
    let (lists, _) = neighbours::build(&tree, &p, count_factor, neighbours::list_budget(n, params.sph.n_sph))?;
    // p.id maps a sorted position to the caller's index.
    let by_id = |v: &[f64]| -> Vec<f64> { p.id.iter().map(|&i| v[i as usize]).collect() };
    let (rho_s, p_s, c_s) = (by_id(rho), by_id(pressure), by_id(sound));
    let inp = sph::ForceInputs { pos: &p.pos, vel: &p.vel, mass: &p.mass, h: &p.h, rho: &rho_s, pressure: &p_s, sound: &c_s };
    let mut acc = vec![[0.0; 3]; n];
    let mut max_mu = vec![0.0; n];
    sph::forces(&inp, &lists, &params.sph, &mut acc, &mut max_mu);
    let mut contact = vec![0.0; n];
    sph::pressure_contact(&inp, &lists, &params.sph, &mut contact);
    Ok((p.to_caller_order(&acc), p.to_caller_order(&contact)))
}
