//! A sequence of at most `CAP` items in fixed storage.
//!
//! On the wire it is a postcard sequence (a varint length, then the items).
//! Decoding a longer one does not fail: the first `CAP` items are kept and
//! the length declared is remembered, so the firmware can answer with a
//! clear error ("20 neighbours, at most 16") instead of a bare decode error.

use core::fmt;
use core::marker::PhantomData;
use serde::de::{SeqAccess, Visitor};
use serde::ser::SerializeSeq;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// At most `CAP` items of `T`, and the length the sender declared.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounded<T, const CAP: usize> {
    items: [T; CAP],
    len: usize,
    declared: usize,
}

impl<T: Copy + Default, const CAP: usize> Bounded<T, CAP> {
    /// No items.
    pub fn new() -> Self {
        Bounded {
            items: [T::default(); CAP],
            len: 0,
            declared: 0,
        }
    }

    /// The items of `slice`; `None` when it holds more than `CAP`.
    pub fn from_slice(slice: &[T]) -> Option<Self> {
        let mut b = Self::new();
        for &x in slice {
            b.push(x)?;
        }
        Some(b)
    }

    /// Appends `x`; `None` (nothing stored) when full.
    pub fn push(&mut self, x: T) -> Option<()> {
        let slot = self.items.get_mut(self.len)?;
        *slot = x;
        self.len += 1;
        self.declared = self.len;
        Some(())
    }

    /// The items kept.
    pub fn as_slice(&self) -> &[T] {
        &self.items[..self.len]
    }

    /// The length the sender declared (more than `CAP` when it sent too
    /// many).
    pub fn declared(&self) -> usize {
        self.declared
    }

    /// Whether the sender sent more than `CAP` items.
    pub fn overflowed(&self) -> bool {
        self.declared > self.len
    }
}

impl<T: Copy + Default, const CAP: usize> Default for Bounded<T, CAP> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Serialize, const CAP: usize> Serialize for Bounded<T, CAP> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut seq = s.serialize_seq(Some(self.len))?;
        for x in &self.items[..self.len] {
            seq.serialize_element(x)?;
        }
        seq.end()
    }
}

struct BoundedVisitor<T, const CAP: usize>(PhantomData<T>);

impl<'de, T, const CAP: usize> Visitor<'de> for BoundedVisitor<T, CAP>
where
    T: Deserialize<'de> + Copy + Default,
{
    type Value = Bounded<T, CAP>;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a sequence")
    }

    fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Self::Value, A::Error> {
        let mut b = Bounded::new();
        // Every item is read, so that what follows the sequence decodes;
        // those beyond the capacity are counted, not kept.
        while let Some(x) = seq.next_element::<T>()? {
            if b.len < CAP {
                b.items[b.len] = x;
                b.len += 1;
            }
            b.declared += 1;
        }
        Ok(b)
    }
}

impl<'de, T, const CAP: usize> Deserialize<'de> for Bounded<T, CAP>
where
    T: Deserialize<'de> + Copy + Default,
{
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_seq(BoundedVisitor::<T, CAP>(PhantomData))
    }
}
