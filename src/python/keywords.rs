//! Keyword overrides of a scenario (`Simulator(mass=2.0)`, `Controller(k1=5)`): one table of
//! keywords and the scenario keys they set, shared by every class built from a scenario.

use pyo3::exceptions::{PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use super::convert::{py_to_toml, real_number, real_vec, type_name};
use super::errors::to_py;
use super::scenario::{set_values, PyScenario};
use crate::error::Error;
use crate::scenario::Scenario;

/// The keyword arguments of `Simulator`, `Plant` and `Controller` and the scenario keys they set.
const KEYWORDS: [(&str, &str); 27] = [
    ("mass", "robot.mass"),
    ("inertia", "robot.inertia"),
    ("wheel_radius", "robot.wheel_radius"),
    ("half_axle", "robot.half_axle"),
    ("wheelbase", "robot.wheelbase"),
    ("steering_inertia", "robot.steering_inertia"),
    ("radius", "reference.radius"),
    ("rate", "reference.rate"),
    ("q1", "planner.q1"),
    ("q2", "planner.q2"),
    ("r1", "planner.r1"),
    ("r2", "planner.r2"),
    ("k1", "controller.k1"),
    ("k2", "controller.k2"),
    ("ki", "controller.ki"),
    ("gamma", "controller.gamma"),
    ("leakage", "controller.leakage"),
    ("boundary", "controller.boundary"),
    ("centers", "controller.network.centers"),
    ("width", "controller.network.width"),
    ("input_map", "controller.network.input"),
    ("q0", "initial.q"),
    ("v0", "initial.v"),
    ("integrator", "simulation.integrator"),
    ("disturbance_amplitude", "robot.disturbance.amplitude"),
    ("disturbance_frequency", "robot.disturbance.frequency"),
    ("disturbance_phase", "robot.disturbance.phase"),
];

/// Keywords whose value is an array of real numbers (checked by [`real_vec`]), with the
/// length it must have (None: any).
const ARRAY_KEYWORDS: [(&str, Option<usize>); 7] = [
    ("q2", None), // n - 1 entries: the scenario checks them for its robot
    ("centers", None),
    ("q0", None), // the robot's n entries, checked by the scenario
    ("v0", Some(2)),
    ("disturbance_amplitude", Some(2)),
    ("disturbance_frequency", Some(2)),
    ("disturbance_phase", Some(2)),
];

/// The scenario with the Simulator's keyword overrides applied.
pub(crate) fn with_keywords(
    who: &str,
    base: &Scenario,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scenario> {
    let Some(overrides) = overrides else {
        return Ok(base.clone());
    };
    let mut items = Vec::new();
    for (k, x) in overrides.iter() {
        let kw: String = k.extract()?;
        let key = KEYWORDS
            .iter()
            .find(|(name, _)| *name == kw)
            .map(|(_, key)| *key)
            .ok_or_else(|| {
                // the boundary layer's width has one name, the scenario's
                let hint = if kw == "boundary_layer" {
                    " (the boundary layer's width is `boundary`, as controller.boundary)"
                } else {
                    ""
                };
                PyTypeError::new_err(format!(
                    "{who}() got an unexpected keyword argument '{kw}'{hint}"
                ))
            })?;
        if x.is_none() {
            continue; // None leaves the scenario's value
        }
        let value = if let Some((_, len)) = ARRAY_KEYWORDS.iter().find(|(name, _)| *name == kw) {
            let v = real_vec(&kw, &x)?;
            if let Some(expected) = *len {
                if v.len() != expected {
                    return Err(to_py(Error::Length {
                        field: kw,
                        expected,
                        got: v.len(),
                    }));
                }
            }
            toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())
        } else if kw == "input_map" || kw == "integrator" {
            py_to_toml(&x, &kw)?
        } else if (kw == "k1" || kw == "k2") && real_number(&x)?.is_none() {
            // a gain per channel, [u1 channel, u2 channel]
            let v = real_vec(&kw, &x).map_err(|_| {
                PyTypeError::new_err(format!(
                    "{kw} must be a real number (both channels) or two ([u1 channel, u2 \
                     channel]), got {}",
                    type_name(&x)
                ))
            })?;
            if v.len() != 2 {
                return Err(to_py(Error::Length {
                    field: kw,
                    expected: 2,
                    got: v.len(),
                }));
            }
            toml::Value::Array(v.into_iter().map(toml::Value::Float).collect())
        } else {
            let v = real_number(&x)?.ok_or_else(|| {
                PyTypeError::new_err(format!("{kw} must be a real number, got {}", type_name(&x)))
            })?;
            toml::Value::Float(v)
        };
        if kw == "boundary" {
            items.push((
                "controller.switching".to_string(),
                toml::Value::String("boundary".into()),
            ));
        }
        items.push((key.to_string(), value));
    }
    set_values(base, items).map_err(|e| name_keyword(e.value(overrides.py()).to_string()))
}

/// Name the keyword next to the scenario key in a message, e.g.
/// "q0 (initial.q): expected 3 values".
pub(crate) fn name_keyword(msg: String) -> PyErr {
    for (kw, key) in KEYWORDS {
        if !key.ends_with(kw) && msg.starts_with(key) {
            return PyValueError::new_err(msg.replacen(key, &format!("{kw} ({key})"), 1));
        }
    }
    PyValueError::new_err(msg)
}

/// The `scenario` argument of a class built from a scenario: None (the paper), a `Scenario`,
/// or the path of a TOML file; then the keyword overrides; then the whole scenario is checked
/// (every key, not only those of the part being built), so `.scenario` is always valid.
pub(crate) fn scenario_arg(
    who: &str,
    scenario: Option<&Bound<'_, PyAny>>,
    overrides: Option<&Bound<'_, PyDict>>,
) -> PyResult<Scenario> {
    let base = match scenario {
        None => Scenario::paper(),
        Some(obj) if obj.is_none() => Scenario::paper(),
        Some(obj) => {
            if let Ok(s) = obj.cast::<PyScenario>() {
                s.borrow().inner.clone()
            } else if let Ok(path) = obj.extract::<std::path::PathBuf>() {
                super::scenario::scenario_file(obj.py(), &path)?
            } else {
                return Err(PyTypeError::new_err(format!(
                    "scenario must be a Scenario, the path of a TOML file, a shipped scenario's name or None, got {}",
                    type_name(obj)
                )));
            }
        }
    };
    let s = with_keywords(who, &base, overrides)?;
    let built = match (s.is_car(), who) {
        // the controller alone runs in any mode
        (true, "Controller") => s.build_car_controller().map(|_| ()),
        (true, _) => s.build_car().map(|_| ()),
        (false, _) => s.build().map(|_| ()),
    };
    built.map_err(|e| name_keyword(e.to_string()))?;
    Ok(s)
}
