//! Did the contact mode the planner chose actually happen? The simulator's truth lists its
//! contacts with feature ids (which object vertex or edge against which environment segment or
//! hand feature) and a windowed mode letter each; the planner's mode has one letter per contact
//! of the scene it built. The two are compared contact by contact, matched by feature id, so a
//! contact that appears in one list only does not shift the others.
//!
//! Which contacts the planner's letters belong to comes from a [`SceneContacts`] source: the
//! scene builder run on the truth's poses. Without one the comparison falls back to the
//! letters in order ([`MatchMethod::Positional`]), which is right exactly when both sides list
//! the same contacts in the same order (environment contacts first, then the hand's).

use sg_msgs::{ContactBody, ObjectFeature, SimTruth, TruthContact};

/// A contact named by the features that touch: the same in the truth and in the planner's
/// scene.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct ContactId {
    /// The body touching the object.
    pub body: ContactBody,
    /// Whether an object vertex or an object edge is in contact.
    pub object_feature: ObjectFeature,
    /// The vertex or edge index.
    pub object_index: u8,
    /// The environment segment, or the hand feature (0 the finger or palm segment, 1 / 2 the
    /// palm's start / end point against an edge).
    pub other_index: u8,
}

impl ContactId {
    /// The id of a truth contact (`None` for a slot with invalid codes).
    #[must_use]
    pub fn of_truth(contact: &TruthContact) -> Option<Self> {
        Some(Self {
            body: ContactBody::try_from(contact.body).ok()?,
            object_feature: ObjectFeature::try_from(contact.object_feature).ok()?,
            object_index: contact.object_feature_index,
            other_index: contact.other_feature_index,
        })
    }
}

/// The contacts of the scene the planner would build at a configuration, in the order of its
/// mode letters (environment contacts first, then the hand's).
pub trait SceneContacts {
    /// The contacts at `world_from_object` and `world_from_hand` (`[x_m, y_m, theta_rad]` in
    /// the task plane) during `stage`; `None` when no scene can be built there.
    fn contacts(
        &self,
        stage: u32,
        world_from_object: [f64; 3],
        world_from_hand: [f64; 3],
    ) -> Option<Vec<ContactId>>;
}

/// How truth and plan were compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum MatchMethod {
    /// Contact by contact, matched by feature id.
    FeatureIds,
    /// Letter by letter in list order (no scene source).
    Positional,
}

/// Whether the truth's mode agrees with `planner_mode` (one letter per contact of
/// `planner_contacts`): every planner contact the truth lists has the same letter, every
/// planner contact the truth does not list is separating (`s`), and every truth contact the
/// planner does not know is separating.
#[must_use]
pub fn agree_by_feature(
    planner_mode: &str,
    planner_contacts: &[ContactId],
    truth: &SimTruth,
) -> bool {
    let letters = planner_mode.as_bytes();
    if letters.len() != planner_contacts.len() {
        return false;
    }
    let truth_contacts: Vec<(Option<ContactId>, u8)> = truth
        .used_contacts()
        .iter()
        .map(|c| (ContactId::of_truth(c), c.letter))
        .collect();
    let planned_ok =
        planner_contacts.iter().zip(letters).all(|(id, &letter)| {
            match truth_contacts.iter().find(|(t, _)| t.as_ref() == Some(id)) {
                Some(&(_, truth_letter)) => truth_letter == letter,
                None => letter == b's',
            }
        });
    let unplanned_ok = truth_contacts
        .iter()
        .all(|(id, letter)| *letter == b's' || id.is_some_and(|id| planner_contacts.contains(&id)));
    planned_ok && unplanned_ok
}

/// Whether the truth's mode string equals `planner_mode` letter for letter.
#[must_use]
pub fn agree_by_position(planner_mode: &str, truth: &SimTruth) -> bool {
    !planner_mode.is_empty() && truth.mode_str() == planner_mode
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use sg_msgs::MAX_TRUTH_CONTACTS;

    pub(crate) fn id(body: ContactBody, vertex: u8, other: u8) -> ContactId {
        ContactId {
            body,
            object_feature: ObjectFeature::Vertex,
            object_index: vertex,
            other_index: other,
        }
    }

    /// A truth with the given contacts and letters.
    pub(crate) fn truth(contacts: &[(ContactId, u8)]) -> SimTruth {
        let mut t = SimTruth {
            seq: 1,
            stamp_ns: 1,
            tick: 0,
            object_pose_in_plane: [0.0; 3],
            hand_pose_in_plane: [0.0; 3],
            flange_pose_in_plane: [0.0; 3],
            contacts: [TruthContact::EMPTY; MAX_TRUTH_CONTACTS],
            contact_count: 0,
            mode: [0; 16],
            mode_len: 0,
            solver_status: 1,
        };
        for (k, (cid, letter)) in contacts.iter().enumerate() {
            t.contacts[k] = TruthContact {
                body: cid.body.as_u8(),
                object_feature: cid.object_feature.as_u8(),
                object_feature_index: cid.object_index,
                other_feature_index: cid.other_index,
                letter: *letter,
                ..TruthContact::EMPTY
            };
            t.mode[k] = *letter;
        }
        t.contact_count = contacts.len() as u8;
        t.mode_len = contacts.len() as u8;
        t
    }

    #[test]
    fn the_same_contacts_in_another_order_agree() {
        let (e0, e1, h) = (
            id(ContactBody::Environment, 0, 0),
            id(ContactBody::Environment, 1, 0),
            id(ContactBody::Hand, 3, 0),
        );
        let t = truth(&[(e1, b's'), (e0, b'f'), (h, b'f')]);
        assert!(agree_by_feature("fsf", &[e0, e1, h], &t));
        assert!(!agree_by_feature("sff", &[e0, e1, h], &t));
        assert!(!agree_by_position("fsf", &t));
        assert!(agree_by_position("sff", &t));
    }

    #[test]
    fn missing_contacts_must_be_separating_on_both_sides() {
        let (e0, e1, h) = (
            id(ContactBody::Environment, 0, 0),
            id(ContactBody::Environment, 1, 0),
            id(ContactBody::Hand, 3, 0),
        );
        // The planner's e1 is separating and the truth does not list it: agreement.
        let t = truth(&[(e0, b'f'), (h, b'f')]);
        assert!(agree_by_feature("fsf", &[e0, e1, h], &t));
        // The planner's e1 is fixed but gone in truth: no agreement.
        assert!(!agree_by_feature("fff", &[e0, e1, h], &t));
        // A truth contact the planner does not know: fine when separating, not otherwise.
        let t = truth(&[(e0, b'f'), (e1, b's'), (h, b'f')]);
        assert!(agree_by_feature("ff", &[e0, h], &t));
        let t = truth(&[(e0, b'f'), (e1, b'l'), (h, b'f')]);
        assert!(!agree_by_feature("ff", &[e0, h], &t));
        // Letters and contacts of different lengths never agree.
        assert!(!agree_by_feature("f", &[e0, h], &t));
    }
}
