//! Algorithm 2 on the Fig. 7 finger block (criterion): the authors' 200-iteration runs. Run with
//! `cargo bench -p sg-mechanics --bench algorithm2`; numbers go to `docs/BENCHMARKS.md`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use sg_mechanics::Scene;
use sg_mechanics::optimize::{Gradient, OptimizeSettings, optimize};

fn scene(file: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../config/scenes")
        .join(file);
    let text = std::fs::read_to_string(&path).expect("scene file readable");
    Scene::from_json(&text).expect("valid scene")
}

fn algorithm2(c: &mut Criterion) {
    for (name, file, mode, gradient) in [
        (
            "optimize/finger_llf_200_authors",
            "finger_block_llf.json",
            "llf",
            Gradient::Authors,
        ),
        (
            "optimize/finger_sff_200_authors",
            "finger_block_sff.json",
            "sff",
            Gradient::Authors,
        ),
        (
            "optimize/finger_llf_200_exact",
            "finger_block_llf.json",
            "llf",
            Gradient::Exact,
        ),
    ] {
        let s = scene(file);
        let settings = OptimizeSettings {
            gradient,
            ..OptimizeSettings::authors(
                mode.parse().expect("valid mode"),
                vec!["hand0.x".parse().expect("valid parameter")],
            )
        };
        c.bench_function(name, |b| b.iter(|| optimize(black_box(&s), &settings)));
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(30)
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = algorithm2
}
criterion_main!(benches);
