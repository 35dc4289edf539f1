//! Named geometry parameters of a scene (`ALGORITHMS.md` §10.1): what Algorithm 2 optimizes
//! and `sg sweep` varies. A parameter is written as `env0.x`, `env1.y`, `hand0.x`, `hand2.mu`:
//! the list (`env` in the world frame, `hand` in the hand frame), the 0-based contact index,
//! and the coordinate of its point (m) or its friction coefficient.

use std::fmt;
use std::str::FromStr;

use thiserror::Error;

use crate::scene::{self, Contact, Scene, SceneError};

/// Which contact list.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Body {
    /// `env_contacts_in_world`.
    Env,
    /// `hand_contacts_in_hand`.
    Hand,
}

/// Which quantity of the contact.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Quantity {
    /// x of the contact point (m).
    X,
    /// y of the contact point (m).
    Y,
    /// Friction coefficient.
    Mu,
}

/// One scalar of a scene's contact geometry.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Parameter {
    /// The contact list.
    pub body: Body,
    /// 0-based index in that list.
    pub contact: usize,
    /// The quantity.
    pub quantity: Quantity,
}

/// A parameter name that does not parse or does not exist in the scene.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum ParameterError {
    /// Not of the form `env<i>.x|y|mu` or `hand<i>.x|y|mu`.
    #[error(
        "parameter {0:?}: expected env<i>.x, env<i>.y, env<i>.mu, hand<i>.x, hand<i>.y or hand<i>.mu"
    )]
    Syntax(String),
    /// The contact index is past the end of its list.
    #[error("parameter {name}: the scene has {count} {list} contacts")]
    NoSuchContact {
        /// The parameter as written.
        name: String,
        /// `env` or `hand`.
        list: &'static str,
        /// How many contacts the list has.
        count: usize,
    },
    /// A value that would make the scene invalid: the rule a scene file holds the same number
    /// to (finite, a coordinate within the workspace bound, a friction coefficient from 0 to
    /// 10).
    #[error("parameter {name}: {source}")]
    InvalidValue {
        /// The parameter as written.
        name: String,
        /// The rule the value breaks, naming the scene field it would set (boxed: a scene
        /// error is large, a parameter error travels in every sweep result).
        source: Box<SceneError>,
    },
}

impl fmt::Display for Parameter {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let list = match self.body {
            Body::Env => "env",
            Body::Hand => "hand",
        };
        let quantity = match self.quantity {
            Quantity::X => "x",
            Quantity::Y => "y",
            Quantity::Mu => "mu",
        };
        write!(f, "{list}{}.{quantity}", self.contact)
    }
}

impl FromStr for Parameter {
    type Err = ParameterError;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        let syntax = || ParameterError::Syntax(s.to_owned());
        let (head, quantity) = s.split_once('.').ok_or_else(syntax)?;
        let (body, index) = if let Some(i) = head.strip_prefix("env") {
            (Body::Env, i)
        } else if let Some(i) = head.strip_prefix("hand") {
            (Body::Hand, i)
        } else {
            return Err(syntax());
        };
        if index.is_empty() || !index.bytes().all(|b| b.is_ascii_digit()) {
            return Err(syntax());
        }
        let contact = index.parse().map_err(|_| syntax())?;
        let quantity = match quantity {
            "x" => Quantity::X,
            "y" => Quantity::Y,
            "mu" => Quantity::Mu,
            _ => return Err(syntax()),
        };
        Ok(Parameter {
            body,
            contact,
            quantity,
        })
    }
}

impl Parameter {
    fn list<'a>(&self, scene: &'a Scene) -> &'a [Contact] {
        match self.body {
            Body::Env => &scene.env_contacts_in_world,
            Body::Hand => &scene.hand_contacts_in_hand,
        }
    }

    /// Checks that the parameter exists in `scene`.
    ///
    /// # Errors
    /// [`ParameterError::NoSuchContact`].
    pub fn check(&self, scene: &Scene) -> Result<(), ParameterError> {
        let count = self.list(scene).len();
        if self.contact < count {
            Ok(())
        } else {
            Err(ParameterError::NoSuchContact {
                name: self.to_string(),
                list: match self.body {
                    Body::Env => "env",
                    Body::Hand => "hand",
                },
                count,
            })
        }
    }

    /// The parameter's value in `scene`.
    ///
    /// # Errors
    /// [`ParameterError::NoSuchContact`].
    pub fn get(&self, scene: &Scene) -> Result<f64, ParameterError> {
        self.check(scene)?;
        let c = &self.list(scene)[self.contact];
        Ok(match self.quantity {
            Quantity::X => c.point.x,
            Quantity::Y => c.point.y,
            Quantity::Mu => c.mu,
        })
    }

    /// Sets the parameter in `scene`.
    ///
    /// # Errors
    /// [`ParameterError::NoSuchContact`], or [`ParameterError::InvalidValue`] for a value a
    /// scene file could not hold either: not finite, a coordinate beyond the workspace bound,
    /// a friction coefficient below 0 or above 10 (the scene is left unchanged).
    pub fn set(&self, scene: &mut Scene, value: f64) -> Result<(), ParameterError> {
        self.check(scene)?;
        let (list, index) = match self.body {
            Body::Env => ("env_contacts", self.contact),
            Body::Hand => ("hand_contacts", self.contact),
        };
        let checked = match self.quantity {
            Quantity::X => scene::coordinate(|| format!("{list}[{index}].p[0]"), value),
            Quantity::Y => scene::coordinate(|| format!("{list}[{index}].p[1]"), value),
            Quantity::Mu => scene::friction(|| format!("{list}[{index}].mu"), value),
        };
        checked.map_err(|source| ParameterError::InvalidValue {
            name: self.to_string(),
            source: Box::new(source),
        })?;
        let list = match self.body {
            Body::Env => &mut scene.env_contacts_in_world,
            Body::Hand => &mut scene.hand_contacts_in_hand,
        };
        let c = &mut list[self.contact];
        match self.quantity {
            Quantity::X => c.point.x = value,
            Quantity::Y => c.point.y = value,
            Quantity::Mu => c.mu = value,
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip() {
        for name in ["env0.x", "env12.y", "hand0.mu", "hand3.x"] {
            let p: Parameter = name.parse().expect("valid");
            assert_eq!(p.to_string(), name);
        }
        for bad in [
            "env.x", "envx.x", "hand0", "hand0.z", "table0.x", "env-1.x", "env0.x.y",
        ] {
            assert!(
                matches!(bad.parse::<Parameter>(), Err(ParameterError::Syntax(_))),
                "{bad}"
            );
        }
    }
}
