//! FMU state: in-memory snapshots (`fmi2GetFMUstate` / `fmi2SetFMUstate` /
//! `fmi2FreeFMUstate`) and their serialised form (`fmi2SerializedFMUstateSize` /
//! `fmi2SerializeFMUstate` / `fmi2DeSerializeFMUstate`).
//!
//! A snapshot is a boxed copy of values (the FMI-layer bookkeeping and the model, which holds
//! the simulation by value): no pointer into the instance. Its serialised form is
//!
//! ```text
//! magic "IDLERATL" (8 bytes) | format version u32 | GUID (u32 length + UTF-8)
//! | total length u64 (the whole buffer, checksum included)
//! | FMI-layer values | model values (parameters, inputs, Simulation::serialize_state bytes)
//! | checksum u64 (FNV-1a 64 of every byte before it)
//! ```
//!
//! all little-endian. Deserialisation rejects, with a message naming the reason, a buffer with
//! another magic, version or GUID, a length that differs from the buffer's, a checksum that
//! does not match (corruption), a truncated field or trailing bytes.

/// First bytes of a serialised state.
pub const STATE_MAGIC: [u8; 8] = *b"IDLERATL";
/// Version of the serialised layout (2: the outputs are part of the model values; 3: the
/// jump-correction switch; 4: the clearance overrides as plain Reals, 0 = the file's value;
/// 5: production mode's iteration matrix and predictor slope, kept from one step to the next;
/// 6: the step that matrix was built for; 7: the `solver.max_step` parameter; 8: the
/// `solver.speed_scaled_max_step` parameter; 9: the held-angle warning flag and a fingerprint of
/// the transmission definition, so that a state restores only onto the gearbox it was saved
/// with; 10: that fingerprint leaves out the free-text `description`; 11: the built-in
/// excitation's parameters, `excitation.enabled`, the mean speed and the four orders' number,
/// amplitude and phase; 12: the outputs' `wheel_rattle_ratio`; 13: the count of steps that held
/// the angle before the last one, for the Discard's advice).
pub const STATE_FORMAT_VERSION: u32 = 13;
/// Marks a live in-memory snapshot (best-effort check of pointers handed back by the master).
pub const SNAPSHOT_MAGIC: u64 = 0x4944_4c45_5354_4154; // "IDLESTAT"

/// Append-only little-endian writer.
#[derive(Debug, Default, Clone)]
pub struct ByteWriter {
    buf: Vec<u8>,
}

impl ByteWriter {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn into_bytes(self) -> Vec<u8> {
        self.buf
    }

    pub fn len(&self) -> usize {
        self.buf.len()
    }

    pub fn is_empty(&self) -> bool {
        self.buf.is_empty()
    }

    pub fn raw(&mut self, bytes: &[u8]) {
        self.buf.extend_from_slice(bytes);
    }

    pub fn u8(&mut self, v: u8) {
        self.buf.push(v);
    }

    pub fn bool(&mut self, v: bool) {
        self.u8(u8::from(v));
    }

    pub fn u32(&mut self, v: u32) {
        self.raw(&v.to_le_bytes());
    }

    pub fn i32(&mut self, v: i32) {
        self.raw(&v.to_le_bytes());
    }

    pub fn u64(&mut self, v: u64) {
        self.raw(&v.to_le_bytes());
    }

    pub fn f64(&mut self, v: f64) {
        self.raw(&v.to_le_bytes());
    }

    pub fn opt_f64(&mut self, v: Option<f64>) {
        match v {
            Some(x) => {
                self.bool(true);
                self.f64(x);
            }
            None => self.bool(false),
        }
    }

    /// Length-prefixed (u64) bytes.
    pub fn bytes(&mut self, v: &[u8]) {
        self.u64(v.len() as u64);
        self.raw(v);
    }

    /// Length-prefixed (u64) UTF-8.
    pub fn str(&mut self, v: &str) {
        self.bytes(v.as_bytes());
    }

    /// Overwrite 8 bytes at `offset` (used to patch the total length).
    fn patch_u64(&mut self, offset: usize, v: u64) {
        if let Some(dst) = self.buf.get_mut(offset..offset + 8) {
            dst.copy_from_slice(&v.to_le_bytes());
        }
    }
}

/// Reader over a byte slice; every read names the field it was reading when it fails.
#[derive(Debug, Clone)]
pub struct ByteReader<'a> {
    bytes: &'a [u8],
    pos: usize,
}

impl<'a> ByteReader<'a> {
    pub fn new(bytes: &'a [u8]) -> Self {
        Self { bytes, pos: 0 }
    }

    /// Bytes not read yet.
    pub fn remaining(&self) -> usize {
        self.bytes.len().saturating_sub(self.pos)
    }

    pub fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|&e| e <= self.bytes.len());
        match end.and_then(|e| self.bytes.get(self.pos..e)) {
            Some(s) => {
                self.pos += n;
                Ok(s)
            }
            None => Err(format!(
                "truncated: {n} bytes of `{field}` expected at offset {}, {} left",
                self.pos,
                self.remaining()
            )),
        }
    }

    fn array<const N: usize>(&mut self, field: &str) -> Result<[u8; N], String> {
        let s = self.take(N, field)?;
        let mut a = [0u8; N];
        a.copy_from_slice(s);
        Ok(a)
    }

    pub fn u8(&mut self, field: &str) -> Result<u8, String> {
        Ok(self.array::<1>(field)?[0])
    }

    pub fn bool(&mut self, field: &str) -> Result<bool, String> {
        match self.u8(field)? {
            0 => Ok(false),
            1 => Ok(true),
            other => Err(format!("`{field}`: invalid boolean byte {other}")),
        }
    }

    pub fn u32(&mut self, field: &str) -> Result<u32, String> {
        Ok(u32::from_le_bytes(self.array(field)?))
    }

    pub fn i32(&mut self, field: &str) -> Result<i32, String> {
        Ok(i32::from_le_bytes(self.array(field)?))
    }

    pub fn u64(&mut self, field: &str) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.array(field)?))
    }

    pub fn f64(&mut self, field: &str) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.array(field)?))
    }

    pub fn opt_f64(&mut self, field: &str) -> Result<Option<f64>, String> {
        if self.bool(field)? {
            Ok(Some(self.f64(field)?))
        } else {
            Ok(None)
        }
    }

    pub fn bytes(&mut self, field: &str) -> Result<&'a [u8], String> {
        let n = self.u64(field)?;
        let n = usize::try_from(n).map_err(|_| format!("`{field}`: length {n} too large"))?;
        self.take(n, field)
    }

    pub fn str(&mut self, field: &str) -> Result<String, String> {
        let b = self.bytes(field)?;
        String::from_utf8(b.to_vec()).map_err(|_| format!("`{field}`: not UTF-8"))
    }
}

/// 64-bit FNV-1a (the checksum of a serialised state).
pub fn fnv1a_64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Wrap `payload` (written by `write_payload`) into the versioned, GUID-tagged, length- and
/// checksum-protected serialised form.
pub fn seal(guid: &str, write_payload: impl FnOnce(&mut ByteWriter)) -> Vec<u8> {
    let mut w = ByteWriter::new();
    w.raw(&STATE_MAGIC);
    w.u32(STATE_FORMAT_VERSION);
    w.u32(guid.len() as u32);
    w.raw(guid.as_bytes());
    let length_offset = w.len();
    w.u64(0);
    write_payload(&mut w);
    let total = (w.len() + 8) as u64;
    w.patch_u64(length_offset, total);
    let mut bytes = w.into_bytes();
    let checksum = fnv1a_64(&bytes);
    bytes.extend_from_slice(&checksum.to_le_bytes());
    bytes
}

/// Check the envelope of a serialised state and return a reader positioned at the payload
/// (the checksum excluded). Every rejection says why.
pub fn open<'a>(bytes: &'a [u8], guid: &str) -> Result<ByteReader<'a>, String> {
    let mut r = ByteReader::new(bytes);
    let magic = r.take(STATE_MAGIC.len(), "magic")?;
    if magic != STATE_MAGIC {
        return Err(format!(
            "not an IdleRattle FMU state (magic {:02x?}, expected \"IDLERATL\")",
            magic
        ));
    }
    let version = r.u32("format version")?;
    if version != STATE_FORMAT_VERSION {
        return Err(format!(
            "format version {version} is not supported (this FMU reads version {STATE_FORMAT_VERSION})"
        ));
    }
    let guid_len = r.u32("GUID length")? as usize;
    let saved_guid = r.take(guid_len, "GUID")?;
    if saved_guid != guid.as_bytes() {
        return Err(format!(
            "GUID {} of the saved state differs from this FMU's {guid}",
            String::from_utf8_lossy(saved_guid)
        ));
    }
    let total = r.u64("total length")?;
    if total != bytes.len() as u64 {
        return Err(format!(
            "length mismatch: the state says {total} bytes, {} were given (truncated or padded)",
            bytes.len()
        ));
    }
    let body_len = bytes.len().saturating_sub(8);
    let (body, tail) = bytes.split_at(body_len);
    let mut checksum = [0u8; 8];
    checksum.copy_from_slice(tail);
    if fnv1a_64(body) != u64::from_le_bytes(checksum) {
        return Err("checksum mismatch: the state is corrupted".into());
    }
    let header_len = bytes.len() - r.remaining();
    Ok(ByteReader::new(body.get(header_len..).unwrap_or_default()))
}

/// An in-memory FMU state: the FMI layer's values and a copy of the model.
#[derive(Debug, Clone)]
pub struct Snapshot<L, M> {
    /// [`SNAPSHOT_MAGIC`] while alive.
    pub magic: u64,
    pub layer: L,
    pub model: M,
}

impl<L, M> Snapshot<L, M> {
    pub fn new(layer: L, model: M) -> Self {
        Self {
            magic: SNAPSHOT_MAGIC,
            layer,
            model,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fnv1a_64_published_vectors() {
        assert_eq!(fnv1a_64(b""), 0xcbf29ce484222325);
        assert_eq!(fnv1a_64(b"a"), 0xaf63dc4c8601ec8c);
        assert_eq!(fnv1a_64(b"foobar"), 0x85944171f73967e8);
    }

    #[test]
    fn envelope_round_trip_and_rejections() {
        let bytes = seal("{g}", |w| {
            w.f64(1.5);
            w.str("x%#");
        });
        let mut r = open(&bytes, "{g}").unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(r.f64("a"), Ok(1.5));
        assert_eq!(r.str("b").as_deref(), Ok("x%#"));
        assert_eq!(r.remaining(), 0);

        let err = |b: &[u8], g: &str| open(b, g).err().unwrap_or_default();
        assert!(err(&bytes, "{h}").contains("GUID"));
        assert!(err(&bytes[..bytes.len() - 1], "{g}").contains("length"));
        assert!(err(&bytes[..5], "{g}").contains("truncated"));
        let mut corrupt = bytes.clone();
        corrupt[30] ^= 0x01;
        assert!(err(&corrupt, "{g}").contains("checksum"));
        let mut wrong_magic = bytes.clone();
        wrong_magic[0] = b'X';
        assert!(err(&wrong_magic, "{g}").contains("magic"));
        let mut wrong_version = bytes.clone();
        wrong_version[8] = (STATE_FORMAT_VERSION + 1) as u8;
        let expected = format!("version {}", STATE_FORMAT_VERSION + 1);
        assert!(err(&wrong_version, "{g}").contains(&expected));
    }
}
