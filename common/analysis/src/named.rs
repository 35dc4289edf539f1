//! Named values printed as a JSON object in a given order (`{"hand0.x": 0.01, "env1.x": …}`).
//! `serde_json::Value` objects sort their keys; a report should keep the order the user gave.

use serde::Serialize;
use serde::ser::SerializeMap;

/// `(name, value)` pairs serialized as one JSON object, in order. Non-finite values print as
/// `null`.
#[derive(Debug, Clone, PartialEq)]
pub struct Named(pub Vec<(String, f64)>);

impl Serialize for Named {
    fn serialize<S: serde::Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let mut map = serializer.serialize_map(Some(self.0.len()))?;
        for (name, value) in &self.0 {
            map.serialize_entry(name, &value.is_finite().then_some(*value))?;
        }
        map.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keeps_the_given_order() {
        let named = Named(vec![("z".into(), 1.0), ("a".into(), f64::NAN)]);
        assert_eq!(
            serde_json::to_string(&named).expect("serializes"),
            r#"{"z":1.0,"a":null}"#
        );
    }
}
