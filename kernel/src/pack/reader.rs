//! The bounds-checked byte cursor the pack's readers share, and reads of packed numbers.

use crate::error::Error;
use crate::geom::vec::Vec3;
use crate::num::Real;

/// A bounds-checked cursor over a pack's bytes.
#[derive(Clone, Copy, Debug)]
pub(super) struct Reader<'a> {
    pub(super) bytes: &'a [u8],
}

impl<'a> Reader<'a> {
    pub(super) fn take(&mut self, n: usize) -> Result<&'a [u8], Error> {
        if n > self.bytes.len() {
            return Err(Error::BadPack);
        }
        let (head, tail) = self.bytes.split_at(n);
        self.bytes = tail;
        Ok(head)
    }
    pub(super) fn array<const N: usize>(&mut self) -> Result<[u8; N], Error> {
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N)?);
        Ok(a)
    }
    pub(super) fn u8(&mut self) -> Result<u8, Error> {
        Ok(self.array::<1>()?[0])
    }
    pub(super) fn u16(&mut self) -> Result<u16, Error> {
        Ok(u16::from_le_bytes(self.array()?))
    }
    pub(super) fn u32(&mut self) -> Result<u32, Error> {
        Ok(u32::from_le_bytes(self.array()?))
    }
    pub(super) fn f64(&mut self) -> Result<f64, Error> {
        Ok(f64::from_le_bytes(self.array()?))
    }
    pub(super) fn real<R: Real>(&mut self) -> Result<R, Error> {
        Ok(R::from_f64(self.f64()?))
    }
    pub(super) fn raw3(&mut self) -> Result<[f64; 3], Error> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }
    pub(super) fn v3<R: Real>(&mut self) -> Result<Vec3<R>, Error> {
        let [x, y, z] = self.raw3()?;
        Ok(Vec3::from_f64(x, y, z))
    }
    /// Skips `count` items of `size` bytes, refusing counts whose size overflows.
    pub(super) fn skip(&mut self, count: usize, size: usize) -> Result<&'a [u8], Error> {
        self.take(count.checked_mul(size).ok_or(Error::BadPack)?)
    }
}

/// The `i`-th little-endian `f64` of `b` (0 past its end).
pub(super) fn f64_at(b: &[u8], i: usize) -> f64 {
    let mut a = [0u8; 8];
    if let Some(s) = b.get(i * 8..i * 8 + 8) {
        a.copy_from_slice(s);
    }
    f64::from_le_bytes(a)
}

/// The little-endian `u32` at byte `i` of `b` (0 past its end).
pub(super) fn u32_at(b: &[u8], i: usize) -> u32 {
    let mut a = [0u8; 4];
    if let Some(s) = b.get(i..i + 4) {
        a.copy_from_slice(s);
    }
    u32::from_le_bytes(a)
}
