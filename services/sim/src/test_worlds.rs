//! The shipped example worlds, loaded for unit tests (and variants of them).

use sg_config::{EnvironmentSegment, FtSensor, SimWorld};

/// `config/worlds/finger-block.toml` (the paper's Fig. 7 block) with the given mass (`None`:
/// weightless), table μ, and a noiseless FT sensor.
pub fn finger_block(mass_kg: Option<f64>, mu_table: f64) -> SimWorld {
    let mut world =
        SimWorld::from_toml_str(include_str!("../../../config/worlds/finger-block.toml"))
            .expect("the shipped finger-block world parses");
    world.object.mass_kg = mass_kg;
    world.friction.mu_object_environment = mu_table;
    world.ft_sensor = FtSensor::default();
    world
}

/// `config/worlds/cube-palm.toml` (the paper's Fig. 1 cube under a palm), noiseless.
pub fn cube_palm() -> SimWorld {
    let mut world = SimWorld::from_toml_str(include_str!("../../../config/worlds/cube-palm.toml"))
        .expect("the shipped cube-palm world parses");
    world.ft_sensor = FtSensor::default();
    world
}

/// An unnamed environment segment with the world's default μ.
pub fn segment(start: [f64; 2], end: [f64; 2]) -> EnvironmentSegment {
    EnvironmentSegment {
        name: None,
        start_in_world_m: start,
        end_in_world_m: end,
        mu: None,
    }
}
