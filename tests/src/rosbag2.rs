//! A `metadata.yaml` decoder that applies the field rules of rosbag2's own reader (ROS 2
//! Jazzy, rosbag2 0.26: `rosbag2_storage/include/rosbag2_storage/yaml.hpp` and
//! `src/rosbag2_storage/qos.cpp`), written independently of the writer under test: which
//! fields a version requires, and the YAML kind each must have (yaml-cpp's `as<T>()` throws
//! on a map where a string is due, on a negative or fractional `uint64_t`, on a missing key).
//! Stricter than rosbag2 in one respect: a QoS policy name rmw does not know is refused here,
//! where rmw's `*_from_str` would silently give `UNKNOWN`.

use serde_yaml_ng::Value;

/// One QoS profile as rosbag2 decodes it (policy names of rmw).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Qos {
    /// `keep_last`, `keep_all`, `system_default`.
    pub history: String,
    /// History depth.
    pub depth: u64,
    /// `reliable`, `best_effort`, `system_default`, `best_available`.
    pub reliability: String,
    /// `volatile`, `transient_local`, `system_default`, `best_available`.
    pub durability: String,
}

/// One topic entry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Topic {
    /// `topic_metadata.name`.
    pub name: String,
    /// `topic_metadata.type`.
    pub type_name: String,
    /// `topic_metadata.serialization_format`.
    pub serialization_format: String,
    /// `topic_metadata.offered_qos_profiles`.
    pub qos: Vec<Qos>,
    /// `topic_metadata.type_description_hash` (v ≥ 7).
    pub type_hash: String,
    /// `message_count`.
    pub message_count: u64,
}

/// What rosbag2 reads from a `metadata.yaml`.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Metadata {
    /// `version`.
    pub version: i64,
    /// `storage_identifier`.
    pub storage_identifier: String,
    /// `duration.nanoseconds`.
    pub duration_ns: u64,
    /// `starting_time.nanoseconds_since_epoch`.
    pub starting_time_ns: u64,
    /// `message_count`.
    pub message_count: u64,
    /// `topics_with_message_count`.
    pub topics: Vec<Topic>,
    /// `relative_file_paths`.
    pub relative_file_paths: Vec<String>,
    /// `files` (v ≥ 5): path, start (ns), duration (ns), message count.
    pub files: Vec<(String, u64, u64, u64)>,
    /// `ros_distro` (v ≥ 8).
    pub ros_distro: String,
}

fn get<'a>(node: &'a Value, key: &str, at: &str) -> Result<&'a Value, String> {
    node.get(key)
        .filter(|v| !v.is_null())
        .ok_or_else(|| format!("{at}: key {key} missing"))
}

/// yaml-cpp `as<std::string>()`: any scalar, never a map, a sequence or null.
fn string(node: &Value, key: &str, at: &str) -> Result<String, String> {
    match get(node, key, at)? {
        Value::String(s) => Ok(s.clone()),
        Value::Number(n) => Ok(n.to_string()),
        Value::Bool(b) => Ok(b.to_string()),
        other => Err(format!("{at}.{key}: a string is due, found {other:?}")),
    }
}

/// yaml-cpp `as<uint64_t>()`: a non-negative integer.
fn uint(node: &Value, key: &str, at: &str) -> Result<u64, String> {
    get(node, key, at)?
        .as_u64()
        .ok_or_else(|| format!("{at}.{key}: a non-negative integer is due"))
}

fn seq<'a>(node: &'a Value, key: &str, at: &str) -> Result<&'a Vec<Value>, String> {
    get(node, key, at)?
        .as_sequence()
        .ok_or_else(|| format!("{at}.{key}: a sequence is due"))
}

fn policy(node: &Value, key: &str, at: &str, names: &[&str]) -> Result<String, String> {
    let s = string(node, key, at)?;
    if names.contains(&s.as_str()) {
        Ok(s)
    } else {
        Err(format!(
            "{at}.{key}: {s:?} is not one of rmw's names {names:?}"
        ))
    }
}

/// `rmw_time_t`: `sec`, `nsec` as `uint64_t`.
fn rmw_time(node: &Value, key: &str, at: &str) -> Result<(u64, u64), String> {
    let t = get(node, key, at)?;
    let at = format!("{at}.{key}");
    Ok((uint(t, "sec", &at)?, uint(t, "nsec", &at)?))
}

/// One QoS map of version 9 (policy names, not numbers).
fn qos(node: &Value, at: &str) -> Result<Qos, String> {
    if !node.is_mapping() {
        return Err(format!("{at}: a QoS map is due"));
    }
    let history = policy(
        node,
        "history",
        at,
        &["system_default", "keep_last", "keep_all"],
    )?;
    let depth = uint(node, "depth", at)?;
    let reliability = policy(
        node,
        "reliability",
        at,
        &[
            "system_default",
            "reliable",
            "best_effort",
            "best_available",
        ],
    )?;
    let durability = policy(
        node,
        "durability",
        at,
        &[
            "system_default",
            "transient_local",
            "volatile",
            "best_available",
        ],
    )?;
    rmw_time(node, "deadline", at)?;
    rmw_time(node, "lifespan", at)?;
    policy(
        node,
        "liveliness",
        at,
        &[
            "system_default",
            "automatic",
            "manual_by_topic",
            "best_available",
        ],
    )?;
    rmw_time(node, "liveliness_lease_duration", at)?;
    get(node, "avoid_ros_namespace_conventions", at)?
        .as_bool()
        .ok_or_else(|| format!("{at}.avoid_ros_namespace_conventions: a bool is due"))?;
    Ok(Qos {
        history,
        depth,
        reliability,
        durability,
    })
}

fn topic(node: &Value, version: i64, at: &str) -> Result<Topic, String> {
    let m = get(node, "topic_metadata", at)?;
    let at_m = format!("{at}.topic_metadata");
    let qos = if version >= 9 {
        let list = seq(m, "offered_qos_profiles", &at_m)?;
        list.iter()
            .enumerate()
            .map(|(i, q)| qos(q, &format!("{at_m}.offered_qos_profiles[{i}]")))
            .collect::<Result<_, _>>()?
    } else if version >= 4 {
        // A YAML text inside a string (the old layout).
        string(m, "offered_qos_profiles", &at_m)?;
        Vec::new()
    } else {
        Vec::new()
    };
    let type_hash = if version >= 7 {
        string(m, "type_description_hash", &at_m)?
    } else {
        String::new()
    };
    Ok(Topic {
        name: string(m, "name", &at_m)?,
        type_name: string(m, "type", &at_m)?,
        serialization_format: string(m, "serialization_format", &at_m)?,
        qos,
        type_hash,
        message_count: uint(node, "message_count", at)?,
    })
}

/// Decode a `metadata.yaml` text as rosbag2's `MetadataIo::read_metadata` does.
pub fn decode(text: &str) -> Result<Metadata, String> {
    let root: Value = serde_yaml_ng::from_str(text).map_err(|e| e.to_string())?;
    let at = "rosbag2_bagfile_information";
    let i = get(&root, at, "metadata.yaml")?;
    let version = get(i, "version", at)?
        .as_i64()
        .ok_or_else(|| format!("{at}.version: an integer is due"))?;
    let duration = get(i, "duration", at)?;
    let start = get(i, "starting_time", at)?;
    let topics = seq(i, "topics_with_message_count", at)?
        .iter()
        .enumerate()
        .map(|(k, t)| topic(t, version, &format!("{at}.topics_with_message_count[{k}]")))
        .collect::<Result<_, _>>()?;
    let relative_file_paths = seq(i, "relative_file_paths", at)?
        .iter()
        .map(|p| {
            p.as_str()
                .map(str::to_string)
                .ok_or_else(|| format!("{at}.relative_file_paths: strings are due"))
        })
        .collect::<Result<_, _>>()?;
    if version >= 3 {
        string(i, "compression_format", at)?;
        string(i, "compression_mode", at)?;
    }
    let mut files = Vec::new();
    if version >= 5 {
        for (k, f) in seq(i, "files", at)?.iter().enumerate() {
            let at_f = format!("{at}.files[{k}]");
            files.push((
                string(f, "path", &at_f)?,
                uint(
                    get(f, "starting_time", &at_f)?,
                    "nanoseconds_since_epoch",
                    &at_f,
                )?,
                uint(get(f, "duration", &at_f)?, "nanoseconds", &at_f)?,
                uint(f, "message_count", &at_f)?,
            ));
        }
    }
    if version >= 6 {
        let cd = get(i, "custom_data", at)?
            .as_mapping()
            .ok_or_else(|| format!("{at}.custom_data: a map is due"))?;
        for (k, v) in cd {
            if k.as_str().is_none() || !(v.is_string() || v.is_number() || v.is_bool()) {
                return Err(format!("{at}.custom_data: string keys and values are due"));
            }
        }
    }
    let ros_distro = if version >= 8 {
        string(i, "ros_distro", at)?
    } else {
        String::new()
    };
    Ok(Metadata {
        version,
        storage_identifier: string(i, "storage_identifier", at)?,
        duration_ns: uint(duration, "nanoseconds", &format!("{at}.duration"))?,
        starting_time_ns: uint(
            start,
            "nanoseconds_since_epoch",
            &format!("{at}.starting_time"),
        )?,
        message_count: uint(i, "message_count", at)?,
        topics,
        relative_file_paths,
        files,
        ros_distro,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const V9: &str = "rosbag2_bagfile_information:
  version: 9
  storage_identifier: mcap
  duration: {nanoseconds: 5}
  starting_time: {nanoseconds_since_epoch: 7}
  message_count: 1
  topics_with_message_count:
    - topic_metadata:
        name: /a
        type: std_msgs/msg/String
        serialization_format: cdr
        offered_qos_profiles:
          - history: keep_last
            depth: 10
            reliability: reliable
            durability: volatile
            deadline: {sec: 9223372036, nsec: 854775807}
            lifespan: {sec: 9223372036, nsec: 854775807}
            liveliness: automatic
            liveliness_lease_duration: {sec: 9223372036, nsec: 854775807}
            avoid_ros_namespace_conventions: false
        type_description_hash: RIHS01_df668c740482bbd48fb39d76a70dfd4bd59db1288021743503259e948f6b1a18
      message_count: 1
  compression_format: ''
  compression_mode: ''
  relative_file_paths: [a_0.mcap]
  files:
    - path: a_0.mcap
      starting_time: {nanoseconds_since_epoch: 7}
      duration: {nanoseconds: 5}
      message_count: 1
  custom_data: {}
  ros_distro: jazzy
";

    #[test]
    fn a_jazzy_file_decodes_and_a_string_qos_in_version_9_does_not() {
        let m = decode(V9).unwrap();
        assert_eq!(m.topics[0].qos[0].reliability, "reliable");
        assert_eq!(m.files[0].1, 7);
        let qos_start = V9.find("        offered_qos_profiles:").unwrap();
        let qos_end = V9.find("        type_description_hash").unwrap();
        let as_string = format!(
            "{}        offered_qos_profiles: \"- history: keep_last\\n\"\n{}",
            &V9[..qos_start],
            &V9[qos_end..]
        );
        assert!(
            decode(&as_string)
                .unwrap_err()
                .contains("a sequence is due")
        );
        // Version 8 read the string; it requires no sequence.
        assert!(decode(&as_string.replace("version: 9", "version: 8")).is_ok());
        assert!(decode(&V9.replace("  ros_distro: jazzy\n", "")).is_err());
        assert!(decode(&V9.replace("reliability: reliable", "reliability: 1")).is_err());
    }
}
