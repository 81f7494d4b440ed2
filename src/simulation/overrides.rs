//! Parameter changes of a vehicle definition from the command line: `dycurv run --set
//! PATH=VALUE` and `dycurv batch --vary PATH=V1,V2,...`; paths starting `scenario.` change the
//! scenario file's numbers instead (`scenario.speed`, `scenario.track.sections.1.length`),
//! for `run` and `batch`.
//!
//! `PATH` names a number of the model file by its field names, joined by dots, as the model
//! file reference (`models/README.md`) spells them: `truck.primary.kx`,
//! `wheelset.contact.mu_flange`, `rails.stiffness`, `carbody.weight`. An enum's fields are
//! reached through it (`truck.secondary.yaw.breakaway`, the variant in use being implied), a
//! list's entries by index or by their `name` (`trucks.truck1.station` or `trucks.0.station`),
//! a fixed-size array's by index (`truck.steering.g.0` for `G1`). The value is in the model
//! file's unit system, as the number it replaces; the changed definition goes through the same
//! checks as the file (a negative mass is refused naming the field).

use super::scenario::Scenario;
use crate::error::CliError;
use dycurv_rail::vehicle::VehicleDef;
use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;
use std::path::Path;

/// Paths starting with this change the scenario, the others the vehicle.
pub const SCENARIO_PREFIX: &str = "scenario.";

/// One number of the model (or, with a `scenario.` path, the scenario) set to a value.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted path of the field (see the module documentation).
    pub path: String,
    /// Its new value, in the model file's units.
    pub value: f64,
}

impl Override {
    /// Whether it changes the scenario (its path starts with [`SCENARIO_PREFIX`]).
    pub fn is_scenario(&self) -> bool {
        self.path.starts_with(SCENARIO_PREFIX)
    }
}

impl std::fmt::Display for Override {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{}={}", self.path, self.value)
    }
}

/// A field of the model definition with the values a batch runs it at.
#[derive(Debug, Clone, PartialEq)]
pub struct Variation {
    /// Dotted path of the field.
    pub path: String,
    /// Its values, in the model file's units.
    pub values: Vec<f64>,
}

/// Parse `PATH=V1,V2,...` (one value or more).
pub fn parse_variation(s: &str) -> Result<Variation, String> {
    let (path, values) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected PATH=VALUE[,VALUE...]"))?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(format!("`{s}`: the field path `{path}` has an empty part"));
    }
    let values = values
        .split(',')
        .map(|v| {
            let v = v.trim();
            match v.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(format!("`{s}`: `{v}` is not a finite number")),
            }
        })
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Variation {
        path: path.to_string(),
        values,
    })
}

/// Parse `PATH=VALUE` (exactly one value).
pub fn parse_override(s: &str) -> Result<Override, String> {
    let v = parse_variation(s)?;
    match v.values[..] {
        [value] => Ok(Override {
            path: v.path,
            value,
        }),
        _ => Err(format!(
            "`{s}`: one value expected (a list of values is `dycurv batch --vary`)"
        )),
    }
}

/// Every combination of the variations' values (the first variation varying slowest), each
/// as the list of overrides it makes; one empty combination when there are no variations.
pub fn combinations(variations: &[Variation]) -> Vec<Vec<Override>> {
    let mut out: Vec<Vec<Override>> = vec![Vec::new()];
    for v in variations {
        out = out
            .into_iter()
            .flat_map(|c| {
                v.values.iter().map(move |&value| {
                    let mut c = c.clone();
                    c.push(Override {
                        path: v.path.clone(),
                        value,
                    });
                    c
                })
            })
            .collect();
    }
    out
}

/// `PATH=VALUE` of each override, as outputs record them.
pub fn labels(overrides: &[Override]) -> Vec<String> {
    overrides.iter().map(|o| o.to_string()).collect()
}

/// Record `overrides` (if any) in an output folder's manifest as `overrides`.
pub fn record(dir: &mut crate::output::RunDir, overrides: &[Override]) {
    if !overrides.is_empty() {
        dir.set_metadata("overrides", labels(overrides));
    }
}

/// Read the vehicle file `model` and apply the vehicle's `overrides` to it ([`apply`]).
pub fn load_vehicle(model: &Path, overrides: &[Override]) -> Result<VehicleDef, CliError> {
    let def = dycurv_rail::vehicle::load(model).map_err(|e| CliError::Input(Box::new(e)))?;
    apply(&def, overrides, model)
}

/// `def` with the vehicle's `overrides` applied, in order (those of the scenario are left
/// to [`with_scenario_overrides`]). Errors name the model file and the field.
pub fn apply(
    def: &VehicleDef,
    overrides: &[Override],
    model: &Path,
) -> Result<VehicleDef, CliError> {
    let own: Vec<(&str, f64)> = overrides
        .iter()
        .filter(|o| !o.is_scenario())
        .map(|o| (o.path.as_str(), o.value))
        .collect();
    apply_to(def, &own, model, "", "the vehicle")
}

/// Refuse scenario paths where there is no scenario (`dycurv steady`, `dycurv stability`).
pub fn vehicle_only(overrides: &[Override]) -> Result<(), CliError> {
    match overrides.iter().find(|o| o.is_scenario()) {
        Some(o) => Err(CliError::Usage(format!(
            "--set {o}: this command has no scenario file (its track and speed are options)"
        ))),
        None => Ok(()),
    }
}

/// `scn` with the scenario's `overrides` applied to its definition (checked and converted as
/// its file is, errors naming the file and the field) and all of `overrides` recorded in it
/// (the vehicle's are applied when the vehicle is built).
pub fn with_scenario_overrides(
    scn: &Scenario,
    overrides: &[Override],
) -> Result<Scenario, CliError> {
    let own: Vec<(&str, f64)> = overrides
        .iter()
        .filter(|o| o.is_scenario())
        .map(|o| (&o.path[SCENARIO_PREFIX.len()..], o.value))
        .collect();
    let mut out = if own.is_empty() {
        scn.clone()
    } else {
        let def = apply_to(&scn.def, &own, &scn.path, SCENARIO_PREFIX, "the scenario")?;
        super::scenario::from_def(def, &scn.path)?
    };
    out.overrides = overrides.to_vec();
    Ok(out)
}

/// `value` with the numbers at `changes` (path, value) replaced, through its serde tree;
/// errors name `file` and the field as `prefix` + path, the tree's root as `root`.
fn apply_to<T: Serialize + DeserializeOwned + Clone>(
    value: &T,
    changes: &[(&str, f64)],
    file: &Path,
    prefix: &str,
    root: &str,
) -> Result<T, CliError> {
    if changes.is_empty() {
        return Ok(value.clone());
    }
    let err = |field: &str, message: String| CliError::Model {
        path: Some(file.to_path_buf()),
        line: None,
        field: format!("{prefix}{field}"),
        message,
    };
    let mut tree = serde_json::to_value(value)
        .map_err(|e| CliError::Internal(format!("definition as a tree: {e}")))?;
    for &(path, v) in changes {
        let slot = locate(&mut tree, path, root).map_err(|m| err(path, m))?;
        let number = serde_json::Number::from_f64(v)
            .ok_or_else(|| err(path, format!("{v} is not a finite number")))?;
        *slot = Value::Number(number);
    }
    serde_json::from_value(tree).map_err(|e| {
        let list: Vec<String> = changes.iter().map(|(p, v)| format!("{p}={v}")).collect();
        err(
            &list.join(", "),
            format!("the changed definition does not read back: {e}"),
        )
    })
}

/// The number at `path` in the definition's tree, or why there is none.
fn locate<'a>(tree: &'a mut Value, path: &str, root: &str) -> Result<&'a mut Value, String> {
    let mut here = tree;
    let mut walked: Vec<&str> = Vec::new();
    for part in path.split('.') {
        here = step(here, part).map_err(|m| {
            let at = if walked.is_empty() {
                root.to_string()
            } else {
                format!("`{}`", walked.join("."))
            };
            format!("no `{part}` in {at}: {m}")
        })?;
        walked.push(part);
    }
    match here {
        Value::Number(_) => Ok(here),
        other => Err(format!(
            "`{path}` is {}, not a number",
            match other {
                Value::Object(_) => "a group of fields",
                Value::Array(_) => "a list",
                Value::String(_) => "a text",
                Value::Bool(_) => "a yes/no value",
                _ => "empty",
            }
        )),
    }
}

/// One step down the tree: a field, an enum's fields, or a list entry by index or name.
fn step<'a>(here: &'a mut Value, part: &str) -> Result<&'a mut Value, String> {
    match here {
        Value::Object(map) => {
            let keys = format!(
                "it has {}",
                map.keys()
                    .map(|k| format!("`{k}`"))
                    .collect::<Vec<_>>()
                    .join(", ")
            );
            // an enum in use (`Friction { .. }`): its fields stand for it
            let variant = !map.contains_key(part)
                && map.len() == 1
                && map
                    .keys()
                    .next()
                    .is_some_and(|k| k.starts_with(|c: char| c.is_ascii_uppercase()))
                && map.values().next().is_some_and(Value::is_object);
            if variant {
                let inner = map.values_mut().next().expect("one entry");
                return step(inner, part);
            }
            map.get_mut(part).ok_or(keys)
        }
        Value::Array(items) => {
            let n = items.len();
            if let Ok(i) = part.parse::<usize>() {
                return items
                    .get_mut(i)
                    .ok_or_else(|| format!("the list has {n} entries, counted from 0"));
            }
            let named: Vec<String> = items
                .iter()
                .filter_map(|v| v.get("name").and_then(Value::as_str).map(String::from))
                .collect();
            items
                .iter_mut()
                .find(|v| v.get("name").and_then(Value::as_str) == Some(part))
                .ok_or_else(|| {
                    if named.is_empty() {
                        format!("the list has {n} entries, counted from 0")
                    } else {
                        format!("the list's entries are {}", named.join(", "))
                    }
                })
        }
        _ => Err("it is a value, not a group of fields".into()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn variations_parse_and_combine() {
        let a = parse_variation("truck.primary.kx=1e5, 2e5").unwrap();
        assert_eq!(a.path, "truck.primary.kx");
        assert_eq!(a.values, vec![1e5, 2e5]);
        let b = parse_variation("wheelset.contact.mu_flange=0.2,0.3,0.4").unwrap();
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0][0].value, 1e5);
        assert_eq!(c[0][1].value, 0.2);
        assert_eq!(c[5][0].value, 2e5);
        assert_eq!(c[5][1].value, 0.4);
        assert_eq!(combinations(&[]), vec![Vec::<Override>::new()]);
        for bad in ["kx", "=1", "a..b=1", "a=x", "a=1,,2", "a=inf"] {
            assert!(parse_variation(bad).is_err(), "{bad}");
        }
        assert!(parse_override("a.b=1,2").is_err());
        assert_eq!(parse_override("a.b=-3").unwrap().value, -3.0);
    }
}
