//! The `<disable_collisions>` of an SRDF (MoveIt's semantic robot description): the link pairs
//! its Setup Assistant, or a person, decided never to check, each with its reason.

use std::path::Path;

use crate::SetupError;

/// One `<disable_collisions link1="…" link2="…" reason="…"/>`.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct DisabledPair {
    /// `link1`.
    pub a: String,
    /// `link2`.
    pub b: String,
    /// `reason` (`Adjacent`, `Never`, `Default`, `User`, …; empty if absent).
    pub reason: String,
}

impl DisabledPair {
    /// Whether it names the links `x` and `y`, in either order.
    pub fn names(&self, x: &str, y: &str) -> bool {
        (self.a == x && self.b == y) || (self.a == y && self.b == x)
    }
}

/// The disabled pairs of the SRDF file at `path`.
pub fn disabled_pairs(path: &Path) -> Result<Vec<DisabledPair>, SetupError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| SetupError::Urdf {
        file: file.clone(),
        why: e.to_string(),
    })?;
    parse(&text).map_err(|why| SetupError::Urdf { file, why })
}

/// The disabled pairs of an SRDF's text.
pub fn parse(text: &str) -> Result<Vec<DisabledPair>, String> {
    let document = roxmltree::Document::parse(text).map_err(|e| e.to_string())?;
    let root = document.root_element();
    if root.tag_name().name() != "robot" {
        return Err(format!(
            "the root element is <{}>, not <robot>",
            root.tag_name().name()
        ));
    }
    root.children()
        .filter(|n| n.has_tag_name("disable_collisions"))
        .map(|n| {
            let attribute = |name: &str| {
                n.attribute(name).map(str::to_owned).ok_or_else(|| {
                    let line = document.text_pos_at(n.range().start).row;
                    format!("line {line}: <disable_collisions> without {name}")
                })
            };
            Ok(DisabledPair {
                a: attribute("link1")?,
                b: attribute("link2")?,
                reason: n.attribute("reason").unwrap_or_default().to_owned(),
            })
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_the_pairs_and_names_a_missing_attribute() {
        let text = r#"<?xml version="1.0"?>
<robot name="arm">
  <group name="arm"><chain base_link="base" tip_link="tool"/></group>
  <disable_collisions link1="base" link2="upper" reason="Adjacent"/>
  <disable_collisions link1="upper" link2="hand" reason="Never"/>
  <disable_collisions link1="hand" link2="base"/>
</robot>"#;
        let pairs = parse(text).unwrap();
        assert_eq!(pairs.len(), 3);
        assert_eq!(pairs[1].reason, "Never");
        assert_eq!(pairs[2].reason, "");
        assert!(pairs[2].names("base", "hand") && pairs[2].names("hand", "base"));
        assert!(!pairs[0].names("base", "hand"));
        let missing = r#"<robot name="a">
<disable_collisions link1="x"/></robot>"#;
        let error = parse(missing).unwrap_err();
        assert!(
            error.contains("line 2") && error.contains("link2"),
            "{error}"
        );
        assert!(parse("<group/>").unwrap_err().contains("not <robot>"));
        assert!(parse("<robot").is_err());
    }
}
