//! A fiber family's `direction`: one vector for every fiber (the paper's
//! families), or a mean direction drawn for each fiber so that the network
//! has no preferred direction.
//!
//! In TOML the key holds either a vector (`direction = [1, 0, 0]`) or a
//! string (`direction = "isotropic_in_plane"`, `direction = "isotropic"`);
//! a vector is written back as the same array, so a scene with a vector
//! reads, prints and hashes as before.

use serde::de::{self, SeqAccess, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use std::fmt;

/// The strings `direction` accepts, in the order the error lists them.
pub const DIRECTION_OPTIONS: [&str; 2] = ["isotropic_in_plane", "isotropic"];

/// A family's preferred direction d of Eq. (1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FamilyDirection {
    /// The same d for every fiber (need not be normalised).
    Vector([f64; 3]),
    /// Each fiber's d drawn uniformly in angle in the plane normal to the
    /// family's `plane_normal` (default z: the membrane's x–y plane).
    IsotropicInPlane,
    /// Each fiber's d drawn uniformly on the unit sphere.
    Isotropic,
}

impl FamilyDirection {
    /// The vector, when every fiber shares it.
    pub fn vector(&self) -> Option<[f64; 3]> {
        match self {
            FamilyDirection::Vector(v) => Some(*v),
            _ => None,
        }
    }

    /// The TOML string of a drawn direction (none for a vector).
    pub fn option_name(&self) -> Option<&'static str> {
        match self {
            FamilyDirection::Vector(_) => None,
            FamilyDirection::IsotropicInPlane => Some(DIRECTION_OPTIONS[0]),
            FamilyDirection::Isotropic => Some(DIRECTION_OPTIONS[1]),
        }
    }
}

impl From<[f64; 3]> for FamilyDirection {
    fn from(v: [f64; 3]) -> Self {
        FamilyDirection::Vector(v)
    }
}

impl Serialize for FamilyDirection {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match (self, self.option_name()) {
            (FamilyDirection::Vector(v), _) => v.serialize(s),
            (_, Some(name)) => s.serialize_str(name),
            (_, None) => unreachable!("only a vector has no option name"),
        }
    }
}

impl<'de> Deserialize<'de> for FamilyDirection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_any(DirectionVisitor)
    }
}

struct DirectionVisitor;

impl<'de> Visitor<'de> for DirectionVisitor {
    type Value = FamilyDirection;

    fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
        write!(
            f,
            "a vector [x, y, z] or one of \"{}\"",
            DIRECTION_OPTIONS.join("\", \"")
        )
    }

    fn visit_str<E: de::Error>(self, v: &str) -> Result<FamilyDirection, E> {
        match v {
            "isotropic_in_plane" => Ok(FamilyDirection::IsotropicInPlane),
            "isotropic" => Ok(FamilyDirection::Isotropic),
            other => Err(E::custom(format!(
                "direction = {other:?} is not a direction: expected a vector [x, y, z] or one of \"{}\"",
                DIRECTION_OPTIONS.join("\", \"")
            ))),
        }
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FamilyDirection, A::Error> {
        let mut v = [0.0; 3];
        for (k, x) in v.iter_mut().enumerate() {
            *x = seq
                .next_element()?
                .ok_or_else(|| de::Error::invalid_length(k, &"an array of length 3"))?;
        }
        if seq.next_element::<de::IgnoredAny>()?.is_some() {
            return Err(de::Error::invalid_length(4, &"an array of length 3"));
        }
        Ok(FamilyDirection::Vector(v))
    }
}
