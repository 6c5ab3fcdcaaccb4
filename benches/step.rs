//! Criterion benches: neighbour-list build and one full step (two right-hand-side
//! evaluations) on the single-drop case at about 10⁴ and 10⁵ particles.
mod common;

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use rsph::neighbors::{CellList, NeighborLists};
use rsph::Vec2;

/// `dx` giving ≈ 10⁴ and ≈ 10⁵ particles in the single-drop case.
const CASES: [(f64, &str); 2] = [(0.0145, "1e4"), (0.0047, "1e5")];

fn neighbour_build(c: &mut Criterion) {
    for (dx, label) in CASES {
        let sim = common::single_drop(dx, 2.0, 2);
        let mut pos: Vec<Vec2> = sim.positions().to_vec();
        pos.extend_from_slice(sim.wall_positions());
        let radius = 4.0 * dx;
        let mut cells = CellList::new(Vec2::new(-0.1, -0.1), Vec2::new(2.1, 2.0), radius);
        let mut lists = NeighborLists::default();
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(2)
            .build()
            .unwrap();
        c.bench_function(&format!("neighbour build {label} particles"), |b| {
            b.iter(|| {
                pool.install(|| {
                    cells.build(&pos);
                    lists.rebuild(&cells, &pos, pos.len(), radius, |_| true);
                })
            })
        });
    }
}

fn full_step(c: &mut Criterion) {
    for (dx, label) in CASES {
        let mut group = c.benchmark_group("full step");
        group.sample_size(10);
        group.bench_function(format!("{label} particles"), |b| {
            b.iter_batched_ref(
                || common::single_drop(dx, 2.0, 2),
                |sim| sim.step().unwrap(),
                BatchSize::LargeInput,
            )
        });
        group.finish();
    }
}

criterion_group!(benches, neighbour_build, full_step);
criterion_main!(benches);
