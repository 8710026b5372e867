//! Dotted-key edits of a scenario (`robot.mass = 2`), the one way every front end (Python's
//! `with_values`, the keyword arguments, sweeps) changes a scenario.

use serde::Deserialize;

use super::{RobotKind, Scenario};
use crate::error::{Error, Result};

/// The sections whose keys depend on their `kind` (the other kinds, `controller.kind` say,
/// are one value among the section's).
const KIND_SECTIONS: [&str; 2] = ["reference", "planner"];

/// Keys of a section selected by kind that every kind has: a new kind keeps them.
const SHARED_KEYS: [(&str, &str); 2] = [("planner", "chart"), ("planner", "frame")];

/// Keys that only one value of a selector uses: a new value of the selector drops them unless
/// the same edit sets them (a scenario tuned for rk45 can be switched to rk4 in one edit, an
/// integral controller to a neural one).
const SELECTED_KEYS: [(&str, &str, &[&str]); 3] = [
    ("simulation", "integrator", &["rtol", "atol"]),
    ("controller", "kind", &["ki", "model"]),
    ("controller", "switching", &["boundary"]),
];

/// The unicycle's keys that a car does not have: its half axle, sensor model and noise.
const UNICYCLE_ONLY: [&str; 5] = [
    "robot.half_axle",
    "nominal.half_axle",
    "robot.sensor",
    "robot.disturbance.noise_amplitude",
    "robot.disturbance.noise_bandwidth",
];

/// Whether the dotted `key` is (in) one of the [`UNICYCLE_ONLY`] keys.
fn unicycle_only(key: &str) -> bool {
    UNICYCLE_ONLY.iter().any(|u| {
        key == *u
            || key
                .strip_prefix(u)
                .is_some_and(|rest| rest.starts_with('.'))
    })
}

/// The keys that a new value at `key` drops, with their section.
fn selected_keys(key: &str) -> Option<(&'static str, &'static str, &'static [&'static str])> {
    SELECTED_KEYS
        .into_iter()
        .find(|(section, selector, _)| key.split_once('.') == Some((section, selector)))
}

impl Scenario {
    /// A copy with the dotted keys set, e.g. `[("robot.mass", 2.0)]`, validated as a file is.
    ///
    /// Setting `reference.kind` or `planner.kind` to a new kind starts that section afresh, so
    /// the other keys given for it are the new kind's; `controller.kind` is one value of its
    /// section (the gains and switching stay). A new value of a key that selects what uses
    /// some others drops those others unless they are given too: `simulation.integrator`
    /// drops `rtol` and `atol`, `controller.kind` drops `ki` and `model`,
    /// `controller.switching` drops `boundary`. A new `robot.kind` starts from that robot's
    /// default scenario ([`Scenario::default_for`]), the other keys of the same call set on
    /// it. A section given as a whole table is merged
    /// into the section, key by key (with a new `kind`, it replaces it). A whole number where the scenario holds
    /// an integer is that integer.
    ///
    /// # Errors
    ///
    /// [`Error::Invalid`] naming the key that is not a section, or whatever the edited scenario
    /// fails validation with.
    pub fn with_values(
        &self,
        items: impl IntoIterator<Item = (String, toml::Value)>,
    ) -> Result<Scenario> {
        let mut items: Vec<_> = items.into_iter().collect();
        // a new robot starts from its own defaults (the car's reference, gains and start)
        let kind = items
            .iter()
            .rev()
            .find_map(|(key, value)| match key.as_str() {
                "robot.kind" => Some(value.clone()),
                "robot" => value.get("kind").cloned(),
                _ => None,
            });
        let new_kind = kind
            .and_then(|k| RobotKind::deserialize(k).ok())
            .filter(|k| *k != self.robot.kind);
        let base = new_kind.map(Scenario::default_for);
        // what only the unicycle has is refused on a car whatever its value (the car's own
        // value of a scenario leaves these keys out, so one given here is the user's)
        if new_kind.unwrap_or(self.robot.kind) == RobotKind::Car {
            for (key, value) in &items {
                let mut keys = vec![key.clone()];
                if let toml::Value::Table(t) = value {
                    keys.extend(
                        super::defaults::leaves(t.clone())
                            .into_iter()
                            .map(|(k, _)| format!("{key}.{k}")),
                    );
                }
                if let Some(k) = keys.iter().find(|k| unicycle_only(k)) {
                    return Err(Error::Invalid {
                        field: k.clone(),
                        reason: "is the unicycle's (the car has no such model yet); remove it"
                            .into(),
                    });
                }
            }
        }
        let mut v = base.as_ref().unwrap_or(self).to_value()?;
        // a section whose keys depend on its kind starts afresh with a new kind (an arc has no
        // radius of its own, Kanayama's law no r1); so its kind goes first, its keys after it
        let fresh_section = |key: &str| {
            key.strip_suffix(".kind")
                .filter(|section| KIND_SECTIONS.contains(section))
                .map(str::to_owned)
        };
        items.sort_by_key(|(k, _)| (fresh_section(k).is_none(), selected_keys(k).is_none()));
        for (key, value) in items {
            if let Some(section) = fresh_section(&key) {
                let old = v.get(section.as_str()).and_then(|t| t.get("kind")).cloned();
                if old.as_ref() != Some(&value) {
                    let mut fresh = toml::map::Map::new();
                    fresh.insert("kind".into(), value);
                    // keys every kind of the section has (the planner's chart and frame)
                    let shared = v.get(section.as_str()).and_then(|t| t.as_table());
                    for key in SHARED_KEYS.iter().filter(|(s, _)| *s == section) {
                        if let Some(x) = shared.and_then(|t| t.get(key.1)) {
                            fresh.insert(key.1.into(), x.clone());
                        }
                    }
                    set_dotted(&mut v, &section, toml::Value::Table(fresh))?;
                }
                continue;
            }
            if let Some((section, selector, keys)) = selected_keys(&key) {
                let table = v.get_mut(section).and_then(|t| t.as_table_mut());
                if let Some(table) = table {
                    if table.get(selector) != Some(&value) {
                        for k in keys {
                            table.remove(*k);
                        }
                    }
                }
            }
            set_dotted(&mut v, &key, value)?;
        }
        Scenario::from_whole_value(v)
    }
}

/// Merge `new` into `old`: tables key by key, recursively; any other value replaces the old.
fn merge(old: &mut toml::Table, new: toml::Table) {
    for (key, value) in new {
        match (old.get_mut(&key), value) {
            (Some(toml::Value::Table(o)), toml::Value::Table(n))
                if n.get("kind").is_none_or(|k| o.get("kind") == Some(k)) =>
            {
                merge(o, n)
            }
            (_, value) => {
                old.insert(key, value);
            }
        }
    }
}

/// Set `value` at the dotted `key` of a scenario table, creating the last level if needed.
fn set_dotted(root: &mut toml::Value, key: &str, value: toml::Value) -> Result<()> {
    let parts: Vec<&str> = key.split('.').collect();
    let mut node = root;
    for (i, part) in parts.iter().enumerate() {
        let table = node.as_table_mut().ok_or_else(|| Error::Invalid {
            field: key.into(),
            reason: format!("{} is not a section", parts[..i].join(".")),
        })?;
        if i + 1 == parts.len() {
            let value = match (table.get(*part), value) {
                // a whole number where the scenario holds an integer (a numpy float from a
                // sweep, say) is that integer
                (Some(toml::Value::Integer(_)), toml::Value::Float(f))
                    if f.fract() == 0.0 && f.abs() < 9.0e15 =>
                {
                    toml::Value::Integer(f as i64)
                }
                // a table given for a section is merged into it, key by key (the keys it does
                // not give keep their values); with a new kind, it replaces the section
                (Some(toml::Value::Table(old)), toml::Value::Table(new))
                    if new.get("kind").is_none_or(|k| old.get("kind") == Some(k)) =>
                {
                    let mut merged = old.clone();
                    merge(&mut merged, new);
                    toml::Value::Table(merged)
                }
                (_, value) => value,
            };
            table.insert((*part).to_string(), value);
            return Ok(());
        }
        node = table
            .entry((*part).to_string())
            .or_insert_with(|| toml::Value::Table(Default::default()));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn float(x: f64) -> toml::Value {
        toml::Value::Float(x)
    }

    fn text(x: &str) -> toml::Value {
        toml::Value::String(x.into())
    }

    #[test]
    fn a_new_integrator_drops_the_tolerances_of_the_old_one() {
        let rk45 = Scenario::paper()
            .with_values([
                ("simulation.integrator".to_string(), text("rk45")),
                ("controller.switching".to_string(), text("boundary")),
                ("simulation.rtol".to_string(), float(1e-9)),
            ])
            .unwrap();
        assert_eq!(rk45.simulation.rtol, Some(1e-9));
        let rk4 = rk45
            .with_values([("simulation.integrator".to_string(), text("rk4"))])
            .unwrap();
        assert_eq!((rk4.simulation.rtol, rk4.simulation.atol), (None, None));
        rk4.validate().unwrap();
        // the same integrator again keeps them; a fixed step given with one is refused
        let same = rk45
            .with_values([("simulation.integrator".to_string(), text("rk45"))])
            .unwrap();
        assert_eq!(same.simulation.rtol, Some(1e-9));
        let both = rk45.with_values([
            ("simulation.rtol".to_string(), float(1e-7)),
            ("simulation.integrator".to_string(), text("rk4")),
        ]);
        let e = both.and_then(|s| s.validate()).unwrap_err().to_string();
        assert!(e.starts_with("simulation.rtol: "), "{e}");
    }

    #[test]
    fn a_new_controller_kind_or_switching_drops_the_keys_only_the_old_one_used() {
        let integral = Scenario::paper()
            .with_values([
                ("controller.ki".to_string(), float(3.0)),
                ("controller.kind".to_string(), text("integral")),
                ("controller.boundary".to_string(), float(0.1)),
                ("controller.switching".to_string(), text("boundary")),
            ])
            .unwrap();
        assert_eq!(integral.controller.ki, Some(3.0));
        assert_eq!(integral.controller.boundary, Some(0.1));
        let neural = integral
            .with_values([
                ("controller.kind".to_string(), text("neural")),
                ("controller.switching".to_string(), text("sign")),
            ])
            .unwrap();
        assert_eq!(
            (neural.controller.ki, neural.controller.boundary),
            (None, None)
        );
        // set for a kind that does not use them, they are refused, naming the key
        for (key, value) in [
            ("controller.ki", float(3.0)),
            ("controller.boundary", float(0.1)),
        ] {
            let e = Scenario::paper()
                .with_values([(key.to_string(), value)])
                .unwrap_err()
                .to_string();
            assert!(e.starts_with(&format!("{key}: is set but only ")), "{e}");
        }
        let e = Scenario::from_toml_str("[controller]\nmodel = \"nominal\"\n").unwrap_err();
        assert!(e
            .to_string()
            .starts_with("controller.model: is set but only kind = \"computed"));
    }

    #[test]
    fn a_table_is_merged_into_its_section_in_any_order_and_a_new_planner_kind_keeps_the_frame() {
        let mut robot = toml::Table::new();
        robot.insert("inertia".into(), float(1.0));
        let robot = toml::Value::Table(robot);
        for items in [
            vec![
                ("robot.mass".to_string(), float(2.0)),
                ("robot".to_string(), robot.clone()),
            ],
            vec![
                ("robot".to_string(), robot.clone()),
                ("robot.mass".to_string(), float(2.0)),
            ],
        ] {
            let s = Scenario::paper().with_values(items).unwrap();
            assert_eq!((s.robot.mass, s.robot.inertia), (2.0, 1.0));
        }
        let frame = toml::Value::Array(vec![float(1.0), float(2.0), float(0.3)]);
        let s = Scenario::paper()
            .with_values([("planner.frame".to_string(), frame.clone())])
            .unwrap()
            .with_values([("planner.kind".to_string(), text("kanayama"))])
            .unwrap();
        assert_eq!(
            toml::Value::try_from(&s).unwrap()["planner"]["frame"],
            frame
        );
    }

    #[test]
    fn a_key_below_a_value_names_the_key() {
        let e = Scenario::paper()
            .with_values([("robot.mass.x".to_string(), float(1.0))])
            .unwrap_err();
        assert_eq!(e.to_string(), "robot.mass.x: robot.mass is not a section");
    }

    #[test]
    fn a_new_reference_kind_starts_its_section_afresh_the_same_kind_keeps_it() {
        let radius = |s: &Scenario| match s.reference {
            crate::scenario::ReferenceSpec::Circle { radius, .. } => Some(radius),
            _ => None,
        };
        let three = Scenario::paper()
            .with_values([("reference.radius".to_string(), float(3.0))])
            .unwrap();
        let same = three
            .with_values([("reference.kind".to_string(), text("circle"))])
            .unwrap();
        assert_eq!(radius(&same), Some(3.0));
        // the circle's radius is not an arc's key: a new kind does not carry it over
        let arc = three
            .with_values([("reference.kind".to_string(), text("arc"))])
            .unwrap();
        assert_eq!(radius(&arc), None);
        arc.validate().unwrap();
    }
}
