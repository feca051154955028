//! The two wire formats of ROS messages, read field by field.
//!
//! - **ROS 2: CDR** (OMG DDS-XTypes, XCDR version 1, "plain CDR", as Fast DDS and Cyclone DDS
//!   write it and rosbag2 stores it): a 4-byte encapsulation header (`00 00` big-endian or
//!   `00 01` little-endian, then two option bytes), then the fields in declaration order, each
//!   primitive aligned to its own size (8 for `float64`) counted from the end of the header; a
//!   string is a `uint32` length that counts its terminating NUL, then the bytes and the NUL;
//!   a sequence is a `uint32` count, then its elements; a fixed array is its elements only.
//! - **ROS 1** (`roscpp` serialisation): little-endian, no alignment, a string is a `uint32`
//!   length (no NUL) then its bytes, a variable array a `uint32` count then its elements.
//!
//! The readers never copy a byte buffer (an image's pixels, a cloud's points): they borrow it
//! from the message. Every error names the message type and the field, and says how many
//! bytes the field needed and how many were left.
//!
//! The `cdr` crate (0.2, serde) was not taken: its errors do not name the field, a `uint8[]`
//! buffer goes through serde's sequence visitor byte by byte unless every message type is
//! declared with `serde_bytes`, and its last release is from 2021.

use std::fmt;

/// Which serialisation a message is in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Wire {
    /// ROS 2's CDR (MCAP message encoding `cdr`).
    Cdr,
    /// ROS 1's serialisation (MCAP message encoding `ros1`, and every ROS 1 bag).
    Ros1,
}

/// Why a message could not be decoded: one line with the message type, the field and what is
/// allowed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct WireError {
    /// The message type (`sensor_msgs/msg/Image`).
    pub message: String,
    /// The field (`data`, `header.frame_id`).
    pub field: String,
    /// What is wrong and what is allowed.
    pub reason: String,
}

impl fmt::Display for WireError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}.{}: {}", self.message, self.field, self.reason)
    }
}

impl std::error::Error for WireError {}

/// A cursor over one serialised message.
pub struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Where alignment is counted from (the end of CDR's encapsulation header).
    origin: usize,
    big_endian: bool,
    aligned: bool,
    message: &'a str,
}

impl<'a> Reader<'a> {
    /// A reader of `data` in `wire`; `message` names the type in errors. A CDR message must
    /// start with its encapsulation header (plain CDR, either byte order).
    pub fn new(wire: Wire, data: &'a [u8], message: &'a str) -> Result<Reader<'a>, WireError> {
        let mut reader = Reader {
            data,
            pos: 0,
            origin: 0,
            big_endian: false,
            aligned: false,
            message,
        };
        if wire == Wire::Cdr {
            let head = reader.take(4, "(encapsulation header)")?;
            reader.big_endian = match (head[0], head[1]) {
                (0, 0) => true,
                (0, 1) => false,
                (a, b) => {
                    return Err(reader.error(
                        "(encapsulation header)",
                        format!(
                            "representation {a:02x} {b:02x}; allowed: 00 00 (CDR big-endian) or 00 01 (CDR little-endian)"
                        ),
                    ));
                }
            };
            reader.origin = 4;
            reader.aligned = true;
        }
        Ok(reader)
    }

    /// An error at `field`.
    pub fn error(&self, field: &str, reason: impl Into<String>) -> WireError {
        WireError {
            message: self.message.to_string(),
            field: field.to_string(),
            reason: reason.into(),
        }
    }

    /// Skips to the next multiple of `n` (CDR only).
    fn align(&mut self, n: usize) {
        if self.aligned {
            let rel = self.pos - self.origin;
            let pad = (n - rel % n) % n;
            self.pos = (self.pos + pad).min(self.data.len().max(self.pos));
        }
    }

    /// The next `n` bytes.
    pub fn take(&mut self, n: usize, field: &str) -> Result<&'a [u8], WireError> {
        let left = self.data.len().saturating_sub(self.pos);
        if n > left {
            return Err(self.error(
                field,
                format!(
                    "needs {n} byte(s) at offset {}, the message has {left} left; allowed: a whole message",
                    self.pos
                ),
            ));
        }
        let bytes = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(bytes)
    }

    fn fixed<const N: usize>(&mut self, field: &str) -> Result<[u8; N], WireError> {
        self.align(N);
        let mut a = [0u8; N];
        a.copy_from_slice(self.take(N, field)?);
        if self.big_endian {
            a.reverse();
        }
        Ok(a)
    }

    /// A `uint8` (or `bool`, `char`).
    pub fn u8(&mut self, field: &str) -> Result<u8, WireError> {
        Ok(self.take(1, field)?[0])
    }

    /// A `uint32`.
    pub fn u32(&mut self, field: &str) -> Result<u32, WireError> {
        Ok(u32::from_le_bytes(self.fixed(field)?))
    }

    /// An `int32`.
    pub fn i32(&mut self, field: &str) -> Result<i32, WireError> {
        Ok(i32::from_le_bytes(self.fixed(field)?))
    }

    /// A `float64`.
    pub fn f64(&mut self, field: &str) -> Result<f64, WireError> {
        Ok(f64::from_le_bytes(self.fixed(field)?))
    }

    /// A `float64[N]` (fixed array: no count).
    pub fn f64_array<const N: usize>(&mut self, field: &str) -> Result<[f64; N], WireError> {
        let mut out = [0.0; N];
        for v in &mut out {
            *v = self.f64(field)?;
        }
        Ok(out)
    }

    /// A sequence's count, checked against the bytes left (each element at least
    /// `min_element` bytes), so a hostile count never allocates.
    pub fn count(&mut self, field: &str, min_element: usize) -> Result<usize, WireError> {
        let n = self.u32(field)? as usize;
        let left = self.data.len().saturating_sub(self.pos);
        if n.saturating_mul(min_element) > left {
            return Err(self.error(
                field,
                format!(
                    "count {n} needs at least {} byte(s), the message has {left} left; allowed: a whole message",
                    n.saturating_mul(min_element)
                ),
            ));
        }
        Ok(n)
    }

    /// A `float64[]`.
    pub fn f64_seq(&mut self, field: &str) -> Result<Vec<f64>, WireError> {
        let n = self.count(field, 8)?;
        (0..n).map(|_| self.f64(field)).collect()
    }

    /// A `uint8[]`, borrowed.
    pub fn bytes(&mut self, field: &str) -> Result<&'a [u8], WireError> {
        let n = self.count(field, 1)?;
        self.take(n, field)
    }

    /// A `string` (UTF-8; CDR's terminating NUL dropped).
    pub fn string(&mut self, field: &str) -> Result<String, WireError> {
        let n = self.count(field, 1)?;
        let mut bytes = self.take(n, field)?;
        if self.aligned {
            match bytes.split_last() {
                Some((0, rest)) => bytes = rest,
                // Some writers put a length of 0 for the empty string.
                None => {}
                Some(_) => {
                    return Err(self.error(
                        field,
                        "string without its terminating NUL; allowed: CDR strings (length counts the NUL)",
                    ));
                }
            }
        }
        String::from_utf8(bytes.to_vec())
            .map_err(|_| self.error(field, "not UTF-8; allowed: UTF-8 text"))
    }

    /// A time (`builtin_interfaces/Time` or ROS 1 `time`): nanoseconds since the epoch.
    pub fn time_ns(&mut self, field: &str) -> Result<i64, WireError> {
        let sec = if self.aligned {
            i64::from(self.i32(field)?)
        } else {
            i64::from(self.u32(field)?)
        };
        let nsec = self.u32(field)?;
        if nsec >= 1_000_000_000 {
            return Err(self.error(
                field,
                format!("nanoseconds {nsec}; allowed: 0 to 999999999"),
            ));
        }
        Ok(sec * 1_000_000_000 + i64::from(nsec))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cdr_aligns_from_the_end_of_the_header() {
        // header, u8 1, pad 3, u32 7, pad 0 (offset 8 relative), f64 2.5
        let mut data = vec![0, 1, 0, 0, 1, 0, 0, 0, 7, 0, 0, 0];
        data.extend_from_slice(&2.5f64.to_le_bytes());
        let mut r = Reader::new(Wire::Cdr, &data, "t").unwrap();
        assert_eq!(r.u8("a").unwrap(), 1);
        assert_eq!(r.u32("b").unwrap(), 7);
        assert_eq!(r.f64("c").unwrap(), 2.5);
    }

    #[test]
    fn big_endian_cdr_and_hostile_counts() {
        let data = [0, 0, 0, 0, 0, 0, 0, 9, 0xFF, 0xFF, 0xFF, 0xFF];
        let mut r = Reader::new(Wire::Cdr, &data, "m").unwrap();
        assert_eq!(r.u32("a").unwrap(), 9);
        let e = r.bytes("data").unwrap_err();
        assert_eq!(
            e.to_string(),
            "m.data: count 4294967295 needs at least 4294967295 byte(s), the message has 0 left; allowed: a whole message"
        );
        let e = Reader::new(Wire::Cdr, &[0, 2, 0, 0], "m").err().unwrap();
        assert!(e.to_string().contains("allowed: 00 00"), "{e}");
    }
}
