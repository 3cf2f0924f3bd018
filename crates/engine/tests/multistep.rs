//! The multiple-time-step integration of gravity (`simulation::stepping` module notes)
//! against the exact evaluation — the far field every hydro step (`far_ratio = 1`) — on a
//! collision.

mod common;

use protoimpact_engine::{NeighbourCount, Params, Polytrope, Simulation};

fn run(state: &protoimpact_engine::Checkpoint, far_ratio: usize, courant: f64, t_end: f64, mut watch: impl FnMut(&Simulation)) -> Simulation {
    let mut params = Params::default();
    params.sph.count = NeighbourCount::Within2H;
    params.gravity.far_ratio = far_ratio;
    params.step.courant = courant;
    let mut sim = Simulation::restore(state.clone(), params, Box::new(Polytrope::new(common::N1_K, 2.0).unwrap())).unwrap();
    sim.advance_to(t_end, |s| {
        watch(s);
        true
    })
    .unwrap();
    sim
}

/// Over the approach and the impact (1.2 time units), with gravity steps of several hydro
/// steps, the controller keeps the far field's measured change per gravity step near its
/// bound, and the particles end where the exact evaluation puts them: rms position difference
/// below 5 % of the mean smoothing length, energy within 1e-4 of |E| of the exact run's.
#[test]
fn far_field_steps_follow_the_exact_evaluation() {
    let start = common::encounter();
    let t_end = start.time + 1.2;
    // 0.1.0's Courant factor: hydro steps short enough that a gravity step holds several (3.6
    // here; at the default 0.6 the far field's own bound allows 2), the harder case for the impulse
    let courant = 0.3;
    let exact = run(&start, 1, courant, t_end, |_| ());
    // the scale of the hydro integration's own error: the exact run with 10 % shorter steps
    let finer = run(&start, 1, 0.9 * courant, t_end, |_| ());
    assert_eq!(exact.far_steps - start.far_steps, exact.steps - start.steps, "far_ratio = 1 evaluates the far field every hydro step");
    let mut changes = Vec::new();
    let sim = run(&start, Params::default().gravity.far_ratio, courant, t_end, |s| changes.push(s.far_change));
    let tol = Params::default().gravity.far_tolerance;
    let (steps, far_steps) = (sim.steps - start.steps, sim.far_steps - start.far_steps);
    let ratio = steps as f64 / far_steps as f64;
    let worst = changes.iter().skip(2).cloned().fold(0.0, f64::max);
    let mean = changes.iter().sum::<f64>() / changes.len() as f64;

    let (a, b) = (exact.checkpoint().particles, sim.checkpoint().particles);
    let n = a.len();
    let h_mean = a.h.iter().sum::<f64>() / n as f64;
    let rms_between = |b: &protoimpact_engine::Particles| {
        ((0..n).map(|i| common::norm(&common::sub(&a.pos[i], &b.pos[i])).powi(2)).sum::<f64>() / n as f64).sqrt()
    };
    let rms = rms_between(&b);
    let rms_tree = rms_between(&finer.checkpoint().particles);
    let (ea, eb) = (exact.diagnostics().total_energy(), sim.diagnostics().total_energy());
    println!(
        "{ratio:.2} hydro steps per gravity step ({} / {}); far-field change per gravity step: mean {mean:.2e}, \
         worst {worst:.2e} (tolerance {tol}); rms position difference {:.2e} h (steps 10 % shorter: {:.2e} h); \
         energy {:.2e} of |E|",
        steps,
        far_steps,
        rms / h_mean,
        rms_tree / h_mean,
        (eb - ea).abs() / ea.abs()
    );
    assert!(ratio > 2.0, "the far field should take several hydro steps here: {ratio}");
    assert!(worst <= 2.0 * tol, "the far field changed by {worst:.2e} in one gravity step (bound {tol})");
    assert!(rms <= 0.05 * h_mean, "positions left the exact run's by {:.2e} h", rms / h_mean);
    assert!((eb - ea).abs() <= 1e-4 * ea.abs(), "energy {eb} against the exact run's {ea}");
}
