//! Valid `HfvcAction`s, every one built by the one constructor `HfvcAction::new` (a
//! `PlannedControl` and an `ActionStamp`), which validates it. A test that needs an invalid
//! action starts from a valid one and sets the field.
//!
//! The Fig. 7 action is what `sg plan config/scenes/finger_block_sff.json` selects: mode
//! "sff", two force axes and one velocity axis, `L = 0.15 m`.

use sg_msgs::{ActionStamp, HfvcAction, PlannedControl};

/// `R_a = I`: hand x, hand y and `L·ω` in that order.
pub const IDENTITY: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// The characteristic length of the Fig. 7 task and its scenes (m).
pub const FIG7_L_M: f64 = 0.15;

/// `R_a` of the Fig. 7 "sff" action, row-major.
pub const FIG7_SFF_R_A: [[f64; 3]; 3] = [
    [
        0.4472135954999579,
        0.8944271909999159,
        -1.4651170415780917e-18,
    ],
    [6.206335383118182e-18, -1.4651170415780917e-18, 1.0],
    [
        -0.8944271909999159,
        0.4472135954999579,
        6.206335383118182e-18,
    ],
];

/// The velocity set-point of the Fig. 7 "sff" action (scaled, m/s): its one velocity axis.
pub const FIG7_SFF_W_AV: [f64; 1] = [0.011180339887498947];

/// The force set-points of the Fig. 7 "sff" action (scaled, N): its two force axes.
pub const FIG7_SFF_ETA_AF: [f64; 2] = [-15.0, -2.197675562367138e-17];

/// Ψ of the Fig. 7 "sff" action, as the fixtures carry it.
pub const FIG7_SFF_PSI: f64 = 0.26;

/// `HfvcAction::new(control, stamp)`, which validates (its `seq` is 0: set it if the test
/// numbers its samples).
///
/// # Panics
///
/// When the action is invalid, naming the field.
pub fn hfvc_action(control: &PlannedControl<'_>, stamp: &ActionStamp) -> HfvcAction {
    HfvcAction::new(control, stamp).unwrap_or_else(|e| panic!("a valid action fixture: {e}"))
}

/// The Fig. 7 "sff" control: [`FIG7_SFF_R_A`], [`FIG7_SFF_W_AV`], [`FIG7_SFF_ETA_AF`],
/// [`FIG7_SFF_PSI`], [`FIG7_L_M`].
pub fn fig7_sff_control() -> PlannedControl<'static> {
    PlannedControl {
        mode: "sff",
        r_a: FIG7_SFF_R_A,
        w_av: &FIG7_SFF_W_AV,
        eta_af: &FIG7_SFF_ETA_AF,
        psi: FIG7_SFF_PSI,
        characteristic_length_m: FIG7_L_M,
    }
}

/// The stamp of the fixtures' actions: stamp 0, valid for 100 ms (the Fig. 7 setup's
/// `timeouts.action_valid_for_s`), stage 0, planned from estimate 1 of the resting block
/// (centre at `(0, 0.05)`) and the finger on its top face (`(0, 0.1)`).
pub fn fig7_stamp() -> ActionStamp {
    ActionStamp {
        stamp_ns: 0,
        valid_for_ns: 100_000_000,
        stage: 0,
        based_on_estimate_seq: 1,
        estimate_object_pose_in_plane: [0.0, 0.05, 0.0],
        estimate_hand_pose_in_plane: [0.0, 0.1, 0.0],
    }
}

/// The Fig. 7 "sff" action ([`fig7_sff_control`]) at [`fig7_stamp`], sample 1.
pub fn fig7_sff_action() -> HfvcAction {
    let mut action = hfvc_action(&fig7_sff_control(), &fig7_stamp());
    action.seq = 1;
    action
}

/// A valid action with rows `r_a`, `n_af` force axes and the set-points `w_av` and `eta_af`
/// zero-padded to three (`w_av[..3 - n_af]`, `eta_af[..n_af]`): mode "sff", Ψ =
/// [`FIG7_SFF_PSI`], `L` = [`FIG7_L_M`], at [`fig7_stamp`], sample 1.
///
/// # Panics
///
/// When the action is invalid, or an unused entry of `w_av` / `eta_af` is not zero (set it on
/// the result to build such an action).
pub fn action_with(r_a: [[f64; 3]; 3], n_af: u8, w_av: [f64; 3], eta_af: [f64; 3]) -> HfvcAction {
    let n_af_used = usize::from(n_af);
    let n_av_used = 3 - n_af_used;
    let mut action = hfvc_action(
        &PlannedControl {
            mode: "sff",
            r_a,
            w_av: &w_av[..n_av_used],
            eta_af: &eta_af[..n_af_used],
            psi: FIG7_SFF_PSI,
            characteristic_length_m: FIG7_L_M,
        },
        &fig7_stamp(),
    );
    assert_eq!(
        (action.w_av, action.eta_af),
        (w_av, eta_af),
        "unused set-points must be zero"
    );
    action.seq = 1;
    action
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_fig7_action_is_valid_and_sff() {
        let a = fig7_sff_action();
        a.validate().expect("valid");
        assert_eq!(a.mode_str(), "sff");
        assert_eq!((a.seq, a.n_af, a.n_av), (1, 2, 1));
        assert_eq!(a.w_av_used(), &FIG7_SFF_W_AV);
        assert_eq!(a.eta_af_used(), &FIG7_SFF_ETA_AF);
        assert_eq!(a.valid_for_ns, 100_000_000);
    }

    #[test]
    fn action_with_pads_and_keeps_the_set_points() {
        let a = action_with(IDENTITY, 1, [0.01, 0.003, 0.0], [-2.0, 0.0, 0.0]);
        assert_eq!((a.n_af, a.n_av), (1, 2));
        assert_eq!(a.w_av, [0.01, 0.003, 0.0]);
        assert_eq!(a.eta_af, [-2.0, 0.0, 0.0]);
        assert_eq!(a.r_a, IDENTITY);
    }

    #[test]
    #[should_panic(expected = "unused set-points must be zero")]
    fn action_with_refuses_a_set_unused_entry() {
        action_with(IDENTITY, 2, [0.01, 0.5, 0.0], [0.0; 3]);
    }
}
