//! The force evaluation (SPEC §4), in the order of its phases, one timer each (`Timers`):
//! Morton sort and tree → neighbour lists with the density (eq. 4) and the n_SPH count
//! (eq. 5) → EOS (eqs. 2, 14) → pressure and viscosity forces (eqs. 6, 9–13) with the near
//! field of gravity (eq. 15, `gravity` module notes) → far field of gravity (the tree).
//!
//! `evaluate` runs them once on a particle set as it is; the driver (`simulation`) runs them
//! every hydro step, the far field every gravity step (`simulation::stepping`), in buffers
//! kept from one step to the next (`Workspace`).  `snapshot_hydro` evaluates the hydro
//! forces and eq. 17's contact sum (`contact`) of a given state — another code's snapshot,
//! with its density, pressure and sound speed — without stepping it.

use crate::balsara;
use crate::contact;
use crate::eos::Materials;
use crate::error::{EngineError, Result};
use crate::gravity::{self, GravityStats, Part, Softening};
use crate::lasting::LastingLists;
use crate::neighbours::{self, NeighbourLists};
use crate::params::{GravityMethod, Params};
use crate::particles::{permute_vec, Fields, Particles, PermuteScratch, Vec3};
use crate::sph::{self, ForceScratch, Row};
use crate::tree::{morton_order, morton_order_into, MortonScratch, Tree};
use rayon::prelude::*;
use std::time::Instant;

/// Wall-clock seconds spent in each phase, accumulated over evaluations.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timers {
    /// Morton sort, permutation and tree build.
    pub tree: f64,
    /// Neighbour search with the fused density and n_SPH sums (eqs. 4, 5).
    pub neighbours: f64,
    /// Equation of state (eqs. 2, 14).
    pub eos: f64,
    /// Pressure and viscosity forces with the near field of gravity (eqs. 6, 9–13, 15).
    pub hydro: f64,
    /// Far field of gravity (tree).
    pub gravity: f64,
    /// Kicks, drifts, h update (eq. 5) and the time-step criteria.
    pub integrate: f64,
    /// Hydro evaluations (one per hydro step).
    pub evaluations: u64,
    /// Far-field gravity evaluations (one per gravity step).
    pub gravity_evaluations: u64,
}

impl Timers {
    pub fn total(&self) -> f64 {
        self.tree + self.neighbours + self.eos + self.hydro + self.gravity + self.integrate
    }
}

pub(crate) fn timed<T>(slot: &mut f64, f: impl FnOnce() -> T) -> T {
    let t0 = Instant::now();
    let r = f();
    *slot += t0.elapsed().as_secs_f64();
    r
}

/// The buffers of the evaluations, kept from one step to the next.
#[derive(Default)]
pub(crate) struct Workspace {
    morton: MortonScratch,
    permute: PermuteScratch,
    pub(crate) tree: Tree,
    pub(crate) lists: NeighbourLists,
    /// the superset the lists are filtered from while they last (`lasting`)
    pub(crate) lasting: LastingLists,
    /// the particles' rows of the force pass (`sph::Row`)
    rows: Vec<Row>,
    forces: ForceScratch,
    /// the velocity the viscosity sees: the predicted velocity at the end of a hydro step
    pub(crate) v_pred: Vec<Vec3>,
    /// the internal energy the EOS sees: the predicted u at the end of a hydro step (SPEC §10)
    pub(crate) u_pred: Vec<f64>,
    /// the far field and potential of the evaluation in progress, until they replace the
    /// last ones in `Fields`
    pub(crate) far: Vec<Vec3>,
    pub(crate) potential: Vec<f64>,
}

/// Whether the hydro pass sums the near part of gravity over its neighbour lists: with hydro
/// and the paper's softening by h_jk (a fixed ε reaches beyond the lists: `gravity::Softening`).
fn near_in_hydro(params: &Params) -> bool {
    params.sph.hydro && params.gravity.enabled && Softening::of(&params.gravity) == Softening::Smoothing
}

/// Which part of the softened force the tree sums: the far part when the hydro pass adds
/// the near part, else the whole.
fn far_part(params: &Params) -> Part {
    if near_in_hydro(params) {
        Part::Far
    } else {
        Part::Whole
    }
}

/// Sorts `p` into Morton order, carrying the arrays `carry` and `carry_f64` along, and rebuilds
/// the tree.
pub(crate) fn sort_and_build(p: &mut Particles, carry: &mut [&mut Vec<Vec3>], carry_f64: &mut [&mut Vec<f64>], params: &Params, ws: &mut Workspace) {
    morton_order_into(&p.pos, &mut ws.morton);
    p.permute_with(&ws.morton.order, &mut ws.permute);
    for v in carry.iter_mut() {
        if v.len() == p.len() {
            permute_vec(v, &ws.morton.order, &mut ws.permute.vec3);
        }
    }
    for v in carry_f64.iter_mut() {
        if v.len() == p.len() {
            permute_vec(v, &ws.morton.order, &mut ws.permute.f64);
        }
    }
    ws.tree.rebuild(p, &ws.morton.keys, params.tree.leaf_size, params.tree.group_size);
}

/// How an evaluation finds its neighbour lists.
#[derive(Clone, Copy, PartialEq)]
pub(crate) enum Lists {
    /// A search of the tree in `ws`.
    Search,
    /// From the superset of `ws.lasting` (`lasting`: searched on the tree in `ws` after a sort,
    /// or filtered from on the refitted tree).
    Lasting,
}

/// Neighbours with the density, EOS, and the hydro forces with the near field of gravity —
/// and with a material that has one, the energy equation's du/dt (SPEC §10) — on the tree in
/// `ws`.  `vel_visc`: the velocities the viscosity sees; `u_eos`: the internal energies the EOS
/// sees (both predicted to the evaluation's time in a step).
#[allow(clippy::too_many_arguments)]
pub(crate) fn hydro_pass(p: &Particles, vel_visc: &[Vec3], u_eos: &[f64], params: &Params, materials: &Materials, f: &mut Fields, ws: &mut Workspace, how: Lists, timers: &mut Timers) -> Result<()> {
    let sp = &params.sph;
    if !sp.hydro {
        ws.lists.clear();
        f.acc_hydro.iter_mut().chain(f.acc_near.iter_mut()).for_each(|a| *a = [0.0; 3]);
        f.max_mu.iter_mut().chain(f.du_dt.iter_mut()).for_each(|m| *m = 0.0);
        return Ok(());
    }
    timed(&mut timers.neighbours, || {
        let budget = neighbours::list_budget(p.len(), sp.n_sph);
        let cf = sp.count.radius_factor();
        match how {
            Lists::Search => neighbours::build(&ws.tree, p, cf, budget, &mut ws.lists, &mut f.rho, &mut f.n_sph, &mut f.n_2h),
            Lists::Lasting => ws.lasting.build(&ws.tree, p, cf, budget, &mut ws.lists, &mut f.rho, &mut f.n_sph, &mut f.n_2h),
        }
    })?;
    timed(&mut timers.eos, || sph::equation_of_state(materials, &f.rho, u_eos, &p.material, &mut f.pressure, &mut f.sound));
    let energy = !materials.all_barotropic();
    timed(&mut timers.hydro, || {
        let inp = sph::ForceInputs { pos: &p.pos, vel: vel_visc, mass: &p.mass, h: &p.h, rho: &f.rho, pressure: &f.pressure, sound: &f.sound };
        let near_grav_const = near_in_hydro(params).then_some(params.gravity.gravitational_constant);
        balsara::fill_rows(&inp, &ws.lists, sp, &mut ws.rows, &mut f.viscosity_switch);
        let out = sph::ForceOutputs { acc: &mut f.acc_hydro, acc_near: &mut f.acc_near, max_mu: &mut f.max_mu, max_switch: &mut f.max_switch, du_dt: &mut f.du_dt };
        sph::forces(&ws.rows, &ws.lists, sp, near_grav_const, energy, &mut ws.forces, out);
        if energy {
            // a barotropic material's u is u(ρ): no energy equation for its particles
            f.du_dt.par_iter_mut().zip(p.material.par_iter()).for_each(|(du, &m)| {
                if materials.get(m).barotropic() {
                    *du = 0.0;
                }
            });
        }
    });
    timers.evaluations += 1;
    Ok(())
}

/// The far field (or, without hydro, the whole) of gravity into `acc`, `pot`.
pub(crate) fn gravity_pass(p: &Particles, tree: &Tree, params: &Params, acc: &mut [Vec3], pot: &mut [f64], timers: &mut Timers) -> GravityStats {
    let gp = &params.gravity;
    let part = far_part(params);
    let softening = Softening::of(gp);
    let stats = timed(&mut timers.gravity, || match gp.method {
        GravityMethod::Tree => gravity::tree::tree_gravity(tree, p, gp.gravitational_constant, gp.opening_angle, softening, part, acc, pot),
        GravityMethod::Direct => {
            gravity::direct::direct(&p.pos, &p.mass, &p.h, gp.gravitational_constant, softening, part, acc, pot);
            GravityStats { cells_per_particle: 0.0, particles_per_particle: (p.len() - 1) as f64, net_force: 0.0 }
        }
    });
    timers.gravity_evaluations += 1;
    stats
}

/// The first particle whose value is not finite.
pub(crate) fn first_non_finite(v: &[Vec3]) -> Option<usize> {
    v.par_iter().position_first(|a| !a.iter().all(|x| x.is_finite()))
}

/// Computes every field of `Fields` for the particles as they are (h is not updated), with
/// the particles' own velocities and internal energies: the hydro pass and the far field.
/// Sorts the particles into tree order first.
pub fn evaluate(p: &mut Particles, params: &Params, materials: &Materials, f: &mut Fields, timers: &mut Timers) -> Result<GravityStats> {
    if f.rho.len() != p.len() {
        *f = Fields::zeros(p.len());
    }
    let mut ws = Workspace::default();
    timed(&mut timers.tree, || sort_and_build(p, &mut [], &mut [], params, &mut ws));
    hydro_pass(p, &p.vel, &p.u, params, materials, f, &mut ws, Lists::Search, timers)?;
    if params.gravity.enabled {
        Ok(gravity_pass(p, &ws.tree, params, &mut f.acc_far, &mut f.potential, timers))
    } else {
        Ok(GravityStats::default())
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

/// Pressure + viscosity accelerations and the scalar eq. 17 sum (`contact`) of a snapshot
/// with given density, pressure and sound speed, both in caller order.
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
    let (mut lists, mut scratch_rho, mut ns, mut n2) = (NeighbourLists::default(), vec![0.0; n], vec![0; n], vec![0; n]);
    neighbours::build(&tree, &p, count_factor, neighbours::list_budget(n, params.sph.n_sph), &mut lists, &mut scratch_rho, &mut ns, &mut n2)?;
    // p.id maps a sorted position to the caller's index.
    let by_id = |v: &[f64]| -> Vec<f64> { p.id.iter().map(|&i| v[i as usize]).collect() };
    let (rho_s, p_s, c_s) = (by_id(rho), by_id(pressure), by_id(sound));
    let inp = sph::ForceInputs { pos: &p.pos, vel: &p.vel, mass: &p.mass, h: &p.h, rho: &rho_s, pressure: &p_s, sound: &c_s };
    let (mut rows, mut switch) = (Vec::new(), vec![0.0; n]);
    balsara::fill_rows(&inp, &lists, &params.sph, &mut rows, &mut switch);
    let mut acc = vec![[0.0; 3]; n];
    let mut contact = vec![0.0; n];
    contact::pressure_contact(&rows, &lists, &params.sph, &mut acc, &mut contact);
    Ok((p.to_caller_order(&acc), p.to_caller_order(&contact)))
}
