//! One `HfvcExecutor::tick` (pure, no IPC) on the Fig. 7 finger-block setup
//! (`config/sim-finger-block.toml`), criterion. Run with
//! `cargo bench -p sg-hfvc-executor --bench tick`.
//!
//! - `tick/running_sff`: armed, the planned "sff" action (`sg plan
//!   config/scenes/finger_block_sff.json`, L = 0.15 m), fresh arm state and FT sample every
//!   tick; the action is re-sent at the planner's rate (every 10 ticks) so it never expires.
//! - `tick/holding_no_action`: armed, fresh inputs, no action (frozen hold).
//! - `tick/fault_hold`: a latched wrench-limit fault (the FT sample stays over the limit).

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use sg_config::RobotSetup;
use sg_geometry::{Isometry3, Pose2, ToolPose, Vector2};
use sg_hfvc_executor::{HfvcExecutor, TickInputs, TickOutput};
use sg_msgs::{ActionStamp, ExecutorState, FaultCode, HfvcAction};

/// Servo ticks per planner action (500 Hz / 50 Hz).
const TICKS_PER_ACTION: u64 = 10;

fn setup() -> RobotSetup {
    sg_test_kit::fig7_setup()
}

/// The `sg plan config/scenes/finger_block_sff.json` action: mode "sff", `n_af = 2`, L = 0.15,
/// valid for the setup's horizon from stamp 0, planned from no estimate.
fn sff_action(setup: &RobotSetup) -> HfvcAction {
    sg_test_kit::hfvc_action(
        &sg_test_kit::fig7_sff_control(),
        &ActionStamp {
            valid_for_ns: (setup.timeouts.action_valid_for_s * 1e9) as u64,
            ..ActionStamp::default()
        },
    )
}

/// An armed executor fed fresh, consistent inputs: every tick advances the clock one servo
/// period and stamps a new arm state and FT sample with it.
struct Rig {
    executor: HfvcExecutor,
    period_ns: u64,
    now_ns: u64,
    seq: u64,
    tool: ToolPose,
    force_n_in_tool: [f64; 3],
    action: Option<HfvcAction>,
}

impl Rig {
    fn armed(setup: &RobotSetup, action: Option<HfvcAction>, force_n_in_tool: [f64; 3]) -> Self {
        let plane = sg_test_kit::task_plane(setup);
        // The finger on the block's top face, 10 cm up the plane, θ = 0.
        let hand = Pose2::new(0.0, Vector2::new(0.0, 0.1));
        let tool = ToolPose::from_isometry(&plane.lift(&hand, &Isometry3::identity()));
        let mut executor = HfvcExecutor::new(setup).expect("valid setup");
        executor.arm();
        Self {
            executor,
            period_ns: (setup.rates.servo_period_s() * 1e9).round() as u64,
            now_ns: 1_000_000_000,
            seq: 0,
            tool,
            force_n_in_tool,
            action,
        }
    }

    fn tick(&mut self) -> TickOutput {
        self.now_ns += self.period_ns;
        self.seq += 1;
        if let Some(action) = self.action.as_mut()
            && self.seq % TICKS_PER_ACTION == 1
        {
            action.seq += 1;
            action.stamp_ns = self.now_ns;
        }
        let arm = sg_test_kit::arm_state_at(&self.tool, self.seq, self.now_ns);
        let mut ft = sg_test_kit::ft_sample(self.seq, self.now_ns);
        ft.force_n_in_tool = self.force_n_in_tool;
        let inputs = TickInputs {
            arm,
            ft: Some(ft),
            action: self.action,
        };
        self.executor.tick(black_box(&inputs), self.now_ns)
    }
}

fn bench_case(c: &mut Criterion, name: &str, mut rig: Rig, expect: impl Fn(&TickOutput) -> bool) {
    // Settle (and latch, for the fault case), then check the state before and after timing.
    for _ in 0..2 * TICKS_PER_ACTION {
        rig.tick();
    }
    let check = |out: &TickOutput| assert!(expect(out), "{name}: unexpected tick {out:?}");
    check(&rig.tick());
    c.bench_function(name, |b| b.iter(|| black_box(rig.tick())));
    check(&rig.tick());
}

fn tick(c: &mut Criterion) {
    let setup = setup();
    let action = sff_action(&setup);
    bench_case(
        c,
        "tick/running_sff",
        Rig::armed(&setup, Some(action), [0.0; 3]),
        |out| out.status.state == ExecutorState::Running && out.law.is_some(),
    );
    bench_case(
        c,
        "tick/holding_no_action",
        Rig::armed(&setup, None, [0.0; 3]),
        |out| out.status.state == ExecutorState::Holding && out.command.is_some(),
    );
    let over = 2.0 * setup.limits.max_force_in_tool_n[1];
    bench_case(
        c,
        "tick/fault_hold",
        Rig::armed(&setup, Some(action), [0.0, over, 0.0]),
        |out| {
            out.status.state == ExecutorState::Fault
                && out.status.fault == Some(FaultCode::WrenchLimit)
                && out.command.is_some()
        },
    );
}

criterion_group!(benches, tick);
criterion_main!(benches);
