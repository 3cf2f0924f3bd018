//! Criterion benchmark of one full step and of each phase over log-spaced N.
use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use protoimpact_engine::{sample, NeighbourCount, Params, Polytrope, Simulation};

fn params(count: NeighbourCount) -> Params {
    let mut p = Params::default();
    p.sph.count = count;
    p.sph.n_sph = match count {
        NeighbourCount::WithinH => 32.0,
        NeighbourCount::Within2H => 50.0,
    };
    p
}

fn bench_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("step");
    group.sample_size(10);
    for &n in &[2_120usize, 21_200] {
        for (label, count, n_within, factor) in [("within_h", NeighbourCount::WithinH, 32.0, 1.0), ("within_2h", NeighbourCount::Within2H, 50.0, 2.0)] {
            let parts = sample::two_spheres(n, n_within, factor, 1);
            let eos = Polytrope::new(0.5, 4.0).unwrap();
            let mut sim = Simulation::new(parts, params(count), Box::new(eos), 0.0).unwrap();
            group.bench_with_input(BenchmarkId::new(label, n), &n, |b, _| b.iter(|| sim.step(1e-4).unwrap()));
        }
    }
    group.finish();
}

criterion_group!(benches, bench_step);
criterion_main!(benches);
