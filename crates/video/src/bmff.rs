//! ISO base media file format (MP4/MOV) boxes: a bounds-checked big-endian reader, iteration
//! over the child boxes of a buffer, and a scan of a file's top-level boxes that only reads
//! their headers (`mdat` is skipped with a seek, so the sample data is never loaded).
//!
//! Every read is checked: damaged input gives `Err(String)` with what was wrong, never a panic.

use std::io::{Read, Seek, SeekFrom};

/// A four-character box or codec code.
pub(crate) type FourCc = [u8; 4];

/// Shows a four-character code, escaping bytes that are not printable ASCII.
pub(crate) fn fourcc_str(code: FourCc) -> String {
    code.iter()
        .map(|&b| {
            if b.is_ascii_graphic() || b == b' ' {
                (b as char).to_string()
            } else {
                format!("\\x{b:02x}")
            }
        })
        .collect()
}

/// Reads big-endian integers from a byte slice, failing instead of running past its end.
#[derive(Debug, Clone)]
pub(crate) struct Reader<'a> {
    data: &'a [u8],
    pos: usize,
    /// Names the structure being read, for error messages.
    what: &'static str,
}

impl<'a> Reader<'a> {
    pub(crate) fn new(data: &'a [u8], what: &'static str) -> Self {
        Reader { data, pos: 0, what }
    }

    pub(crate) fn remaining(&self) -> usize {
        self.data.len() - self.pos
    }

    pub(crate) fn bytes(&mut self, n: usize) -> Result<&'a [u8], String> {
        if n > self.remaining() {
            return Err(format!(
                "{} box ends early: needs {n} more bytes at offset {}, has {}",
                self.what,
                self.pos,
                self.remaining()
            ));
        }
        let out = &self.data[self.pos..self.pos + n];
        self.pos += n;
        Ok(out)
    }

    pub(crate) fn skip(&mut self, n: usize) -> Result<(), String> {
        self.bytes(n).map(|_| ())
    }

    pub(crate) fn u8(&mut self) -> Result<u8, String> {
        Ok(self.bytes(1)?[0])
    }

    pub(crate) fn u16(&mut self) -> Result<u16, String> {
        let b = self.bytes(2)?;
        Ok(u16::from_be_bytes([b[0], b[1]]))
    }

    pub(crate) fn u32(&mut self) -> Result<u32, String> {
        let b = self.bytes(4)?;
        Ok(u32::from_be_bytes([b[0], b[1], b[2], b[3]]))
    }

    pub(crate) fn i32(&mut self) -> Result<i32, String> {
        Ok(self.u32()? as i32)
    }

    pub(crate) fn u64(&mut self) -> Result<u64, String> {
        let hi = self.u32()? as u64;
        let lo = self.u32()? as u64;
        Ok(hi << 32 | lo)
    }

    pub(crate) fn i64(&mut self) -> Result<i64, String> {
        Ok(self.u64()? as i64)
    }

    pub(crate) fn fourcc(&mut self) -> Result<FourCc, String> {
        let b = self.bytes(4)?;
        Ok([b[0], b[1], b[2], b[3]])
    }

    /// The version byte and 24 flag bits of a "full box".
    pub(crate) fn version_flags(&mut self) -> Result<(u8, u32), String> {
        let v = self.u32()?;
        Ok(((v >> 24) as u8, v & 0x00ff_ffff))
    }

    /// An entry count that must fit in the bytes left, `entry_size` bytes each. Checking this
    /// first keeps a damaged count from allocating gigabytes.
    pub(crate) fn count(&mut self, entry_size: usize) -> Result<usize, String> {
        let n = self.u32()? as usize;
        if n.checked_mul(entry_size)
            .is_none_or(|b| b > self.remaining())
        {
            return Err(format!(
                "{} box claims {n} entries of {entry_size} bytes but has {} bytes left",
                self.what,
                self.remaining()
            ));
        }
        Ok(n)
    }
}

/// One box inside a buffer: its type and its payload (the bytes after the header).
#[derive(Debug, Clone, Copy)]
pub(crate) struct BoxRef<'a> {
    pub(crate) kind: FourCc,
    pub(crate) payload: &'a [u8],
}

/// Splits a buffer into consecutive boxes. A size running past the buffer is an error; a size
/// of 0 means "to the end of the buffer", as the standard allows.
pub(crate) fn children(data: &[u8]) -> Result<Vec<BoxRef<'_>>, String> {
    let mut out = Vec::new();
    let mut rest = data;
    // Some QuickTime writers end a box list with a 32-bit zero terminator.
    while rest.len() >= 8 {
        let size32 = u32::from_be_bytes([rest[0], rest[1], rest[2], rest[3]]) as u64;
        let kind = [rest[4], rest[5], rest[6], rest[7]];
        let (header, size) = match size32 {
            0 => (8, rest.len() as u64),
            1 => {
                if rest.len() < 16 {
                    return Err(format!("'{}' box header is cut off", fourcc_str(kind)));
                }
                let mut b = [0u8; 8];
                b.copy_from_slice(&rest[8..16]);
                (16, u64::from_be_bytes(b))
            }
            n => (8, n),
        };
        if size < header as u64 || size > rest.len() as u64 {
            return Err(format!(
                "'{}' box declares {size} bytes but only {} are left in its parent",
                fourcc_str(kind),
                rest.len()
            ));
        }
        let size = size as usize;
        out.push(BoxRef {
            kind,
            payload: &rest[header..size],
        });
        rest = &rest[size..];
    }
    Ok(out)
}

/// The first child box of a given type, if any.
pub(crate) fn find<'a>(boxes: &[BoxRef<'a>], kind: &FourCc) -> Option<BoxRef<'a>> {
    boxes.iter().copied().find(|b| &b.kind == kind)
}

/// A top-level box seen while scanning a file.
#[derive(Debug, Clone, Copy)]
pub(crate) struct TopBox {
    pub(crate) kind: FourCc,
    /// Offset of the box header in the file.
    pub(crate) offset: u64,
    /// Header length (8 or 16).
    pub(crate) header: u64,
    /// Declared total size (for size 0, up to the end of the file).
    pub(crate) size: u64,
}

/// Top-level box types that real MP4/MOV files start with or contain; a first box of any other
/// type means the file is not ISO-BMFF at all.
const KNOWN_TOP: [&FourCc; 14] = [
    b"ftyp", b"moov", b"mdat", b"free", b"skip", b"wide", b"pnot", b"uuid", b"moof", b"styp",
    b"sidx", b"meta", b"junk", b"mfra",
];

/// Lists the top-level boxes of a file of length `file_len`, reading only their headers.
/// A box that runs past the end of the file is listed with its declared size and ends the scan
/// (the caller decides whether that is fatal: a cut `mdat` is, a cut `moov` is).
pub(crate) fn scan_top_level<R: Read + Seek>(
    file: &mut R,
    file_len: u64,
) -> Result<Vec<TopBox>, ScanError> {
    let mut boxes = Vec::new();
    let mut offset = 0u64;
    while file_len.saturating_sub(offset) >= 8 {
        file.seek(SeekFrom::Start(offset)).map_err(ScanError::Io)?;
        let mut head = [0u8; 16];
        let want = if file_len - offset >= 16 { 16 } else { 8 };
        file.read_exact(&mut head[..want]).map_err(ScanError::Io)?;
        let size32 = u32::from_be_bytes([head[0], head[1], head[2], head[3]]) as u64;
        let kind = [head[4], head[5], head[6], head[7]];
        if boxes.is_empty() && !KNOWN_TOP.contains(&&kind) {
            return Err(ScanError::NotBmff(format!(
                "the first 8 bytes are not an MP4 box header (type '{}')",
                fourcc_str(kind)
            )));
        }
        let (header, size) = match size32 {
            0 => (8, file_len - offset),
            1 if want == 16 => {
                let mut b = [0u8; 8];
                b.copy_from_slice(&head[8..16]);
                (16, u64::from_be_bytes(b))
            }
            1 => {
                return Err(ScanError::Damaged(format!(
                    "box header at byte {offset} is cut off"
                )));
            }
            n => (8, n),
        };
        if size < header {
            return Err(ScanError::Damaged(format!(
                "'{}' box at byte {offset} declares an impossible size {size}",
                fourcc_str(kind)
            )));
        }
        boxes.push(TopBox {
            kind,
            offset,
            header,
            size,
        });
        match offset.checked_add(size) {
            Some(end) if end <= file_len => offset = end,
            _ => break,
        }
    }
    if boxes.is_empty() {
        return Err(ScanError::NotBmff(format!(
            "the file is only {file_len} bytes long"
        )));
    }
    Ok(boxes)
}

/// Why a top-level scan failed.
#[derive(Debug)]
pub(crate) enum ScanError {
    Io(std::io::Error),
    NotBmff(String),
    Damaged(String),
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reader_never_runs_past_the_end() {
        let mut r = Reader::new(&[0, 0, 0, 5, 1], "test");
        assert_eq!(r.u32(), Ok(5));
        assert!(r.u32().is_err());
        assert_eq!(r.u8(), Ok(1));
        let mut r = Reader::new(&[0xff, 0xff, 0xff, 0xff, 0], "test");
        assert!(
            r.count(4).is_err(),
            "a huge count is rejected before allocating"
        );
    }

    #[test]
    fn children_reject_oversized_boxes() {
        let mut data = vec![0, 0, 0, 12];
        data.extend_from_slice(b"free");
        data.extend_from_slice(&[1, 2, 3, 4]);
        let kids = children(&data).unwrap();
        assert_eq!(kids.len(), 1);
        assert_eq!(kids[0].payload, &[1, 2, 3, 4]);
        data[3] = 40;
        assert!(children(&data).is_err());
    }
}
