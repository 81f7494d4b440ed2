//! Parameter changes of a vehicle definition from the command line: `dycurv run --set
//! PATH=VALUE` and `dycurv batch --vary PATH=V1,V2,...`; paths starting `scenario.` change the
//! scenario file's values instead (`scenario.speed`, `scenario.track.sections.1.length`),
//! for `run` and `batch`.
//!
//! `PATH` names a value of the model file by its field names, joined by dots, as the model
//! file reference (`models/README.md`) spells them: `truck.primary.kx`,
//! `wheelset.contact.mu_flange`, `rails.stiffness`, `carbody.weight`. An enum's fields are
//! reached through it (`truck.secondary.yaw.breakaway`, the variant in use being implied), a
//! list's entries by index or by their `name` (`trucks.truck1.station` or `trucks.0.station`),
//! a fixed-size array's by index (`truck.steering.g.0` for `G1`).
//!
//! The value is a number, in the model file's unit system as the number it replaces, or any
//! other value written as the model file writes it (RON): an enum variant such as `OwnFrames`
//! (`truck.secondary.yaw.rate=OwnFrames`), `LinearKalker` (`wheelset.contact.creep_law`) or
//! `Hertz(load: 15000.0, approach: 0.004)` (`wheelset.contact.flange_contact`), a spiral
//! `shape` (`scenario.track.sections.1.shape=Linear`), a solver (`scenario.solver=Ida`). A
//! variant's fields may hold numbers, texts and lists but not another variant (the value is
//! read without the type, and only its outer variant name is kept). The changed definition is
//! read back as its type and goes through the same checks as the file (a negative mass, or a
//! variant the field does not have, is refused naming the field).
//!
//! Each field is given once: the same path twice among `--set`s or among `--vary`s, or one
//! list entry reached by its name and by its index (`trucks.truck1.station`,
//! `trucks.0.station`), is a usage error naming it ([`distinct`], [`distinct_variations`]),
//! as the last value would silently replace the first. Paths of which one lies inside the
//! other (`truck.secondary.yaw=SpringSlider(...)` with `truck.secondary.yaw.breakaway`) are
//! applied in the order given.

use super::scenario::Scenario;
use crate::error::CliError;
use dycurv_rail::topology::VehicleFile;
use serde::{de::DeserializeOwned, Serialize};
use serde_json::Value;
use std::path::Path;

/// Paths starting with this change the scenario, the others the vehicle.
pub const SCENARIO_PREFIX: &str = "scenario.";

/// The value an override gives a field.
#[derive(Debug, Clone, PartialEq)]
pub enum Setting {
    /// A number, in the file's units.
    Number(f64),
    /// Another value, as the file writes it (RON): an enum variant, a text, a list.
    Ron(String),
}

impl std::fmt::Display for Setting {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Setting::Number(x) => write!(f, "{x}"),
            Setting::Ron(t) => f.write_str(t),
        }
    }
}

impl Setting {
    /// The value as a file-name fragment: letters, digits, `.`, `-` and `+` kept, every other
    /// run of characters one `_`.
    pub fn tag(&self) -> String {
        let mut out = String::new();
        for c in self.to_string().chars() {
            if c.is_ascii_alphanumeric() || matches!(c, '.' | '-' | '+') {
                out.push(c);
            } else if !out.ends_with('_') {
                out.push('_');
            }
        }
        out.trim_matches('_').to_string()
    }
}

/// One value of the model (or, with a `scenario.` path, the scenario) set.
#[derive(Debug, Clone, PartialEq)]
pub struct Override {
    /// Dotted path of the field (see the module documentation).
    pub path: String,
    /// Its new value.
    pub value: Setting,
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
    /// Its values.
    pub values: Vec<Setting>,
}

/// The comma-separated parts of `s` outside brackets and quotes.
fn split_top_level(s: &str) -> Vec<&str> {
    let (mut parts, mut depth, mut quoted, mut start) = (Vec::new(), 0_i32, false, 0);
    let mut chars = s.char_indices();
    while let Some((i, c)) = chars.next() {
        match c {
            '\\' if quoted => {
                chars.next();
            }
            '"' => quoted = !quoted,
            '(' | '[' | '{' if !quoted => depth += 1,
            ')' | ']' | '}' if !quoted => depth -= 1,
            ',' if !quoted && depth == 0 => {
                parts.push(&s[start..i]);
                start = i + 1;
            }
            _ => {}
        }
    }
    parts.push(&s[start..]);
    parts
}

/// One value: a finite number, or a RON value that reads.
fn parse_setting(v: &str, whole: &str) -> Result<Setting, String> {
    let v = v.trim();
    if let Ok(x) = v.parse::<f64>() {
        return if x.is_finite() {
            Ok(Setting::Number(x))
        } else {
            Err(format!("`{whole}`: `{v}` is not a finite number"))
        };
    }
    if v.is_empty() {
        return Err(format!("`{whole}`: an empty value"));
    }
    match ron::from_str::<ron::Value>(v) {
        Ok(_) => Ok(Setting::Ron(v.to_string())),
        Err(e) => Err(format!(
            "`{whole}`: `{v}` is neither a number nor a value as a model file writes it \
             (RON, e.g. `OwnFrames` or `Hertz(load: 15000.0, approach: 0.004)`): {}",
            e.code
        )),
    }
}

/// Parse `PATH=V1,V2,...` (one value or more; a value's own commas, inside brackets or
/// quotes, do not separate values).
pub fn parse_variation(s: &str) -> Result<Variation, String> {
    let (path, values) = s
        .split_once('=')
        .ok_or_else(|| format!("`{s}`: expected PATH=VALUE[,VALUE...]"))?;
    let path = path.trim();
    if path.is_empty() || path.split('.').any(str::is_empty) {
        return Err(format!("`{s}`: the field path `{path}` has an empty part"));
    }
    let values = split_top_level(values)
        .into_iter()
        .map(|v| parse_setting(v, s))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(Variation {
        path: path.to_string(),
        values,
    })
}

/// Parse `PATH=VALUE` (exactly one value).
pub fn parse_override(s: &str) -> Result<Override, String> {
    let v = parse_variation(s)?;
    match &v.values[..] {
        [value] => Ok(Override {
            path: v.path.clone(),
            value: value.clone(),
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
                v.values.iter().map(move |value| {
                    let mut c = c.clone();
                    c.push(Override {
                        path: v.path.clone(),
                        value: value.clone(),
                    });
                    c
                })
            })
            .collect();
    }
    out
}

/// Refuse a field given twice among `overrides` (`--set a=1 --set a=2`): the last value
/// would silently replace the first. A usage error naming the path and both values.
pub fn distinct(overrides: &[Override]) -> Result<(), CliError> {
    for (i, o) in overrides.iter().enumerate() {
        if let Some(first) = overrides[..i].iter().find(|f| f.path == o.path) {
            return Err(CliError::Usage(format!(
                "the field `{}` is given twice (`{first}`, then `{o}`; the last would replace \
                 the first): give each field once",
                o.path
            )));
        }
    }
    Ok(())
}

/// Refuse a field varied twice (`--vary a=1,2 --vary a=3,4`): its combinations would hold
/// the field twice, the last value winning, and their labels would mislead. A usage error
/// naming the path and both value lists.
pub fn distinct_variations(variations: &[Variation]) -> Result<(), CliError> {
    let list = |v: &Variation| {
        v.values
            .iter()
            .map(Setting::to_string)
            .collect::<Vec<_>>()
            .join(",")
    };
    for (i, v) in variations.iter().enumerate() {
        if let Some(first) = variations[..i].iter().find(|f| f.path == v.path) {
            return Err(CliError::Usage(format!(
                "--vary {} is given twice (`{}={}`, then `{}={}`): give all its values in one \
                 --vary",
                v.path,
                first.path,
                list(first),
                v.path,
                list(v)
            )));
        }
    }
    Ok(())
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
pub fn load_vehicle(model: &Path, overrides: &[Override]) -> Result<VehicleFile, CliError> {
    let def = VehicleFile::load(model).map_err(|e| CliError::Input(Box::new(e)))?;
    apply(&def, overrides, model)
}

/// `def` with the vehicle's `overrides` applied, in order (those of the scenario are left
/// to [`with_scenario_overrides`]). Errors name the model file and the field.
pub fn apply(
    def: &VehicleFile,
    overrides: &[Override],
    model: &Path,
) -> Result<VehicleFile, CliError> {
    distinct(overrides)?;
    let own: Vec<(&str, &Setting)> = overrides
        .iter()
        .filter(|o| !o.is_scenario())
        .map(|o| (o.path.as_str(), &o.value))
        .collect();
    Ok(match def {
        VehicleFile::Vehicle(d) => {
            VehicleFile::Vehicle(apply_to(d, &own, model, "", "the vehicle")?)
        }
        VehicleFile::Topology(d) => {
            VehicleFile::Topology(apply_to(d, &own, model, "", "the vehicle")?)
        }
    })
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
    distinct(overrides)?;
    let own: Vec<(&str, &Setting)> = overrides
        .iter()
        .filter(|o| o.is_scenario())
        .map(|o| (&o.path[SCENARIO_PREFIX.len()..], &o.value))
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

/// `value` with the fields at `changes` (path, value) replaced, through its serde tree, each
/// change read back as `T` at once; errors name `file` and the field as `prefix` + path, the
/// tree's root as `root`.
fn apply_to<T: Serialize + DeserializeOwned + Clone>(
    value: &T,
    changes: &[(&str, &Setting)],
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
    let mut out = value.clone();
    // the field each change reaches, list entries by index: `trucks.truck1.station` and
    // `trucks.0.station` are one field
    let mut reached: Vec<(String, &str)> = Vec::new();
    for &(path, setting) in changes {
        let (slot, field) = locate(&mut tree, path, root).map_err(|m| err(path, m))?;
        // what a number needs of the slot, read before the tree is borrowed again
        let slot_kind = (!(slot.is_number() || slot.is_null())).then(|| kind(slot));
        if let Some((_, first)) = reached.iter().find(|(f, _)| *f == field) {
            return Err(CliError::Usage(format!(
                "`{prefix}{first}` and `{prefix}{path}` are the same field of {}: give it once",
                file.display()
            )));
        }
        reached.push((field, path));
        let candidates = match setting {
            Setting::Number(v) => {
                if let Some(k) = slot_kind {
                    return Err(err(path, format!("`{path}` is {k}, not a number")));
                }
                let number = serde_json::Number::from_f64(*v)
                    .ok_or_else(|| err(path, format!("{v} is not a finite number")))?;
                let mut c = vec![Value::Number(number)];
                // a whole number may also be an integer field (a seed, a count)
                if v.fract() == 0.0 && v.abs() < 2f64.powi(53) {
                    c.push(Value::Number(if *v >= 0.0 {
                        serde_json::Number::from(*v as u64)
                    } else {
                        serde_json::Number::from(*v as i64)
                    }));
                }
                c
            }
            Setting::Ron(text) => ron_candidates(text).map_err(|m| err(path, m))?,
        };
        let mut first_error = None;
        let mut read = None;
        for c in candidates {
            let mut trial = tree.clone();
            *locate(&mut trial, path, root).map_err(|m| err(path, m))?.0 = c;
            match serde_json::from_value::<T>(trial.clone()) {
                Ok(v) => {
                    read = Some((trial, v));
                    break;
                }
                Err(e) => {
                    first_error.get_or_insert(e);
                }
            }
        }
        match read {
            Some((t, v)) => {
                tree = t;
                out = v;
            }
            None => {
                return Err(err(
                    path,
                    format!(
                        "`{setting}` does not read as this field's value: {}",
                        first_error.map_or_else(String::new, |e| e.to_string())
                    ),
                ))
            }
        }
    }
    Ok(out)
}

/// The serde trees a RON value `text` may stand for, most likely first. A bare identifier is
/// a unit variant (a text in the tree); `Name(...)` a variant with fields or a newtype variant
/// (`{"Name": ...}`); anything else the value as RON reads it without its type.
fn ron_candidates(text: &str) -> Result<Vec<Value>, String> {
    let t = text.trim();
    let ident = |s: &str| {
        s.chars()
            .next()
            .is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
            && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_')
    };
    let read = |s: &str| {
        ron::from_str::<Value>(s).map_err(|e| format!("`{s}` does not read as RON: {}", e.code))
    };
    if ident(t) && !matches!(t, "true" | "false" | "None") {
        return Ok(vec![Value::String(t.to_string())]);
    }
    if let Some(open) = t.find('(') {
        let name = t[..open].trim();
        if ident(name) && name != "Some" && t.ends_with(')') {
            let inner = read(&t[open..])?;
            let mut out = Vec::new();
            if let Value::Array(items) = &inner {
                if let [one] = &items[..] {
                    out.push(serde_json::json!({ name: one }));
                }
            }
            out.push(serde_json::json!({ name: inner }));
            return Ok(out);
        }
    }
    Ok(vec![read(t)?])
}

/// What a tree value is, in words.
fn kind(v: &Value) -> &'static str {
    match v {
        Value::Object(_) => "a group of fields",
        Value::Array(_) => "a list",
        Value::String(_) => "a text or a variant name",
        Value::Bool(_) => "a yes/no value",
        Value::Number(_) => "a number",
        Value::Null => "empty",
    }
}

/// The value at `path` in the definition's tree, with the path of the field it is (list
/// entries by index, an enum in use left implied), or why there is none.
fn locate<'a>(
    tree: &'a mut Value,
    path: &str,
    root: &str,
) -> Result<(&'a mut Value, String), String> {
    let mut here = tree;
    let mut walked: Vec<&str> = Vec::new();
    let mut field: Vec<String> = Vec::new();
    for part in path.split('.') {
        let (next, name) = step(here, part).map_err(|m| {
            let at = if walked.is_empty() {
                root.to_string()
            } else {
                format!("`{}`", walked.join("."))
            };
            format!("no `{part}` in {at}: {m}")
        })?;
        here = next;
        walked.push(part);
        field.push(name);
    }
    Ok((here, field.join(".")))
}

/// One step down the tree: a field, an enum's fields, or a list entry by index or name; with
/// the step's name in the field's path (a list entry's index).
fn step<'a>(here: &'a mut Value, part: &str) -> Result<(&'a mut Value, String), String> {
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
                return match map.values_mut().next() {
                    Some(inner) => step(inner, part),
                    None => Err(keys),
                };
            }
            map.get_mut(part).map(|v| (v, part.to_string())).ok_or(keys)
        }
        Value::Array(items) => {
            let n = items.len();
            if let Ok(i) = part.parse::<usize>() {
                return items
                    .get_mut(i)
                    .map(|v| (v, i.to_string()))
                    .ok_or_else(|| format!("the list has {n} entries, counted from 0"));
            }
            let named: Vec<String> = items
                .iter()
                .filter_map(|v| v.get("name").and_then(Value::as_str).map(String::from))
                .collect();
            items
                .iter_mut()
                .enumerate()
                .find(|(_, v)| v.get("name").and_then(Value::as_str) == Some(part))
                .map(|(i, v)| (v, i.to_string()))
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

    /// A whole number sets an integer field (a spectrum's seed), a fraction does not, and a
    /// whole number still sets a float field as a float.
    #[test]
    fn whole_numbers_set_integer_fields() {
        #[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
        struct T {
            seed: u64,
            x: f64,
        }
        let t = T { seed: 1, x: 0.5 };
        let file = Path::new("t.ron");
        let s3 = Setting::Number(3.0);
        let out = apply_to(&t, &[("seed", &s3), ("x", &s3)], file, "", "t").unwrap();
        assert_eq!(out, T { seed: 3, x: 3.0 });
        let half = Setting::Number(2.5);
        assert!(apply_to(&t, &[("seed", &half)], file, "", "t").is_err());
        let neg = Setting::Number(-1.0);
        assert!(apply_to(&t, &[("seed", &neg)], file, "", "t").is_err());
    }

    /// A field given twice is refused, in one list of overrides, across `--vary`s, and when
    /// one list entry is named by its `name` and by its index; two fields of one entry are not.
    #[test]
    fn a_field_is_given_once() {
        let o = |s: &str| parse_override(s).unwrap();
        assert!(distinct(&[o("a.b=1"), o("a.c=1")]).is_ok());
        let e = distinct(&[o("a.b=1"), o("a.c=1"), o("a.b=2")]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("`a.b`"), "{e}");
        let v = |s: &str| parse_variation(s).unwrap();
        assert!(distinct_variations(&[v("a.b=1,2"), v("a.c=3")]).is_ok());
        let e = distinct_variations(&[v("a.b=1,2"), v("a.b=3,4")]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("a.b=1,2") && e.to_string().contains("a.b=3,4"));
        #[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
        struct Entry {
            name: String,
            x: f64,
            y: f64,
        }
        let t = vec![
            Entry {
                name: "p".into(),
                x: 0.0,
                y: 0.0,
            },
            Entry {
                name: "q".into(),
                x: 0.0,
                y: 0.0,
            },
        ];
        let (one, two) = (Setting::Number(1.0), Setting::Number(2.0));
        let file = Path::new("t.ron");
        let out = apply_to(&t, &[("q.x", &one), ("1.y", &two)], file, "", "t").unwrap();
        assert_eq!((out[1].x, out[1].y, out[0].x), (1.0, 2.0, 0.0));
        for same in ["1.x", "01.x"] {
            let e = apply_to(&t, &[("q.x", &one), (same, &two)], file, "", "t").unwrap_err();
            assert_eq!(e.exit_code(), 2);
            assert!(e.to_string().contains("same field"), "{e}");
        }
    }

    #[test]
    fn variations_parse_and_combine() {
        let a = parse_variation("truck.primary.kx=1e5, 2e5").unwrap();
        assert_eq!(a.path, "truck.primary.kx");
        assert_eq!(a.values, vec![Setting::Number(1e5), Setting::Number(2e5)]);
        let b = parse_variation("wheelset.contact.mu_flange=0.2,0.3,0.4").unwrap();
        let c = combinations(&[a, b]);
        assert_eq!(c.len(), 6);
        assert_eq!(c[0][0].value, Setting::Number(1e5));
        assert_eq!(c[0][1].value, Setting::Number(0.2));
        assert_eq!(c[5][0].value, Setting::Number(2e5));
        assert_eq!(c[5][1].value, Setting::Number(0.4));
        assert_eq!(combinations(&[]), vec![Vec::<Override>::new()]);
        for bad in [
            "kx",
            "=1",
            "a..b=1",
            "a=(x",
            "a=1,,2",
            "a=inf",
            "a=Hertz(load: 1",
        ] {
            assert!(parse_variation(bad).is_err(), "{bad}");
        }
        assert!(parse_override("a.b=1,2").is_err());
        assert_eq!(
            parse_override("a.b=-3").unwrap().value,
            Setting::Number(-3.0)
        );
        // values as the file writes them, their own commas inside brackets
        let v = parse_variation("c.law=Heuristic, LinearKalker,Hertz(load: 1.0, approach: 2.0)")
            .unwrap();
        assert_eq!(
            v.values,
            vec![
                Setting::Ron("Heuristic".into()),
                Setting::Ron("LinearKalker".into()),
                Setting::Ron("Hertz(load: 1.0, approach: 2.0)".into()),
            ]
        );
        assert_eq!(v.values[2].tag(), "Hertz_load_1.0_approach_2.0");
        assert_eq!(
            ron_candidates("Hertz(load: 1.0, approach: 2.0)").unwrap(),
            vec![serde_json::json!({"Hertz": {"load": 1.0, "approach": 2.0}})]
        );
        assert_eq!(
            ron_candidates("Spec(\"a.ron\")").unwrap()[0],
            serde_json::json!({"Spec": "a.ron"})
        );
        assert_eq!(
            ron_candidates("OwnFrames").unwrap(),
            vec![serde_json::json!("OwnFrames")]
        );
    }
}
