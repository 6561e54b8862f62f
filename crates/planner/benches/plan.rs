//! Benchmarks of the full default plan (Fig. 5, with the search) and of the search alone.

use criterion::{Criterion, criterion_group, criterion_main};
use model::{RobotModel, Terrain};
use planner::{GaitParams, Planner};

fn bench(c: &mut Criterion) {
    let model = RobotModel::default_biped();
    let terrain = Terrain::flat();
    let gait = GaitParams::paper_fig5();
    c.bench_function("plan_fig5_with_search", |b| {
        b.iter(|| Planner::plan(&model, &gait, &terrain).expect("default plan"))
    });
    let fixed = {
        let p = Planner::plan(&model, &gait, &terrain).expect("default plan");
        let mut g = gait.clone();
        g.search.fixed = Some(p.optimum());
        g
    };
    c.bench_function("plan_fig5_fixed_hip_no_search", |b| {
        b.iter(|| Planner::plan(&model, &fixed, &terrain).expect("default plan"))
    });
    let p = Planner::plan(&model, &gait, &terrain).expect("default plan");
    c.bench_function("sample_one_instant", |b| {
        b.iter(|| p.sample(std::hint::black_box(3.333)))
    });
}

#[allow(
    missing_docs,
    reason = "criterion_group! generates an undocumented pub fn"
)]
mod group {
    use super::*;
    criterion_group! {
    name = benches;

    config = Criterion::default().sample_size(20);
    targets = bench
    }
}
use group::benches;
criterion_main!(benches);
