//! Serde form of an optional part of the transducer whose default is *on*: `false` for none, a
//! table for one. A missing key takes the default, so `None` must be written as something
//! (TOML has no null): without this, an ideal transducer written to a run folder's `rig.toml`
//! came back with the default anti-alias filter, mount resonance and ADC.

use serde::de::{self, MapAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;
use std::marker::PhantomData;

/// `None` as `false`, `Some(t)` as `t`.
pub fn serialize<S: Serializer, T: Serialize>(v: &Option<T>, s: S) -> Result<S::Ok, S::Error> {
    match v {
        None => s.serialize_bool(false),
        Some(t) => t.serialize(s),
    }
}

/// `false` as `None`, a table as `Some`; `true` is refused (it names no configuration).
pub fn deserialize<'de, D, T>(d: D) -> Result<Option<T>, D::Error>
where
    D: Deserializer<'de>,
    T: Deserialize<'de>,
{
    struct OffOrTable<T>(PhantomData<T>);
    impl<'de, T: Deserialize<'de>> Visitor<'de> for OffOrTable<T> {
        type Value = Option<T>;
        fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
            f.write_str("`false` (none) or a table")
        }
        fn visit_bool<E: de::Error>(self, v: bool) -> Result<Self::Value, E> {
            if v {
                Err(E::custom(
                    "`true` names no configuration: give a table, or `false` for none",
                ))
            } else {
                Ok(None)
            }
        }
        fn visit_map<A: MapAccess<'de>>(self, map: A) -> Result<Self::Value, A::Error> {
            T::deserialize(de::value::MapAccessDeserializer::new(map)).map(Some)
        }
    }
    d.deserialize_any(OffOrTable(PhantomData))
}
