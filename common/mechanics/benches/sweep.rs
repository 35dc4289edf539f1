//! The Fig. 9 sweep (criterion): 1,000 uniform samples of the two table corners, Φ_g of mode
//! llf at each. Run with `cargo bench -p sg-mechanics --bench sweep`.

use std::hint::black_box;
use std::path::Path;

use criterion::{Criterion, criterion_group, criterion_main};
use sg_mechanics::Scene;
use sg_mechanics::sweep::{Evaluate, Range, Sampling, SweepSpec, run_sweep};

fn fig9_scene() -> Scene {
    let path =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../../config/scenes/fig9_step_crawling.json");
    Scene::from_json(&std::fs::read_to_string(&path).expect("readable")).expect("valid scene")
}

fn sweep(c: &mut Criterion) {
    let scene = fig9_scene();
    let right = "env0.x".parse().expect("valid");
    let left = "env1.x".parse().expect("valid");
    for (name, evaluate) in [
        ("sweep/fig9_1000_phi_g", Evaluate::PhiG),
        (
            "sweep/fig9_1000_psi_nominal_hfvc",
            Evaluate::PsiWithNominalHfvc,
        ),
    ] {
        let spec = SweepSpec::new(
            "llf".parse().expect("valid"),
            vec![
                Range::new(right, -0.2, 0.2),
                Range::up_to(left, -0.2, right),
            ],
            Sampling::Uniform {
                samples: 1000,
                seed: 7,
            },
            evaluate,
        );
        for threads in [1, 2] {
            c.bench_function(&format!("{name}_{threads}_threads"), |b| {
                b.iter(|| run_sweep(black_box(&scene), &spec, threads, &|_, _| {}))
            });
        }
    }
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(std::time::Duration::from_secs(1))
        .measurement_time(std::time::Duration::from_secs(3));
    targets = sweep
}
criterion_main!(benches);
