//! A minimal reader and writer of NumPy `.npy` files: little-endian float32 (float64 is
//! read and narrowed, since some HumanML3D tools save float64), C order, format
//! versions 1–3. Enough for HumanML3D's `new_joints`, `new_joint_vecs`, `Mean.npy` and
//! `Std.npy`, and for the project's own motion files.

use std::path::Path;

use crate::error::{Error, Result};

const MAGIC: &[u8] = b"\x93NUMPY";

/// An n-dimensional float32 array in C order.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    /// Dimensions, outermost first.
    pub shape: Vec<usize>,
    /// Values in C (row-major) order; `data.len()` is the product of `shape`.
    pub data: Vec<f32>,
}

impl NpyArray {
    /// An array; fails if `data` does not fill `shape`.
    pub fn new(shape: Vec<usize>, data: Vec<f32>) -> Result<Self> {
        let n: usize = shape.iter().product();
        if n != data.len() {
            return Err(Error::InvalidMotion(format!(
                "shape {shape:?} holds {n} values, got {}",
                data.len()
            )));
        }
        Ok(Self { shape, data })
    }

    /// Reads a `.npy` file.
    pub fn read(path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
        Self::from_bytes(&bytes, path)
    }

    /// Parses `.npy` bytes; `path` only names the source in errors.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Self> {
        let (start, header_len) = header_span(bytes, path)?;
        let header = std::str::from_utf8(&bytes[start..start + header_len])
            .map_err(|_| malformed(path, "header is not text".into()))?;
        let (width, shape) = parse_header(header, path)?;
        let n: usize = shape.iter().product();
        let body = &bytes[start + header_len..];
        if body.len() < n * width {
            return Err(truncated(path, n * width, body.len()));
        }
        let data = decode_values(&body[..n * width], width);
        Ok(Self { shape, data })
    }

    /// The file's bytes (format 1.0, `<f4`, C order).
    pub fn to_bytes(&self) -> Vec<u8> {
        let dims: Vec<String> = self.shape.iter().map(|d| d.to_string()).collect();
        let shape = match dims.len() {
            1 => format!("({},)", dims[0]),
            _ => format!("({})", dims.join(", ")),
        };
        let mut header = format!("{{'descr': '<f4', 'fortran_order': False, 'shape': {shape}, }}");
        // Pad so that the data starts on a 64-byte boundary, as NumPy does.
        let total = 10 + header.len() + 1;
        header.push_str(&" ".repeat((64 - total % 64) % 64));
        header.push('\n');
        let mut out = Vec::with_capacity(10 + header.len() + 4 * self.data.len());
        out.extend_from_slice(MAGIC);
        out.extend_from_slice(&[1, 0]);
        out.extend_from_slice(&(header.len() as u16).to_le_bytes());
        out.extend_from_slice(header.as_bytes());
        for v in &self.data {
            out.extend_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Writes the file (not atomically).
    pub fn write(&self, path: &Path) -> Result<()> {
        std::fs::write(path, self.to_bytes()).map_err(|e| Error::io(path, e))
    }

    /// Writes the file atomically: a temporary file beside it, fsync, rename.
    pub fn write_atomic(&self, path: &Path) -> Result<()> {
        write_atomic(path, &self.to_bytes())
    }

    /// Checks the shape against `want` (`None` = any size), naming `expected` in the error.
    pub fn expect_shape(&self, path: &Path, want: &[Option<usize>], expected: &str) -> Result<()> {
        let ok = self.shape.len() == want.len()
            && self
                .shape
                .iter()
                .zip(want)
                .all(|(s, w)| w.is_none_or(|w| w == *s));
        if ok {
            Ok(())
        } else {
            Err(Error::Shape {
                path: path.to_path_buf(),
                expected: expected.to_string(),
                found: self.shape.clone(),
            })
        }
    }

    /// Fails on the first NaN or infinity.
    pub fn check_finite(&self, path: &Path) -> Result<()> {
        match self.data.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(index) => Err(Error::NonFinite {
                path: path.to_path_buf(),
                index,
                value: self.data[index],
            }),
        }
    }
}

/// Writes `bytes` to `path` atomically (temporary file, fsync, rename).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    atomic_file::write(path, bytes).map_err(|e| Error::io(path, e))
}

fn malformed(path: &Path, reason: String) -> Error {
    Error::Npy {
        path: path.to_path_buf(),
        reason,
    }
}

fn truncated(path: &Path, expected: usize, found: usize) -> Error {
    Error::Truncated {
        path: path.to_path_buf(),
        expected,
        found,
    }
}

/// Where the header starts and how long it is, from the magic, the format version and
/// the header length field; fails unless the whole header is present.
fn header_span(bytes: &[u8], path: &Path) -> Result<(usize, usize)> {
    if bytes.len() < 10 || &bytes[..6] != MAGIC {
        if bytes.len() < 10 && bytes.starts_with(&MAGIC[..bytes.len().min(6)]) {
            return Err(truncated(path, 10, bytes.len()));
        }
        return Err(malformed(path, "missing the \\x93NUMPY magic".into()));
    }
    let major = bytes[6];
    let (header_len, start) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(truncated(path, 12, bytes.len()));
            }
            (
                u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize,
                12,
            )
        }
        v => return Err(malformed(path, format!("unsupported format version {v}"))),
    };
    if bytes.len() < start + header_len {
        return Err(truncated(path, start + header_len, bytes.len()));
    }
    Ok((start, header_len))
}

/// The value width in bytes (4 or 8) and the shape of a header, refusing what the
/// reader does not support.
fn parse_header(header: &str, path: &Path) -> Result<(usize, Vec<usize>)> {
    let bad = |reason: String| malformed(path, reason);
    let descr = dict_value(header, "descr").ok_or_else(|| bad("header lacks 'descr'".into()))?;
    let descr = descr.trim().trim_matches(|c| c == '\'' || c == '"');
    let width = match descr {
        "<f4" => 4,
        "<f8" => 8,
        other => {
            return Err(bad(format!(
                "dtype {other} not supported (little-endian float32 '<f4' or float64 '<f8')"
            )));
        }
    };
    let fortran = dict_value(header, "fortran_order")
        .ok_or_else(|| bad("header lacks 'fortran_order'".into()))?;
    if fortran.trim().starts_with("True") {
        return Err(bad(
            "Fortran-order arrays are not supported (save in C order)".into(),
        ));
    }
    let shape_text =
        dict_value(header, "shape").ok_or_else(|| bad("header lacks 'shape'".into()))?;
    let shape =
        parse_shape(shape_text).ok_or_else(|| bad(format!("cannot parse shape {shape_text}")))?;
    Ok((width, shape))
}

/// Little-endian float32 values, or float64 values narrowed to float32.
fn decode_values(body: &[u8], width: usize) -> Vec<f32> {
    if width == 4 {
        body.chunks_exact(4)
            .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
            .collect()
    } else {
        body.chunks_exact(8)
            .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")) as f32)
            .collect()
    }
}

/// The text after `'key':` up to the next top-level comma (or closing brace).
fn dict_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let k1 = format!("'{key}'");
    let k2 = format!("\"{key}\"");
    let at = header
        .find(&k1)
        .map(|i| i + k1.len())
        .or_else(|| header.find(&k2).map(|i| i + k2.len()))?;
    let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
    let mut depth = 0;
    for (i, c) in rest.char_indices() {
        match c {
            '(' => depth += 1,
            ')' => {
                depth -= 1;
                if depth == 0 {
                    return Some(&rest[..=i]);
                }
            }
            ',' | '}' if depth == 0 => return Some(&rest[..i]),
            _ => {}
        }
    }
    None
}

fn parse_shape(text: &str) -> Option<Vec<usize>> {
    let inner = text.trim().strip_prefix('(')?.strip_suffix(')')?;
    inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.trim_end_matches('L').parse().ok())
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p() -> &'static Path {
        Path::new("test.npy")
    }

    #[test]
    fn round_trips_and_aligns_header() {
        let a = NpyArray::new(vec![2, 3], vec![1.0, -2.5, 3.0, 4.0, 5.0, f32::MAX]).unwrap();
        let bytes = a.to_bytes();
        assert_eq!((bytes.len() - 24) % 64, 0);
        assert_eq!(NpyArray::from_bytes(&bytes, p()).unwrap(), a);
        let v = NpyArray::new(vec![4], vec![0.0; 4]).unwrap();
        assert_eq!(
            NpyArray::from_bytes(&v.to_bytes(), p()).unwrap().shape,
            vec![4]
        );
    }

    #[test]
    fn reads_numpy_written_float64_header() {
        // Header exactly as NumPy writes it for np.save('x.npy', np.arange(3.0)).
        let header = "{'descr': '<f8', 'fortran_order': False, 'shape': (3,), }";
        let mut h = header.to_string();
        h.push_str(&" ".repeat(128 - 10 - header.len() - 1));
        h.push('\n');
        let mut bytes = MAGIC.to_vec();
        bytes.extend_from_slice(&[1, 0]);
        bytes.extend_from_slice(&(h.len() as u16).to_le_bytes());
        bytes.extend_from_slice(h.as_bytes());
        for v in [0.0f64, 1.0, 2.0] {
            bytes.extend_from_slice(&v.to_le_bytes());
        }
        let a = NpyArray::from_bytes(&bytes, p()).unwrap();
        assert_eq!(a.data, vec![0.0, 1.0, 2.0]);
    }

    #[test]
    fn reports_truncation_bad_dtype_and_nan() {
        let a = NpyArray::new(vec![10, 3], vec![0.5; 30]).unwrap();
        let bytes = a.to_bytes();
        match NpyArray::from_bytes(&bytes[..bytes.len() - 7], p()) {
            Err(Error::Truncated {
                expected: 120,
                found: 113,
                ..
            }) => {}
            other => panic!("{other:?}"),
        }
        let mut swapped = bytes.clone();
        let at = swapped.windows(3).position(|w| w == b"<f4").unwrap();
        swapped[at] = b'>';
        let err = NpyArray::from_bytes(&swapped, p()).unwrap_err().to_string();
        assert!(err.contains(">f4") && err.contains("test.npy"), "{err}");
        assert!(matches!(
            NpyArray::from_bytes(b"hello world", p()),
            Err(Error::Npy { .. })
        ));
        let mut b = a.clone();
        b.data[7] = f32::NAN;
        assert!(matches!(
            b.check_finite(p()),
            Err(Error::NonFinite { index: 7, .. })
        ));
        assert!(matches!(
            a.expect_shape(p(), &[None, Some(22), Some(3)], "(T, 22, 3)"),
            Err(Error::Shape { .. })
        ));
    }
}
