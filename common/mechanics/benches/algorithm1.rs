//! Algorithm 1 on the paper's scenes (criterion). Run with
//! `cargo bench -p sg-mechanics --bench algorithm1`; numbers go to `docs/BENCHMARKS.md`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use sg_mechanics::{
    AnalysisSettings, PlannerSettings, Scene, Tolerances, analyze_modes, plan, shared_grasp_modes,
};

fn scene(file: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/scenes")
        .join(file);
    let text = std::fs::read_to_string(&path).expect("scene file readable");
    Scene::from_json(&text).expect("valid scene")
}

fn algorithm1(c: &mut Criterion) {
    let settings = PlannerSettings::default();
    for (name, file) in [
        ("plan/cube_p1_pivot", "cube_palm_p1_pivot_e2.json"),
        ("plan/cube_p4_slide", "cube_palm_p4_slide_right.json"),
        ("plan/finger_block_sff", "finger_block_sff.json"),
        ("plan/finger_block_llf", "finger_block_llf.json"),
    ] {
        let s = scene(file);
        c.bench_function(name, |b| b.iter(|| plan(black_box(&s), &settings)));
    }
    let compat = PlannerSettings::authors_compat();
    let p1 = scene("cube_palm_p1_pivot_e2.json");
    c.bench_function("plan/cube_p1_pivot_authors_compat", |b| {
        b.iter(|| plan(black_box(&p1), &compat))
    });
    c.bench_function("modes/cube_all_81", |b| {
        b.iter(|| analyze_modes(black_box(&p1), &AnalysisSettings::default()))
    });
    c.bench_function("enumeration/cube", |b| {
        b.iter(|| shared_grasp_modes(black_box(&p1), &Tolerances::default()))
    });
}

criterion_group! {
    name = benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_secs(1)).measurement_time(std::time::Duration::from_secs(3));
    targets = algorithm1
}
criterion_main!(benches);
