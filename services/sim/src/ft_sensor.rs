//! The simulated FT sensor: the wrench of the spring between flange and tip, in the tool
//! (flange) frame, plus the world's constant bias and seeded Gaussian noise.

use sg_config::FtSensor;

use sg_rng::GaussianRng;

/// A reading in the tool frame: force x y z (N) and torque x y z (N·m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FtReading {
    /// Force in the tool frame (N): the force the robot applies on the environment.
    pub force_n_in_tool: [f64; 3],
    /// Torque about the tool origin in the tool frame (N·m).
    pub torque_n_m_in_tool: [f64; 3],
}

/// Bias and noise of the sensor, with its generator.
#[derive(Debug, Clone)]
pub struct FtSensorModel {
    config: FtSensor,
    rng: GaussianRng,
}

impl FtSensorModel {
    /// The sensor of a world's `[ft_sensor]` table.
    pub fn new(config: &FtSensor) -> Self {
        Self {
            config: config.clone(),
            rng: GaussianRng::new(config.seed),
        }
    }

    /// One reading of the planar spring wrench `[f_x, f_y, τ]` in the flange frame. Always
    /// draws six normals (even with zero noise), so the stream does not depend on settings.
    pub fn measure(&mut self, spring_wrench_in_flange: [f64; 3]) -> FtReading {
        let [fx, fy, tau] = spring_wrench_in_flange;
        let c = &self.config;
        let mut force_n_in_tool = [fx, fy, 0.0];
        for (k, f) in force_n_in_tool.iter_mut().enumerate() {
            *f += c.force_bias_in_tool_n[k] + c.force_noise_std_n * self.rng.standard_normal();
        }
        let mut torque_n_m_in_tool = [0.0, 0.0, tau];
        for (k, t) in torque_n_m_in_tool.iter_mut().enumerate() {
            *t +=
                c.torque_bias_in_tool_n_m[k] + c.torque_noise_std_n_m * self.rng.standard_normal();
        }
        FtReading {
            force_n_in_tool,
            torque_n_m_in_tool,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_noiseless_sensor_reports_the_spring_plus_its_bias() {
        let config = FtSensor {
            force_bias_in_tool_n: [0.1, -0.2, 0.3],
            torque_bias_in_tool_n_m: [0.0, 0.01, -0.02],
            ..FtSensor::default()
        };
        let r = FtSensorModel::new(&config).measure([1.0, -10.0, 0.5]);
        assert_eq!(r.force_n_in_tool, [1.1, -10.2, 0.3]);
        assert_eq!(r.torque_n_m_in_tool, [0.0, 0.01, 0.48]);
    }

    #[test]
    fn noise_has_the_configured_spread_and_repeats_with_the_seed() {
        let config = FtSensor {
            force_noise_std_n: 0.05,
            torque_noise_std_n_m: 0.002,
            seed: 3,
            ..FtSensor::default()
        };
        let mut a = FtSensorModel::new(&config);
        let mut b = FtSensorModel::new(&config);
        let n = 20_000;
        let mut sum_sq = 0.0;
        for _ in 0..n {
            let (ra, rb) = (a.measure([0.0; 3]), b.measure([0.0; 3]));
            assert_eq!(ra, rb);
            sum_sq += ra.force_n_in_tool[1].powi(2);
        }
        let std = (sum_sq / f64::from(n)).sqrt();
        assert!((std - 0.05).abs() < 0.05 * 0.03, "std {std}");
    }
}
