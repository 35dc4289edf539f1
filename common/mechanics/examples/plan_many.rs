//! Plans one scene file many times: a fixed workload for profilers (`valgrind --tool=callgrind`
//! counts instructions, which unlike wall time does not depend on the other load on the
//! machine). Usage: `plan_many SCENE.json [RUNS]`.

use sg_mechanics::{PlannerSettings, Scene, plan};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args.next().ok_or("usage: plan_many SCENE.json [RUNS]")?;
    let runs: usize = args.next().map_or(Ok(1000), |r| r.parse())?;
    let scene = Scene::from_json(&std::fs::read_to_string(&path)?)?;
    let settings = PlannerSettings::default();
    let mut selected = 0;
    for _ in 0..runs {
        let p = plan(std::hint::black_box(&scene), &settings)?;
        selected += usize::from(p.selected.is_some());
    }
    println!(
        "{runs} plans of {}, {selected} with a selected mode",
        scene.name
    );
    Ok(())
}
