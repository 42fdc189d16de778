//! Reading and writing grids as `.npy` (NumPy's array format, versions
//! 1.0–3.0), strictly.
//!
//! The header is a short Python dict literal, parsed here by hand so that
//! every way a file can be wrong gets its own error and no size from the
//! file is trusted before it has been checked against the file's length
//! and the configured maximum: a hostile or broken header can never cause
//! a panic or a huge allocation.
//!
//! Accepted: dtype `'<f4'` (and `'<f8'`, converted to f32), C order,
//! rank 3, shape `(nz, ny, nx)` for grids ([`read_npy`]; any rank with
//! [`read_npy_any`]); the data must be exactly
//! `nz·ny·nx·itemsize` bytes.

use std::io::{BufReader, Read, Write};
use std::path::Path;

use crate::error::{io, FieldError, Result};

/// The default largest grid, in samples: `2·512³` (1 GiB of float32), twice
/// the 512³ grid that must work on a 24 GiB machine.
pub const DEFAULT_MAX_SAMPLES: usize = 2 * 512 * 512 * 512;

/// Longest header read (NumPy itself refuses headers past 10 000 bytes
/// unless told otherwise).
const MAX_HEADER: usize = 1 << 20;

/// Size limits for reading and baking grids.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Limits {
    /// The most samples a grid may have.
    pub max_samples: usize,
}

impl Default for Limits {
    fn default() -> Limits {
        Limits { max_samples: DEFAULT_MAX_SAMPLES }
    }
}

/// The element type of an accepted file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Dtype {
    F4,
    F8,
}

impl Dtype {
    fn size(self) -> u64 {
        match self {
            Dtype::F4 => 4,
            Dtype::F8 => 8,
        }
    }
}

/// The parsed and validated header (the reader is left at the data).
#[derive(Debug)]
struct Header {
    dtype: Dtype,
    /// As in the file (`(nz, ny, nx)` for a grid).
    shape: Vec<usize>,
}

/// Reads a rank-3 float `.npy` file: returns `[nx, ny, nz]` and the
/// samples in `[z][y][x]` order (x fastest).
pub fn read_npy(path: &Path, limits: &Limits) -> Result<([usize; 3], Vec<f32>)> {
    let (shape, data) = read(path, limits, Some(3))?;
    Ok(([shape[2], shape[1], shape[0]], data))
}

/// Reads a float `.npy` file of any rank, as strictly as [`read_npy`]:
/// returns the shape as in the file and the values in C order.
pub fn read_npy_any(path: &Path, limits: &Limits) -> Result<(Vec<usize>, Vec<f32>)> {
    read(path, limits, None)
}

fn read(path: &Path, limits: &Limits, rank: Option<usize>) -> Result<(Vec<usize>, Vec<f32>)> {
    // A regular file only: its length is then what reading it yields, and
    // every size below is checked against that length.
    let file = spheretrace_files::input::open(path).map_err(io(path))?;
    let file_len = file.metadata().map_err(io(path))?.len();
    let mut reader = BufReader::with_capacity(1 << 20, file);
    let header = read_header(path, &mut reader, file_len, limits, rank)?;
    let count: usize = header.shape.iter().product();
    // Every size is checked: count <= max_samples and the file holds
    // exactly the data, so this allocation is what the file contains.
    let mut data =
        crate::error::alloc_samples(count, || format!("the {:?} array of {}", header.shape, path.display()))?;
    let item = header.dtype.size() as usize;
    let mut buf = vec![0u8; (1 << 20) / item * item];
    let mut left = count * item;
    while left > 0 {
        let n = left.min(buf.len());
        reader.read_exact(&mut buf[..n]).map_err(|e| match e.kind() {
            std::io::ErrorKind::UnexpectedEof => {
                FieldError::Truncated { path: path.to_path_buf(), what: "the file shrank while being read".into() }
            }
            _ => FieldError::Io { path: path.to_path_buf(), source: e },
        })?;
        match header.dtype {
            Dtype::F4 => data.extend(buf[..n].chunks_exact(4).map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))),
            Dtype::F8 => data.extend(
                buf[..n]
                    .chunks_exact(8)
                    .map(|b| f64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], b[6], b[7]]) as f32),
            ),
        }
        left -= n;
    }
    Ok((header.shape, data))
}

fn read_header(path: &Path, r: &mut impl Read, file_len: u64, limits: &Limits, rank: Option<usize>) -> Result<Header> {
    let truncated = |what: &str| FieldError::Truncated { path: path.to_path_buf(), what: what.to_string() };
    let bad = |reason: String| FieldError::BadHeader { path: path.to_path_buf(), reason };
    let mut pre = [0u8; 8];
    if file_len < 8 {
        // Tell a short file of the right kind from another file.
        let mut head = vec![0u8; file_len as usize];
        r.read_exact(&mut head).map_err(io(path))?;
        return Err(if b"\x93NUMPY".starts_with(&head[..head.len().min(6)]) && !head.is_empty() {
            truncated("the file ends inside the .npy preamble")
        } else {
            FieldError::NotNpy { path: path.to_path_buf() }
        });
    }
    r.read_exact(&mut pre).map_err(io(path))?;
    if &pre[..6] != b"\x93NUMPY" {
        return Err(FieldError::NotNpy { path: path.to_path_buf() });
    }
    let (major, minor) = (pre[6], pre[7]);
    let len_bytes = match (major, minor) {
        (1, 0) => 2,
        (2, 0) | (3, 0) => 4,
        _ => return Err(FieldError::NpyVersion { path: path.to_path_buf(), major, minor }),
    };
    if file_len < 8 + len_bytes {
        return Err(truncated("the file ends inside the .npy preamble"));
    }
    let mut lb = [0u8; 4];
    r.read_exact(&mut lb[..len_bytes as usize]).map_err(io(path))?;
    let header_len = u32::from_le_bytes(lb) as usize;
    if header_len > MAX_HEADER {
        return Err(bad(format!("header length {header_len} bytes is implausible (at most {MAX_HEADER})")));
    }
    let data_offset = 8 + len_bytes + header_len as u64;
    if file_len < data_offset {
        return Err(truncated(&format!("the header claims {header_len} bytes but the file ends before them")));
    }
    let mut text = vec![0u8; header_len];
    r.read_exact(&mut text).map_err(io(path))?;
    let text = std::str::from_utf8(&text).map_err(|_| bad("header is not text".into()))?;
    let dict = parse_dict(text).map_err(bad)?;

    let descr = dict.descr.ok_or_else(|| bad("no 'descr' key".into()))?;
    let fortran = dict.fortran_order.ok_or_else(|| bad("no 'fortran_order' key".into()))?;
    let shape = dict.shape.ok_or_else(|| bad("no 'shape' key".into()))?;
    let dtype = match descr.as_str() {
        "<f4" => Dtype::F4,
        "<f8" => Dtype::F8,
        ">f4" | ">f8" => return Err(FieldError::BigEndian { path: path.to_path_buf(), descr }),
        _ => return Err(FieldError::WrongDtype { path: path.to_path_buf(), descr }),
    };
    if fortran {
        return Err(FieldError::FortranOrder { path: path.to_path_buf() });
    }
    if rank.is_some_and(|r| r != shape.len()) {
        return Err(FieldError::WrongRank { path: path.to_path_buf(), rank: shape.len(), shape });
    }
    let samples: u128 = shape.iter().map(|&n| n as u128).product();
    if samples > limits.max_samples as u128 {
        return Err(FieldError::TooLarge { path: path.to_path_buf(), shape, samples, max: limits.max_samples });
    }
    let expected = samples as u64 * dtype.size();
    let actual = file_len - data_offset;
    if actual < expected {
        return Err(truncated(&format!(
            "header shape {shape:?} needs {expected} bytes of data but the file holds {actual}"
        )));
    }
    if actual > expected {
        return Err(FieldError::ShapeMismatch { path: path.to_path_buf(), shape, expected, actual });
    }
    Ok(Header { dtype, shape })
}

#[derive(Default, Debug)]
struct Dict {
    descr: Option<String>,
    fortran_order: Option<bool>,
    shape: Option<Vec<usize>>,
}

/// Parses the header dict `{'descr': '<f4', 'fortran_order': False,
/// 'shape': (2, 3, 4), }` followed by padding. Strict: unknown or repeated
/// keys and values of the wrong kind are errors.
fn parse_dict(text: &str) -> std::result::Result<Dict, String> {
    let mut p = Parser { s: text.as_bytes(), i: 0 };
    let mut d = Dict::default();
    p.ws();
    p.expect(b'{')?;
    loop {
        p.ws();
        if p.eat(b'}') {
            break;
        }
        let key = p.string()?;
        p.ws();
        p.expect(b':')?;
        p.ws();
        let dup = || format!("key '{key}' given twice");
        match key.as_str() {
            "descr" => {
                if d.descr.replace(p.string()?).is_some() {
                    return Err(dup());
                }
            }
            "fortran_order" => {
                if d.fortran_order.replace(p.boolean()?).is_some() {
                    return Err(dup());
                }
            }
            "shape" => {
                if d.shape.replace(p.tuple()?).is_some() {
                    return Err(dup());
                }
            }
            _ => return Err(format!("unknown key '{key}' (a structured or object array?)")),
        }
        p.ws();
        if p.eat(b',') {
            continue;
        }
        p.ws();
        p.expect(b'}')?;
        break;
    }
    p.ws();
    if p.i != p.s.len() {
        return Err("text after the header dict".into());
    }
    Ok(d)
}

struct Parser<'a> {
    s: &'a [u8],
    i: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Option<u8> {
        self.s.get(self.i).copied()
    }

    fn ws(&mut self) {
        while matches!(self.peek(), Some(b' ' | b'\t' | b'\n' | b'\r')) {
            self.i += 1;
        }
    }

    fn eat(&mut self, c: u8) -> bool {
        if self.peek() == Some(c) {
            self.i += 1;
            true
        } else {
            false
        }
    }

    fn expect(&mut self, c: u8) -> std::result::Result<(), String> {
        if self.eat(c) {
            Ok(())
        } else {
            Err(format!("expected '{}' at byte {}", c as char, self.i))
        }
    }

    fn string(&mut self) -> std::result::Result<String, String> {
        let q = match self.peek() {
            Some(q @ (b'\'' | b'"')) => q,
            _ => return Err(format!("expected a quoted string at byte {}", self.i)),
        };
        self.i += 1;
        let start = self.i;
        while let Some(c) = self.peek() {
            if c == q {
                let s = String::from_utf8_lossy(&self.s[start..self.i]).into_owned();
                self.i += 1;
                return Ok(s);
            }
            if c == b'\\' {
                return Err("escapes in header strings are not supported".into());
            }
            self.i += 1;
        }
        Err("unterminated string".into())
    }

    fn boolean(&mut self) -> std::result::Result<bool, String> {
        for (word, v) in [("True", true), ("False", false)] {
            if self.s[self.i..].starts_with(word.as_bytes()) {
                self.i += word.len();
                return Ok(v);
            }
        }
        Err(format!("expected True or False at byte {}", self.i))
    }

    fn tuple(&mut self) -> std::result::Result<Vec<usize>, String> {
        self.expect(b'(')?;
        let mut v = Vec::new();
        loop {
            self.ws();
            if self.eat(b')') {
                return Ok(v);
            }
            let start = self.i;
            while matches!(self.peek(), Some(b'0'..=b'9')) {
                self.i += 1;
            }
            if start == self.i {
                return Err(format!("expected a non-negative integer in 'shape' at byte {}", self.i));
            }
            let digits = std::str::from_utf8(&self.s[start..self.i]).unwrap_or("");
            let n: usize = digits.parse().map_err(|_| format!("shape entry {digits} is too large"))?;
            // Python 2 wrote longs as `3L`.
            self.eat(b'L');
            v.push(n);
            if v.len() > 32 {
                return Err("shape has more than 32 entries".into());
            }
            self.ws();
            if !self.eat(b',') {
                self.ws();
                self.expect(b')')?;
                return Ok(v);
            }
        }
    }
}

/// The `.npy` header for a float32 C-order array of `shape`, padded so the
/// data starts at a multiple of 64 bytes (version 1.0).
fn header_bytes(shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|n| n.to_string()).collect();
    let tuple = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut dict = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {tuple}, }}");
    let total = 10 + dict.len() + 1;
    dict.push_str(&" ".repeat((64 - total % 64) % 64));
    dict.push('\n');
    let mut out = Vec::with_capacity(10 + dict.len());
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(dict.len() as u16).to_le_bytes());
    out.extend_from_slice(dict.as_bytes());
    out
}

/// Writes `data` as a little-endian float32 C-order array of `shape`
/// (outermost first) to `w`.
///
/// # Panics
/// If `data.len()` is not the product of `shape`.
pub fn write_npy_to(w: &mut impl Write, shape: &[usize], data: &[f32]) -> std::io::Result<()> {
    assert_eq!(shape.iter().product::<usize>(), data.len(), "write_npy: shape and data disagree");
    w.write_all(&header_bytes(shape))?;
    let mut buf = Vec::with_capacity(1 << 20);
    for chunk in data.chunks(1 << 18) {
        buf.clear();
        for v in chunk {
            buf.extend_from_slice(&v.to_le_bytes());
        }
        w.write_all(&buf)?;
    }
    Ok(())
}

/// Writes a grid's samples (`dims = [nx, ny, nz]`, `[z][y][x]` order) as
/// `.npy` of shape `(nz, ny, nx)`, atomically
/// ([`spheretrace_files::output::write_atomic`]).
pub fn write_npy(path: &Path, dims: [usize; 3], data: &[f32]) -> Result<()> {
    spheretrace_files::output::write_atomic(path, |w| write_npy_to(w, &grid_shape(dims), data)).map_err(io(path))
}

/// The `.npy` shape `(nz, ny, nx)` of a grid with `dims = [nx, ny, nz]`.
pub(crate) fn grid_shape(dims: [usize; 3]) -> [usize; 3] {
    [dims[2], dims[1], dims[0]]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn header_is_padded_to_64() {
        let h = header_bytes(&[3, 4, 5]);
        assert_eq!(h.len() % 64, 0);
        assert_eq!(*h.last().unwrap(), b'\n');
    }

    #[test]
    fn parses_numpy_headers() {
        let d = parse_dict("{'descr': '<f4', 'fortran_order': False, 'shape': (2, 3, 4), }    \n").unwrap();
        assert_eq!(d.descr.as_deref(), Some("<f4"));
        assert_eq!(d.fortran_order, Some(false));
        assert_eq!(d.shape, Some(vec![2, 3, 4]));
        let d = parse_dict("{\"shape\":(5,),\"descr\":\"<f8\",\"fortran_order\":True}").unwrap();
        assert_eq!(d.shape, Some(vec![5]));
        assert!(parse_dict("{'descr': '<f4', 'descr': '<f4'}").is_err());
        assert!(parse_dict("{'names': 1}").is_err());
        assert!(parse_dict("{'shape': (-1, 2)}").is_err());
        assert!(parse_dict("{'shape': (99999999999999999999999, 2)}").is_err());
    }
}
