//! Encoding plugin state for snapshots: little-endian `f64`/`u64` in order, read back in the
//! same order. Floats round-trip bit for bit.
//!
//! ```
//! use invar_sdk::state::{StateReader, StateWriter};
//! let mut bytes = Vec::new();
//! StateWriter::new(&mut bytes).f64(0.1).u64(7);
//! let mut r = StateReader::new(&bytes);
//! assert_eq!((r.f64().unwrap(), r.u64().unwrap()), (0.1, 7));
//! r.finish().unwrap();
//! ```

/// Appends values to a state buffer.
pub struct StateWriter<'a>(&'a mut Vec<u8>);

impl<'a> StateWriter<'a> {
    /// Writes into `out` (appending).
    pub fn new(out: &'a mut Vec<u8>) -> StateWriter<'a> {
        StateWriter(out)
    }

    /// Appends a float.
    pub fn f64(&mut self, v: f64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }

    /// Appends an integer.
    pub fn u64(&mut self, v: u64) -> &mut Self {
        self.0.extend_from_slice(&v.to_le_bytes());
        self
    }
}

/// Reads values back in the order they were written.
pub struct StateReader<'a> {
    bytes: &'a [u8],
    at: usize,
}

impl<'a> StateReader<'a> {
    /// Reads `bytes` from the start.
    pub fn new(bytes: &'a [u8]) -> StateReader<'a> {
        StateReader { bytes, at: 0 }
    }

    fn take(&mut self) -> Result<[u8; 8], Option<String>> {
        let chunk = self
            .bytes
            .get(self.at..self.at + 8)
            .ok_or_else(|| Some(format!("state ends after {} bytes", self.bytes.len())))?;
        self.at += 8;
        Ok(chunk.try_into().expect("8 bytes"))
    }

    /// The next float.
    pub fn f64(&mut self) -> Result<f64, Option<String>> {
        self.take().map(f64::from_le_bytes)
    }

    /// The next integer.
    pub fn u64(&mut self) -> Result<u64, Option<String>> {
        self.take().map(u64::from_le_bytes)
    }

    /// Checks that everything was read.
    pub fn finish(&self) -> Result<(), Option<String>> {
        if self.at == self.bytes.len() {
            Ok(())
        } else {
            Err(Some(format!("{} bytes of state left over", self.bytes.len() - self.at)))
        }
    }
}
