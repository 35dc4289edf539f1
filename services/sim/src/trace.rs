//! `--trace PATH`: one JSON line per tick, without wall-clock stamps, so two lockstep runs can
//! be compared byte for byte.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::Path;

use serde::Serialize;

use crate::truth::plane_pose;
use crate::{ContactFeature, TickReport};

/// One contact of a trace line.
#[derive(Debug, Serialize)]
struct TraceContact {
    /// The feature pair, with its indices.
    feature: ContactFeature,
    /// The windowed letter.
    letter: char,
    normal_force_n: f64,
    tangential_force_n: f64,
    gap_m: f64,
    slip_velocity_m_s: f64,
    window_slip_velocity_m_s: f64,
    p_world_contact_m: [f64; 2],
    normal_into_object: [f64; 2],
}

/// One trace line.
#[derive(Debug, Serialize)]
struct TraceLine {
    tick: u64,
    world_from_object: [f64; 3],
    world_from_tip: [f64; 3],
    world_from_flange: [f64; 3],
    world_from_flange_target: [f64; 3],
    mode: String,
    solver_status: String,
    /// Why the step's solution was not applied (the physics check), when it was not.
    #[serde(skip_serializing_if = "Option::is_none")]
    rejection: Option<String>,
    ft_force_n_in_tool: [f64; 3],
    ft_torque_n_m_in_tool: [f64; 3],
    contacts: Vec<TraceContact>,
}

impl TraceLine {
    fn of(report: &TickReport) -> Self {
        Self {
            tick: report.tick,
            world_from_object: plane_pose(&report.world_from_object),
            world_from_tip: plane_pose(&report.world_from_tip),
            world_from_flange: plane_pose(&report.world_from_flange),
            world_from_flange_target: plane_pose(&report.world_from_flange_target),
            mode: report.mode(),
            solver_status: format!("{:?}", report.solver_status),
            rejection: report.rejection.map(|why| why.to_string()),
            ft_force_n_in_tool: report.ft.force_n_in_tool,
            ft_torque_n_m_in_tool: report.ft.torque_n_m_in_tool,
            contacts: report
                .contacts
                .iter()
                .map(|c| TraceContact {
                    feature: c.feature,
                    letter: char::from(c.letter.as_u8()),
                    normal_force_n: c.normal_force_n,
                    tangential_force_n: c.tangential_force_n,
                    gap_m: c.gap_m,
                    slip_velocity_m_s: c.slip_velocity_m_s,
                    window_slip_velocity_m_s: c.window_slip_velocity_m_s,
                    p_world_contact_m: [c.p_world_contact.x, c.p_world_contact.y],
                    normal_into_object: [c.normal_into_object.x, c.normal_into_object.y],
                })
                .collect(),
        }
    }
}

/// A buffered JSON-lines trace file.
#[derive(Debug)]
pub struct TraceWriter {
    out: BufWriter<File>,
}

impl TraceWriter {
    /// Creates (truncates) the trace file.
    ///
    /// # Errors
    ///
    /// The I/O error of creating the file.
    pub fn create(path: &Path) -> io::Result<Self> {
        Ok(Self {
            out: BufWriter::new(File::create(path)?),
        })
    }

    /// Appends the line of one tick.
    ///
    /// # Errors
    ///
    /// The I/O error of writing.
    pub fn write(&mut self, report: &TickReport) -> io::Result<()> {
        serde_json::to_writer(&mut self.out, &TraceLine::of(report))?;
        self.out.write_all(b"\n")
    }

    /// Flushes everything written so far to the file.
    ///
    /// # Errors
    ///
    /// The I/O error of flushing.
    pub fn flush(&mut self) -> io::Result<()> {
        self.out.flush()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Simulator;
    use crate::test_worlds;

    #[test]
    fn a_line_is_one_json_object_with_the_contacts_and_their_features() {
        let mut sim = Simulator::new(&test_worlds::finger_block(Some(0.3), 0.8)).expect("world");
        sim.step();
        let line = serde_json::to_value(TraceLine::of(sim.report())).expect("serializes");
        assert_eq!(line["tick"], 1);
        assert_eq!(line["mode"], "fff");
        assert_eq!(line["contacts"][2]["feature"]["pair"], "finger_on_edge");
        assert_eq!(line["contacts"][2]["feature"]["edge"], 2);
        assert_eq!(line["contacts"][0]["letter"], "f");
        assert!(line.get("stamp_ns").is_none());
    }
}
