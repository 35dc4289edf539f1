//! The active mode: the letters of the newest `HfvcAction`, bound to the contacts they were
//! planned for, and the rule that decides how the object moves on each step.
//!
//! **Binding.** The planner's letters name the contacts of the scene it built from estimate
//! `based_on_estimate_seq`, in scene order. The estimator keeps the contact feature pairs of
//! its recent estimates ([`ContactHistory`]); a new action is bound to the pairs of that
//! estimate, or, if it
//! is no longer (or never was) in the history, to the first rebuilt scene with as many contacts
//! as the mode has letters. Once bound, each letter follows its contact:
//!
//! - a bound contact that is no longer in the rebuilt scene is dropped (it separated, or left
//!   the contact tolerance: the pivoting block's lifted corner, an `s` in "sff");
//! - the rebuilt scene's letters are those of its contacts, in its order.
//!
//! **The rule** ([`MotionRule`]), per step:
//!
//! | situation | rule | object |
//! |---|---|---|
//! | no action received yet | `NoMode` | static (at the task's initial pose at start) |
//! | every contact of the rebuilt scene has a bound letter | `Kinematic` | `N_m V = 0`, least squares |
//! | otherwise (unbindable mode, a new contact, scene not buildable), environment contacts present | `HeldByEnvironment` | static |
//! | otherwise, hand contacts only | `CarriedByHand` | moves rigidly with the hand |
//! | otherwise, no contact at all (or no scene) | `Untouched` | static |

use std::collections::VecDeque;

use sg_mechanics::{ContactMode, Mode};
use sg_msgs::{HfvcAction, MAX_MODE_LEN};

use crate::model::{ContactScene, SceneContact};

/// How the object moved on a step (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum MotionRule {
    /// No action yet: the object is static.
    NoMode,
    /// The mode's velocity constraints `N_m V = 0`.
    Kinematic,
    /// Fallback with environment contacts: static.
    HeldByEnvironment,
    /// Fallback with hand contacts only: rigid with the hand.
    CarriedByHand,
    /// Fallback without any contact (or without a scene): static.
    Untouched,
}

impl MotionRule {
    /// Every rule, in the order of [`MotionRule::index`].
    pub const ALL: [MotionRule; 5] = [
        MotionRule::NoMode,
        MotionRule::Kinematic,
        MotionRule::HeldByEnvironment,
        MotionRule::CarriedByHand,
        MotionRule::Untouched,
    ];

    /// Position in [`MotionRule::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The fallback rule when the object touches the environment at `environment_contacts`
    /// and the hand at `hand_contacts` contacts, but the mode does not describe them.
    pub fn fallback(environment_contacts: usize, hand_contacts: usize) -> MotionRule {
        if environment_contacts > 0 {
            MotionRule::HeldByEnvironment
        } else if hand_contacts > 0 {
            MotionRule::CarriedByHand
        } else {
            MotionRule::Untouched
        }
    }
}

/// Contact feature pairs of recent estimates, by estimate `seq` (bounded; the oldest fall out).
#[derive(Debug, Clone)]
pub struct ContactHistory {
    entries: VecDeque<(u64, Vec<SceneContact>)>,
    capacity: usize,
}

impl ContactHistory {
    /// An empty history of at most `capacity` estimates.
    pub fn new(capacity: usize) -> Self {
        Self {
            entries: VecDeque::with_capacity(capacity),
            capacity,
        }
    }

    /// Records the feature pairs of estimate `seq`.
    pub fn push(&mut self, seq: u64, keys: Vec<SceneContact>) {
        if self.capacity == 0 {
            return;
        }
        if self.entries.len() == self.capacity {
            self.entries.pop_front();
        }
        self.entries.push_back((seq, keys));
    }

    /// The feature pairs of estimate `seq`, if still held.
    pub fn get(&self, seq: u64) -> Option<&[SceneContact]> {
        self.entries
            .iter()
            .rev()
            .find(|(s, _)| *s == seq)
            .map(|(_, keys)| keys.as_slice())
    }
}

/// The newest action's mode and what the estimator made of it.
#[derive(Debug, Clone, PartialEq)]
pub struct ActiveMode {
    /// The action's `seq`.
    pub action_seq: u64,
    /// The action's `stamp_ns`.
    pub action_stamp_ns: u64,
    /// The estimate the action was planned from.
    pub based_on_estimate_seq: u64,
    /// The action's stage.
    pub stage: u32,
    /// The letters as planned.
    pub mode: Mode,
    /// The letters on the wire (copied into every estimate).
    pub wire: ([u8; MAX_MODE_LEN], u8),
    binding: Option<Vec<(SceneContact, ContactMode)>>,
}

impl ActiveMode {
    /// The active mode of a validated action (`None` if its letters do not parse, which a
    /// validated action rules out).
    pub fn from_action(action: &HfvcAction) -> Option<Self> {
        let mode: Mode = action.mode_str().parse().ok()?;
        if mode.is_empty() {
            return None;
        }
        Some(Self {
            action_seq: action.seq,
            action_stamp_ns: action.stamp_ns,
            based_on_estimate_seq: action.based_on_estimate_seq,
            stage: action.stage,
            mode,
            wire: (action.mode, action.mode_len),
            binding: None,
        })
    }

    /// Whether the letters are bound to contacts yet.
    pub fn is_bound(&self) -> bool {
        self.binding.is_some()
    }

    /// The letters for a rebuilt scene, binding first if needed (module docs); `None` when the
    /// mode does not describe the scene.
    pub fn letters_for(&mut self, scene: &ContactScene, history: &ContactHistory) -> Option<Mode> {
        if self.binding.is_none() {
            let planned = history
                .get(self.based_on_estimate_seq)
                .filter(|keys| keys.len() == self.mode.len())
                .or_else(|| {
                    (scene.contacts.len() == self.mode.len()).then_some(&scene.contacts[..])
                })?;
            self.binding = Some(
                planned
                    .iter()
                    .copied()
                    .zip(self.mode.0.iter().copied())
                    .collect(),
            );
        }
        let binding = self.binding.as_ref()?;
        if scene.contacts.is_empty() {
            return None;
        }
        scene
            .contacts
            .iter()
            .map(|key| {
                binding
                    .iter()
                    .find(|(bound, _)| bound == key)
                    .map(|(_, letter)| *letter)
            })
            .collect::<Option<Vec<_>>>()
            .map(Mode)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use sg_geometry::{Pose2, Vector2};
    use sg_mechanics::{Contact, Scene};

    fn table(vertex: usize) -> SceneContact {
        SceneContact::VertexOnSegment { vertex, segment: 0 }
    }

    fn finger(edge: usize) -> SceneContact {
        SceneContact::FingerOnEdge { edge }
    }

    fn scene_with(contacts: Vec<SceneContact>) -> ContactScene {
        let contact = Contact {
            point: Vector2::zeros(),
            normal: Vector2::new(0.0, 1.0),
            mu: 0.5,
        };
        let env = contacts.iter().filter(|k| k.is_environment()).count();
        ContactScene {
            scene: Scene {
                name: "pairs".into(),
                description: None,
                env_contacts_in_world: vec![contact; env],
                hand_contacts_in_hand: vec![contact; contacts.len() - env],
                world_from_hand: Pose2::identity(),
                goal: None,
                goal_mode: None,
                force_magnitude: 15.0,
                characteristic_length: 0.15,
            },
            contacts,
        }
    }

    fn active(mode: &str, based_on: u64) -> ActiveMode {
        let parsed: Mode = mode.parse().expect("letters");
        ActiveMode {
            action_seq: 1,
            action_stamp_ns: 1,
            based_on_estimate_seq: based_on,
            stage: 0,
            mode: parsed,
            wire: ([0; MAX_MODE_LEN], 0),
            binding: None,
        }
    }

    fn letters(
        mode: &mut ActiveMode,
        contacts: Vec<SceneContact>,
        h: &ContactHistory,
    ) -> Option<String> {
        mode.letters_for(&scene_with(contacts), h)
            .map(|m| m.to_string())
    }

    #[test]
    fn letters_follow_their_contacts_when_one_lifts_off() {
        let mut mode = active("sff", 0);
        let h = ContactHistory::new(4);
        // e1 the right corner (vertex 1), e2 the left corner (vertex 0), the finger on edge 2.
        let full = vec![table(1), table(0), finger(2)];
        assert_eq!(letters(&mut mode, full, &h).as_deref(), Some("sff"));
        // The right corner left the tolerance: "ff" for the left corner and the finger.
        let lifted = vec![table(0), finger(2)];
        assert_eq!(letters(&mut mode, lifted, &h).as_deref(), Some("ff"));
        // A contact the mode never saw: no letters.
        let new = vec![table(0), table(3), finger(2)];
        assert_eq!(letters(&mut mode, new, &h), None);
    }

    #[test]
    fn the_planned_estimate_decides_the_binding() {
        let mut h = ContactHistory::new(2);
        h.push(7, vec![table(0), finger(2)]);
        h.push(8, vec![table(5)]);
        let mut mode = active("lf", 7);
        // Now a three-contact scene: the binding comes from estimate 7, not from this scene.
        assert_eq!(
            letters(&mut mode, vec![table(0), table(1), finger(2)], &h),
            None
        );
        assert!(mode.is_bound());
        assert_eq!(
            letters(&mut mode, vec![table(0), finger(2)], &h).as_deref(),
            Some("lf")
        );
        // Capacity 2: pushing a third forgets estimate 7.
        h.push(9, vec![]);
        assert!(h.get(7).is_none() && h.get(9).is_some());
    }

    #[test]
    fn an_unbindable_mode_falls_back_by_contacts() {
        let mut mode = active("sff", 42);
        let h = ContactHistory::new(4);
        assert_eq!(letters(&mut mode, vec![table(0), finger(2)], &h), None);
        assert!(!mode.is_bound());
        assert_eq!(MotionRule::fallback(1, 1), MotionRule::HeldByEnvironment);
        assert_eq!(MotionRule::fallback(0, 1), MotionRule::CarriedByHand);
        assert_eq!(MotionRule::fallback(0, 0), MotionRule::Untouched);
    }
}
