//! Serde adapters that convert configuration units (degrees) to SI (radians) at the edge, so
//! that memory never holds degrees.

/// `f64` stored in radians, written in degrees.
pub mod deg {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialize radians as degrees.
    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_f64(v.to_degrees())
    }

    /// Deserialize degrees into radians.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(f64::deserialize(d)?.to_radians())
    }
}

/// `[f64; 3]` stored in radians, written in degrees.
pub mod deg3 {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Serialize radians as degrees.
    pub fn serialize<S: Serializer>(v: &[f64; 3], s: S) -> Result<S::Ok, S::Error> {
        use serde::Serialize;
        [v[0].to_degrees(), v[1].to_degrees(), v[2].to_degrees()].serialize(s)
    }

    /// Deserialize degrees into radians.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 3], D::Error> {
        let v = <[f64; 3]>::deserialize(d)?;
        Ok([v[0].to_radians(), v[1].to_radians(), v[2].to_radians()])
    }
}
