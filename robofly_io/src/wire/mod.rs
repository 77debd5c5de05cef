//! ROS 2 message types of the rig interface as serde structs, their CDR encoding and their
//! `.msg` schema texts.
//!
//! Every type here serializes with [`cdr_encoding`] to exactly the bytes a ROS 2 node
//! (rclcpp/rclpy over any RMW) puts on the wire for the same message: plain (final, XCDR1)
//! structs, fields in `.msg` order, `string` as length-prefixed NUL-terminated UTF-8,
//! `T[]` as a `u32` count followed by the elements. Empty ROS messages carry the
//! `structure_needs_at_least_one_member: u8` member that rosidl generates for them.
//!
//! The schema text of each type ([`RosMessage::schema_text`]) is the `ros2msg` form used in
//! rosbag2 MCAP files: the type's own definition, then each dependency after a line of 80 `=`
//! and `MSG: pkg/Type`.

mod control;
mod msgs;
mod scaling;
mod schema;
pub mod type_hash;

pub use control::*;
pub use msgs::*;
pub use scaling::*;
pub use schema::{definition, schema_text_for};

use byteorder::LittleEndian;
use serde::{Serialize, de::DeserializeOwned};

/// The 4-byte encapsulation header of a little-endian plain CDR payload (`CDR_LE`).
pub const CDR_LE_HEADER: [u8; 4] = [0x00, 0x01, 0x00, 0x00];

/// A ROS 2 message type: serde struct + ROS type name + `.msg` definition.
pub trait RosMessage:
    Serialize
    + DeserializeOwned
    + ros2_client::Message
    + Clone
    + std::fmt::Debug
    + Send
    + Sync
    + 'static
{
    /// ROS package of the type, e.g. `geometry_msgs`.
    const PACKAGE: &'static str;
    /// Type name inside the package, e.g. `WrenchStamped`.
    const NAME: &'static str;

    /// Full ROS 2 type name, e.g. `geometry_msgs/msg/WrenchStamped`.
    fn type_name() -> String {
        format!("{}/msg/{}", Self::PACKAGE, Self::NAME)
    }

    /// DDS type name used on the wire, e.g. `geometry_msgs::msg::dds_::WrenchStamped_`.
    fn dds_type_name() -> String {
        format!("{}::msg::dds_::{}_", Self::PACKAGE, Self::NAME)
    }

    /// `ros2msg` schema text with all dependencies appended.
    fn schema_text() -> String {
        // Every RosMessage implementor has a definition in the schema table; a missing one is
        // a programming error caught by the unit test `every_type_has_a_schema`.
        schema_text_for(&format!("{}/{}", Self::PACKAGE, Self::NAME)).unwrap_or_default()
    }

    /// RIHS01 type hash (`RIHS01_` + 64 hex digits) of the type's description, as ROS 2 Jazzy
    /// computes it ([`type_hash`]); empty if the schema cannot be hashed (a programming error
    /// caught by the unit test `every_interface_type_has_a_hash`).
    fn type_hash() -> String {
        type_hash::rihs01(&Self::type_name(), &Self::schema_text()).unwrap_or_default()
    }
}

/// Errors of CDR encoding and decoding.
#[derive(Debug, thiserror::Error)]
pub enum WireError {
    /// Serialization failed (only possible for values serde cannot represent in CDR).
    #[error("CDR encoding of {type_name} failed: {source}")]
    Encode {
        /// ROS type name.
        type_name: String,
        /// Underlying error.
        source: cdr_encoding::Error,
    },
    /// The payload is not a valid CDR encoding of the type.
    #[error("CDR decoding of {type_name} from {len} bytes failed: {source}")]
    Decode {
        /// ROS type name.
        type_name: String,
        /// Payload length (bytes).
        len: usize,
        /// Underlying error.
        source: cdr_encoding::Error,
    },
    /// The payload is too short or has an encapsulation other than CDR_LE / CDR_BE.
    #[error("payload of {type_name} has unsupported encapsulation header {header:02x?}")]
    Encapsulation {
        /// ROS type name.
        type_name: String,
        /// The first bytes of the payload.
        header: Vec<u8>,
    },
}

/// Encode a message as a serialized ROS 2 payload: `CDR_LE` header + little-endian CDR body.
/// This is the payload format of rosbag2 MCAP files and of the iceoryx2 transport.
pub fn encode<M: RosMessage>(msg: &M) -> Result<Vec<u8>, WireError> {
    let mut out = Vec::with_capacity(64);
    encode_into(&mut out, msg)?;
    Ok(out)
}

/// [`encode`] into `out` (cleared first; its allocation is reused).
pub fn encode_into<M: RosMessage>(out: &mut Vec<u8>, msg: &M) -> Result<(), WireError> {
    out.clear();
    encode_to(out, msg)
}

/// [`encode`] written to `out` (the header, then the CDR body).
pub fn encode_to<M: RosMessage>(mut out: impl std::io::Write, msg: &M) -> Result<(), WireError> {
    let err = |source| WireError::Encode {
        type_name: M::type_name(),
        source,
    };
    out.write_all(&CDR_LE_HEADER)
        .map_err(|e| err(cdr_encoding::Error::Io(e)))?;
    cdr_encoding::to_writer::<M, LittleEndian, _>(out, msg).map_err(err)
}

/// Decode a serialized ROS 2 payload (encapsulation header + CDR body, either byte order).
pub fn decode<M: RosMessage>(payload: &[u8]) -> Result<M, WireError> {
    decode_named(payload, &M::type_name())
}

/// [`decode`] for a type that is not a [`RosMessage`] (an older layout of one), named
/// `type_name` in errors.
pub(crate) fn decode_de<M: serde::de::DeserializeOwned>(payload: &[u8]) -> Result<M, WireError> {
    decode_named(payload, "an older layout")
}

fn decode_named<M: serde::de::DeserializeOwned>(
    payload: &[u8],
    type_name: &str,
) -> Result<M, WireError> {
    let header = payload.get(..4).ok_or_else(|| WireError::Encapsulation {
        type_name: type_name.to_string(),
        header: payload.to_vec(),
    })?;
    let body = &payload[4..];
    let result = match (header[0], header[1]) {
        (0x00, 0x01) => cdr_encoding::from_bytes::<M, LittleEndian>(body),
        (0x00, 0x00) => cdr_encoding::from_bytes::<M, byteorder::BigEndian>(body),
        _ => {
            return Err(WireError::Encapsulation {
                type_name: type_name.to_string(),
                header: header.to_vec(),
            });
        }
    };
    result.map(|(m, _)| m).map_err(|source| WireError::Decode {
        type_name: type_name.to_string(),
        len: payload.len(),
        source,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wrench_stamped_bytes_match_hand_encoded_cdr() {
        let msg = WrenchStamped {
            header: Header {
                stamp: Time { sec: 1, nanosec: 2 },
                frame_id: "ab".into(),
            },
            wrench: Wrench {
                force: Vector3 {
                    x: 1.0,
                    y: 2.0,
                    z: 3.0,
                },
                torque: Vector3 {
                    x: 4.0,
                    y: 5.0,
                    z: 6.0,
                },
            },
        };
        let bytes = encode(&msg).unwrap();
        let mut expected = vec![0, 1, 0, 0];
        expected.extend_from_slice(&1i32.to_le_bytes());
        expected.extend_from_slice(&2u32.to_le_bytes());
        expected.extend_from_slice(&3u32.to_le_bytes()); // "ab\0"
        expected.extend_from_slice(b"ab\0");
        // body offset 15 -> pad to 16 for f64 (alignment is relative to the body start)
        expected.push(0);
        for v in [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0] {
            expected.extend_from_slice(&v.to_le_bytes());
        }
        assert_eq!(bytes, expected);
        let back: WrenchStamped = decode(&bytes).unwrap();
        assert_eq!(back, msg);
    }

    #[test]
    fn trigger_request_has_placeholder_byte() {
        let bytes = encode(&TriggerRequest::default()).unwrap();
        assert_eq!(bytes, vec![0, 1, 0, 0, 0]);
    }

    #[test]
    fn bad_header_is_an_error() {
        let e = decode::<Clock>(&[7, 7, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]).unwrap_err();
        assert!(matches!(e, WireError::Encapsulation { .. }));
        let e = decode::<Clock>(&[0, 1]).unwrap_err();
        assert!(matches!(e, WireError::Encapsulation { .. }));
        let e = decode::<JointState>(&[0, 1, 0, 0, 1]).unwrap_err();
        assert!(matches!(e, WireError::Decode { .. }));
    }

    #[test]
    fn joint_trajectory_round_trips() {
        let msg = JointTrajectory {
            header: Header::default(),
            joint_names: vec!["left_stroke".into(), "right_stroke".into()],
            points: vec![JointTrajectoryPoint {
                positions: vec![0.1, -0.2],
                velocities: vec![1.0, 2.0],
                accelerations: vec![],
                effort: vec![],
                time_from_start: Duration {
                    sec: 0,
                    nanosec: 1_000_000,
                },
            }],
        };
        let back: JointTrajectory = decode(&encode(&msg).unwrap()).unwrap();
        assert_eq!(back, msg);
    }

    /// A batch of `n` samples in the force/torque form, from codes through `C`.
    fn gauge_batch(n: usize) -> (WrenchBatch, WrenchBatch) {
        let cal: Vec<f64> = (0..36)
            .map(|k| if k % 7 == 0 { 2.5 } else { 0.01 * k as f64 })
            .collect();
        let c = nalgebra::Matrix6::from_row_slice(&cal);
        let (lsb, tare) = (20.0 / 65536.0, vec![0.01, -0.02, 0.0, 0.003, 0.1, -0.1]);
        let codes: Vec<i32> = (0..6 * n as i32)
            .map(|k| (k * 7919) % 65536 - 32768)
            .collect();
        let w: Vec<[f64; 6]> = codes
            .chunks(6)
            .map(|g| gauge_wrench(&c, lsb, &tare, g))
            .collect();
        let header = Header {
            stamp: Time::from_nanos(5_000_000),
            frame_id: "s".into(),
        };
        let v = |a: &[f64]| Vector3 {
            x: a[0],
            y: a[1],
            z: a[2],
        };
        let ft = WrenchBatch {
            header: header.clone(),
            sample_period_ns: 1_000_000,
            first_index: 5,
            force: w.iter().map(|w| v(&w[..3])).collect(),
            torque: w.iter().map(|w| v(&w[3..])).collect(),
            flags: vec![0; n],
            ..Default::default()
        };
        let gauge = WrenchBatch {
            force: vec![],
            torque: vec![],
            gauge_code: codes,
            gauge_lsb_v: lsb,
            gauge_tare_v: tare,
            calibration: cal,
            ..ft.clone()
        };
        (ft, gauge)
    }

    #[test]
    fn both_forms_of_a_wrench_batch_give_the_same_samples() {
        let (ft, gauge) = gauge_batch(100);
        assert!(!ft.is_gauge_form() && gauge.is_gauge_form());
        assert_eq!((ft.len(), gauge.len()), (100, 100));
        assert_eq!((ft.inconsistency(), gauge.inconsistency()), (None, None));
        let a: Vec<_> = ft.samples().collect();
        let back: WrenchBatch = decode(&encode(&gauge).unwrap()).unwrap();
        let b: Vec<_> = back.samples().collect();
        assert_eq!(a.len(), 100);
        for (x, y) in a.iter().zip(&b) {
            assert_eq!(x.0, y.0);
            assert_eq!(x.1.map(f64::to_bits), y.1.map(f64::to_bits));
        }
        assert_eq!(a[1].0, 6_000_000);
        // Smaller on the wire: 24 bytes of codes per sample against 48 of doubles (and the
        // codes compress far better).
        let (g, f) = (encode(&gauge).unwrap().len(), encode(&ft).unwrap().len());
        assert!(g * 100 < f * 65, "{g} vs {f}");
        // Broken batches say what is wrong.
        let mut both = gauge.clone();
        both.force = ft.force.clone();
        assert!(both.inconsistency().unwrap().contains("both forms"));
        let mut short = gauge.clone();
        short.calibration.pop();
        assert!(short.inconsistency().unwrap().contains("35 calibration"));
        let mut flags = ft.clone();
        flags.flags.pop();
        assert!(flags.inconsistency().unwrap().contains("99 flags"));
    }

    #[test]
    fn a_wrench_batch_of_the_older_layout_is_read() {
        // The layout without the gauge-form fields, as older recordings hold it.
        let (ft, _) = gauge_batch(3);
        let v1 = msgs::WrenchBatchV1 {
            header: ft.header.clone(),
            sample_period_ns: ft.sample_period_ns,
            first_index: ft.first_index,
            force: ft.force.clone(),
            torque: ft.torque.clone(),
            flags: ft.flags.clone(),
        };
        let mut bytes = CDR_LE_HEADER.to_vec();
        cdr_encoding::to_writer::<_, LittleEndian, _>(&mut bytes, &v1).unwrap();
        assert!(decode::<WrenchBatch>(&bytes).is_err());
        assert_eq!(decode_wrench_batch(&bytes).unwrap(), ft);
        assert_eq!(decode_wrench_batch(&encode(&ft).unwrap()).unwrap(), ft);
        assert!(decode_wrench_batch(&bytes[..bytes.len() - 9]).is_err());
    }
}
