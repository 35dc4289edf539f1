//! Serializing a config with `toml` and parsing it again gives an equal config, for the fixtures,
//! for the defaults-only forms, and for every shipped file.

mod common;

use sg_config::{HandShape, RobotSetup, SimWorld, load_robot_setup, load_sim_world};

fn round_trip_setup(setup: &RobotSetup) {
    let text = toml::to_string(setup).expect("a setup serializes");
    let again = RobotSetup::from_toml_str(&text).expect("the serialized setup parses");
    assert_eq!(&again, setup, "round trip changed the setup:\n{text}");
}

fn round_trip_world(world: &SimWorld) {
    let text = toml::to_string(world).expect("a world serializes");
    let again = SimWorld::from_toml_str(&text).expect("the serialized world parses");
    assert_eq!(&again, world, "round trip changed the world:\n{text}");
}

#[test]
fn fixture_setup_round_trips() {
    round_trip_setup(&common::setup());
}

#[test]
fn setup_with_every_optional_field_round_trips() {
    let mut s = common::setup();
    s.description = Some("all options".to_owned());
    s.timeouts.max_state_age_s = Some(0.004);
    s.process.iceoryx2_prefix = Some("sg_rt_".to_owned());
    s.process.driver = sg_config::Driver::Sim;
    s.process.world_file = Some("worlds/finger-block.toml".into());
    s.ur_rtde = None;
    s.ft_sensor = None;
    s.validate().expect("still valid");
    round_trip_setup(&s);
}

#[test]
fn real_robot_sections_with_every_optional_field_round_trip() {
    let mut s = common::setup();
    let ft = s.ft_sensor.as_mut().expect("the fixture has [ft_sensor]");
    ft.low_pass_cutoff_hz = Some(5.0);
    ft.saturation_force_n = Some(80.0);
    ft.saturation_torque_n_m = Some(4.0);
    ft.tool_from_sensor.position_m = [0.0, 0.0, -0.0654];
    ft.bias_samples_at_start = 200;
    s.validate().expect("still valid");
    round_trip_setup(&s);
}

#[test]
fn fixture_world_round_trips_with_both_hand_shapes() {
    let mut w = common::world();
    round_trip_world(&w);
    w.object.mass_kg = Some(0.3);
    w.object.center_of_mass_m = Some([0.01, 0.0]);
    w.environment[0].name = Some("table".to_owned());
    w.environment[0].mu = Some(0.5);
    w.ft_sensor.seed = 42;
    w.hand.shape = HandShape::Palm {
        start_in_hand_m: [0.03, 0.0],
        end_in_hand_m: [-0.03, 0.0],
    };
    w.validate().expect("still valid");
    round_trip_world(&w);
}

#[test]
fn shipped_files_round_trip() {
    let config = sg_test_kit::config_dir();
    for name in ["sim-finger-block.toml", "sim-cube-flip.toml"] {
        round_trip_setup(&load_robot_setup(config.join(name)).expect("loads"));
    }
    for name in ["worlds/finger-block.toml", "worlds/cube-palm.toml"] {
        round_trip_world(&load_sim_world(config.join(name)).expect("loads"));
    }
}
