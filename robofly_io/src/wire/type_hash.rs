//! RIHS01 type hashes (REP 2011, ROS 2 Iron and later): the SHA-256 of a type's full type
//! description (its fields and those of every type it uses, default values left out) in the
//! canonical JSON form of `rosidl_generator_type_description`, computed here from the same
//! `ros2msg` schema text a bag stores for the type.
//!
//! rosbag2 (Jazzy) writes the hash as each topic's `type_description_hash` in `metadata.yaml`
//! and as the MCAP channel's `topic_type_hash`; rmw implementations put it in the endpoints'
//! user data (`typehash=RIHS01_…;`).

use std::collections::BTreeMap;
use std::fmt::Write as _;

/// Prefix of every RIHS version 1 hash string.
pub const RIHS01_PREFIX: &str = "RIHS01_";

/// Why a definition cannot be hashed.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum TypeHashError {
    /// A field line of a definition is not `TYPE NAME [DEFAULT]`.
    #[error("{type_name}: field line {line:?} is not `TYPE NAME [DEFAULT]`")]
    BadField {
        /// The type whose definition holds the line.
        type_name: String,
        /// The line.
        line: String,
    },
    /// A type is used but its definition is not in the schema text.
    #[error("{type_name}: uses {missing}, whose definition is not in the schema")]
    MissingDefinition {
        /// The type being hashed.
        type_name: String,
        /// The type without a definition.
        missing: String,
    },
}

/// A field's type as `type_description_interfaces/msg/FieldType` has it.
#[derive(Debug, Clone, PartialEq, Eq)]
struct FieldType {
    type_id: u32,
    capacity: u64,
    string_capacity: u64,
    nested_type_name: String,
}

/// `type_description_interfaces/msg/FieldType` ids of the element types (`.msg` names; a
/// `.msg` `char` is `uint8` and `byte` is `octet` in rosidl's IDL).
fn primitive_id(base: &str) -> Option<u32> {
    Some(match base {
        "int8" => 2,
        "uint8" | "char" => 3,
        "int16" => 4,
        "uint16" => 5,
        "int32" => 6,
        "uint32" => 7,
        "int64" => 8,
        "uint64" => 9,
        "float32" => 10,
        "float64" => 11,
        "bool" => 15,
        "byte" => 16,
        "string" => 17,
        "wstring" => 18,
        _ => return None,
    })
}

const NESTED_TYPE: u32 = 1;
const BOUNDED_STRING: u32 = 21;
const BOUNDED_WSTRING: u32 = 22;
/// Added to the element's id for a fixed array, a bounded and an unbounded sequence.
const ARRAY: u32 = 48;
const BOUNDED_SEQUENCE: u32 = 96;
const UNBOUNDED_SEQUENCE: u32 = 144;

/// `pkg/Name` or `pkg/msg/Name` → `pkg/msg/Name`; a bare `Name` is in `package`, except
/// `Header` (std_msgs).
fn full_name(base: &str, package: &str) -> String {
    let parts: Vec<&str> = base.split('/').collect();
    match parts.as_slice() {
        [name] if *name == "Header" => "std_msgs/msg/Header".into(),
        [name] => format!("{package}/msg/{name}"),
        [pkg, name] => format!("{pkg}/msg/{name}"),
        _ => base.to_string(),
    }
}

fn parse_type(spec: &str, package: &str) -> Option<FieldType> {
    let (element, array) = match spec.find('[') {
        Some(i) => (&spec[..i], Some(spec[i + 1..].strip_suffix(']')?)),
        None => (spec, None),
    };
    let (base, string_bound) = match element.split_once("<=") {
        Some((b, n)) => (b, Some(n.parse::<u64>().ok()?)),
        None => (element, None),
    };
    let mut t = match primitive_id(base) {
        Some(id) => FieldType {
            type_id: match (string_bound, base) {
                (None, _) => id,
                (Some(_), "string") => BOUNDED_STRING,
                (Some(_), "wstring") => BOUNDED_WSTRING,
                (Some(_), _) => return None,
            },
            capacity: 0,
            string_capacity: string_bound.unwrap_or(0),
            nested_type_name: String::new(),
        },
        None if string_bound.is_none() && !base.is_empty() => FieldType {
            type_id: NESTED_TYPE,
            capacity: 0,
            string_capacity: 0,
            nested_type_name: full_name(base, package),
        },
        None => return None,
    };
    match array {
        None => {}
        Some("") => t.type_id += UNBOUNDED_SEQUENCE,
        Some(a) => match a.strip_prefix("<=") {
            Some(n) => {
                t.type_id += BOUNDED_SEQUENCE;
                t.capacity = n.parse().ok()?;
            }
            None => {
                t.type_id += ARRAY;
                t.capacity = a.parse().ok()?;
            }
        },
    }
    Some(t)
}

/// The fields of one `.msg` definition (`type_name` = `pkg/msg/Name`): constants and comments
/// left out; a definition without fields has rosidl's one `uint8` member.
fn parse_fields(type_name: &str, text: &str) -> Result<Vec<(String, FieldType)>, TypeHashError> {
    let package = type_name.split('/').next().unwrap_or_default();
    let mut out = Vec::new();
    for raw in text.lines() {
        let line = raw.split('#').next().unwrap_or_default().trim();
        if line.is_empty() {
            continue;
        }
        let bad = || TypeHashError::BadField {
            type_name: type_name.into(),
            line: raw.into(),
        };
        let mut tokens = line.split_whitespace();
        let (Some(spec), Some(name)) = (tokens.next(), tokens.next()) else {
            return Err(bad());
        };
        let is_constant = name.contains('=') || tokens.next().is_some_and(|t| t.starts_with('='));
        if is_constant {
            continue;
        }
        out.push((name.to_string(), parse_type(spec, package).ok_or_else(bad)?));
    }
    if out.is_empty() {
        out.push((
            "structure_needs_at_least_one_member".into(),
            FieldType {
                type_id: 3,
                capacity: 0,
                string_capacity: 0,
                nested_type_name: String::new(),
            },
        ));
    }
    Ok(out)
}

/// The definitions in a `ros2msg` schema text, by full type name: the first block is
/// `type_name`'s, each later one follows a line of `=` and `MSG: pkg/Name`.
fn split_schema(type_name: &str, schema: &str) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    let mut name = type_name.to_string();
    let mut body = String::new();
    let mut lines = schema.lines().peekable();
    while let Some(line) = lines.next() {
        let is_rule = line.len() >= 3 && line.trim_end().chars().all(|c| c == '=');
        let next_is_msg = lines.peek().is_some_and(|l| l.starts_with("MSG: "));
        if is_rule && next_is_msg {
            out.insert(std::mem::take(&mut name), std::mem::take(&mut body));
            let head = lines.next().unwrap_or_default();
            name = full_name(head.trim_start_matches("MSG: ").trim(), "");
            continue;
        }
        body.push_str(line);
        body.push('\n');
    }
    out.insert(name, body);
    out
}

fn write_json_string(out: &mut String, s: &str) {
    out.push('"');
    for c in s.chars() {
        match c {
            '"' => out.push_str("\\\""),
            '\\' => out.push_str("\\\\"),
            c if c.is_ascii() && !c.is_ascii_control() => out.push(c),
            c => {
                let mut buf = [0u16; 2];
                for u in c.encode_utf16(&mut buf) {
                    let _ = write!(out, "\\u{u:04x}");
                }
            }
        }
    }
    out.push('"');
}

/// One individual type description as canonical JSON (Python's `json.dumps` with separators
/// `", "` and `": "`, keys in rosidl's order).
fn write_individual(out: &mut String, type_name: &str, fields: &[(String, FieldType)]) {
    out.push_str("{\"type_name\": ");
    write_json_string(out, type_name);
    out.push_str(", \"fields\": [");
    for (i, (name, t)) in fields.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        out.push_str("{\"name\": ");
        write_json_string(out, name);
        let _ = write!(
            out,
            ", \"type\": {{\"type_id\": {}, \"capacity\": {}, \"string_capacity\": {}, \"nested_type_name\": ",
            t.type_id, t.capacity, t.string_capacity
        );
        write_json_string(out, &t.nested_type_name);
        out.push_str("}}");
    }
    out.push_str("]}");
}

/// The canonical JSON that RIHS01 hashes, for `type_name` (`pkg/msg/Name`) defined by the
/// `ros2msg` `schema` text (its own definition, then those of the types it uses).
pub fn hashable_json(type_name: &str, schema: &str) -> Result<String, TypeHashError> {
    let defs = split_schema(type_name, schema);
    let lookup = |name: &str| {
        defs.get(name)
            .ok_or_else(|| TypeHashError::MissingDefinition {
                type_name: type_name.into(),
                missing: name.into(),
            })
            .and_then(|text| parse_fields(name, text))
    };
    let top = lookup(type_name)?;
    let mut referenced: BTreeMap<String, Vec<(String, FieldType)>> = BTreeMap::new();
    let mut queue: Vec<String> = top
        .iter()
        .map(|(_, t)| t.nested_type_name.clone())
        .filter(|n| !n.is_empty())
        .collect();
    while let Some(name) = queue.pop() {
        if referenced.contains_key(&name) {
            continue;
        }
        let fields = lookup(&name)?;
        queue.extend(
            fields
                .iter()
                .map(|(_, t)| t.nested_type_name.clone())
                .filter(|n| !n.is_empty()),
        );
        referenced.insert(name, fields);
    }
    let mut out = String::from("{\"type_description\": ");
    write_individual(&mut out, type_name, &top);
    out.push_str(", \"referenced_type_descriptions\": [");
    for (i, (name, fields)) in referenced.iter().enumerate() {
        if i > 0 {
            out.push_str(", ");
        }
        write_individual(&mut out, name, fields);
    }
    out.push_str("]}");
    Ok(out)
}

/// The RIHS01 hash (`RIHS01_` + 64 hex digits) of `type_name` (`pkg/msg/Name`) defined by the
/// `ros2msg` `schema` text.
pub fn rihs01(type_name: &str, schema: &str) -> Result<String, TypeHashError> {
    let json = hashable_json(type_name, schema)?;
    let digest = ring::digest::digest(&ring::digest::SHA256, json.as_bytes());
    let mut out = String::from(RIHS01_PREFIX);
    for b in digest.as_ref() {
        let _ = write!(out, "{b:02x}");
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wire::*;

    /// Published hashes of ROS 2 Jazzy (`share/<package>/msg/<Name>.json` of a Jazzy install).
    const JAZZY: &[(&str, &str)] = &[
        (
            "builtin_interfaces/msg/Time",
            "RIHS01_b106235e25a4c5ed35098aa0a61a3ee9c9b18d197f398b0e4206cea9acf9c197",
        ),
        (
            "geometry_msgs/msg/WrenchStamped",
            "RIHS01_8dc3deaf06b2ab281f9f9a742a8961c328ca7cec16e3fd6586d3a5c83fa78f77",
        ),
        (
            "sensor_msgs/msg/JointState",
            "RIHS01_a13ee3a330e346c9d87b5aa18d24e11690752bd33a0350f11c5882bc9179260e",
        ),
        (
            "diagnostic_msgs/msg/DiagnosticArray",
            "RIHS01_5a8a36efb05fb25070fa0fb3810290c0e6cd4862b54a8fb975a1ee8dc55a333e",
        ),
        (
            "tf2_msgs/msg/TFMessage",
            "RIHS01_e369d0f05a23ae52508854b66f6aa0437f3449d652e8cbf22d5abe85d020f087",
        ),
        (
            "rosgraph_msgs/msg/Clock",
            "RIHS01_692f7a66e93a3c83e71765d033b60349ba68023a8c689a79e48078bcb5c58564",
        ),
    ];

    fn ours(type_name: &str) -> String {
        let short = type_name.replace("/msg/", "/");
        let schema = schema_text_for(&short).unwrap_or_else(|| panic!("no schema for {short}"));
        rihs01(type_name, &schema).unwrap()
    }

    #[test]
    fn standard_types_hash_to_the_values_jazzy_publishes() {
        for (name, hash) in JAZZY {
            assert_eq!(ours(name), *hash, "{name}");
        }
        assert_eq!(WrenchStamped::type_hash(), JAZZY[1].1);
        assert_eq!(JointState::type_hash(), JAZZY[2].1);
    }

    #[test]
    fn std_msgs_string_hashes_to_the_value_of_rep_2011_examples() {
        assert_eq!(
            rihs01("std_msgs/msg/String", "string data\n").unwrap(),
            "RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18"
        );
    }

    #[test]
    fn the_hashed_json_has_rosidls_layout() {
        let j = hashable_json("rosgraph_msgs/msg/Clock", &Clock::schema_text()).unwrap();
        assert_eq!(
            j,
            "{\"type_description\": {\"type_name\": \"rosgraph_msgs/msg/Clock\", \"fields\": \
             [{\"name\": \"clock\", \"type\": {\"type_id\": 1, \"capacity\": 0, \
             \"string_capacity\": 0, \"nested_type_name\": \"builtin_interfaces/msg/Time\"}}]}, \
             \"referenced_type_descriptions\": [{\"type_name\": \"builtin_interfaces/msg/Time\", \
             \"fields\": [{\"name\": \"sec\", \"type\": {\"type_id\": 6, \"capacity\": 0, \
             \"string_capacity\": 0, \"nested_type_name\": \"\"}}, {\"name\": \"nanosec\", \
             \"type\": {\"type_id\": 7, \"capacity\": 0, \"string_capacity\": 0, \
             \"nested_type_name\": \"\"}}]}]}"
        );
    }

    #[test]
    fn field_types_map_to_rosidl_ids() {
        let t = |s| parse_type(s, "p").unwrap();
        assert_eq!(t("float64[36]").type_id, 59);
        assert_eq!(t("float64[36]").capacity, 36);
        assert_eq!(t("uint8[<=4]").type_id, 99);
        assert_eq!(t("string<=10").type_id, 21);
        assert_eq!(t("string<=10").string_capacity, 10);
        assert_eq!(t("string<=10[]").type_id, 165);
        assert_eq!(t("Vector3[]").type_id, 145);
        assert_eq!(t("Vector3[]").nested_type_name, "p/msg/Vector3");
        assert_eq!(t("Header").nested_type_name, "std_msgs/msg/Header");
        assert!(parse_type("float64<=3", "p").is_none());
    }

    #[test]
    fn a_missing_dependency_is_named() {
        let e = rihs01("a/msg/B", "c/D d\n").unwrap_err();
        assert_eq!(
            e,
            TypeHashError::MissingDefinition {
                type_name: "a/msg/B".into(),
                missing: "c/msg/D".into()
            }
        );
    }

    #[test]
    fn every_interface_type_has_a_hash() {
        for h in [
            WrenchBatch::type_hash(),
            JointStateBatch::type_hash(),
            ActuatorTrajectory::type_hash(),
            JointTrajectory::type_hash(),
        ] {
            assert!(h.starts_with(RIHS01_PREFIX) && h.len() == 7 + 64, "{h}");
        }
    }
}
