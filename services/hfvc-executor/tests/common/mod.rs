//! Shared by the integration tests: the fixtures of `src/testutil.rs` (included by path) and a
//! rig that ticks an armed executor on a manual clock.

#![allow(dead_code, clippy::expect_used)]

#[path = "../../src/testutil.rs"]
mod fixtures;

pub use fixtures::*;

use sg_config::RobotSetup;
use sg_geometry::{Pose2, ToolPose};
use sg_hfvc_executor::{HfvcExecutor, TickInputs, TickOutput};
use sg_ipc::{Clock, ManualClock};
use sg_msgs::{ArmState, FtSample, HfvcAction};

/// The servo period of the test setup (500 Hz), ns.
pub const PERIOD_NS: u64 = 2_000_000;
/// Where the rig's manual clock starts, ns.
pub const START_NS: u64 = 1_000_000_000;

/// An executor ticked with fresh, consistent inputs on a manual clock: each tick advances the
/// clock one period and stamps a new arm state and FT sample with it.
pub struct Rig {
    pub executor: HfvcExecutor,
    pub clock: ManualClock,
    pub seq: u64,
    /// The measured tool pose of the next ticks.
    pub tool: ToolPose,
    /// The next FT sample's wrench and status (seq and stamp are filled in).
    pub ft: FtSample,
    /// The newest action sample (re-offered every tick, as the service does).
    pub action: Option<HfvcAction>,
}

impl Rig {
    /// An armed executor for `setup`, at [`home_hand`], zero wrench, no action.
    pub fn armed(setup: &RobotSetup) -> Self {
        let mut executor = HfvcExecutor::new(setup).expect("valid setup");
        executor.arm();
        Self {
            executor,
            clock: ManualClock::new(START_NS),
            seq: 0,
            tool: tool_at(&home_hand()),
            ft: ft_sample(0, 0),
            action: None,
        }
    }

    /// Sets the measured hand pose (no out-of-plane residual).
    pub fn place_hand(&mut self, hand: &Pose2) {
        self.tool = tool_at(hand);
    }

    /// Sets the action, stamped now.
    pub fn send_action(&mut self, mut action: HfvcAction) {
        action.stamp_ns = self.clock.now_ns();
        self.action = Some(action);
    }

    /// The arm state and FT sample of the next tick, stamped `now` (not yet ticked).
    pub fn next_inputs(&mut self) -> (ArmState, FtSample) {
        self.clock.advance_ns(PERIOD_NS);
        self.seq += 1;
        let now = self.clock.now_ns();
        let arm = arm_state_at(&self.tool, self.seq, now);
        let mut ft = self.ft;
        ft.seq = self.seq;
        ft.stamp_ns = now;
        (arm, ft)
    }

    /// Ticks with the given inputs at the clock's now.
    pub fn tick_with(&mut self, arm: ArmState, ft: Option<FtSample>) -> TickOutput {
        let inputs = TickInputs {
            arm,
            ft,
            action: self.action,
        };
        self.executor.tick(&inputs, self.clock.now_ns())
    }

    /// One period later, fresh inputs, one tick.
    pub fn tick(&mut self) -> TickOutput {
        let (arm, ft) = self.next_inputs();
        self.tick_with(arm, Some(ft))
    }
}
