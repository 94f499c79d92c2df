//! A small, robust reader of NumPy `.npy` files (format versions 1–3; little/big-endian
//! f8, f4, i8, i4; C or Fortran order), for the dataset's ground-truth control points.
//! No equation of the paper: input plumbing for the evaluation (docs/perception.md, Evaluation).

use std::path::{Path, PathBuf};

/// Errors reading a `.npy` file.
#[derive(Debug, thiserror::Error)]
pub enum NpyError {
    #[error("cannot read `{path}`: {source}")]
    Io { path: PathBuf, #[source] source: std::io::Error },
    #[error("`{path}` is not a valid .npy file: {reason}")]
    Format { path: PathBuf, reason: String },
}

/// An n-dimensional array of f64, row-major (C order) after reading.
#[derive(Debug, Clone, PartialEq)]
pub struct NpyArray {
    pub shape: Vec<usize>,
    pub data: Vec<f64>,
}

impl NpyArray {
    /// Rows of a 2-D array with `cols` columns.
    pub fn rows(&self, cols: usize) -> Option<Vec<Vec<f64>>> {
        if self.shape.len() != 2 || self.shape[1] != cols {
            return None;
        }
        Some(self.data.chunks(cols).map(|c| c.to_vec()).collect())
    }
}

fn header_value<'a>(header: &'a str, key: &str) -> Option<&'a str> {
    let k1 = format!("'{key}'");
    let k2 = format!("\"{key}\"");
    let at = header.find(&k1).map(|i| i + k1.len()).or_else(|| header.find(&k2).map(|i| i + k2.len()))?;
    let rest = header[at..].trim_start().strip_prefix(':')?.trim_start();
    Some(rest)
}

/// Parse `.npy` bytes (`path` is only for messages).
pub fn parse_npy(bytes: &[u8], path: &Path) -> Result<NpyArray, NpyError> {
    let fmt = |reason: &str| NpyError::Format { path: path.to_path_buf(), reason: reason.to_string() };
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(fmt("missing the \\x93NUMPY magic"));
    }
    let major = bytes[6];
    let (hlen, hstart) = match major {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10usize),
        2 | 3 => {
            if bytes.len() < 12 {
                return Err(fmt("truncated header"));
            }
            (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12)
        }
        v => return Err(fmt(&format!("unsupported format version {v}"))),
    };
    let hend = hstart.checked_add(hlen).filter(|&e| e <= bytes.len()).ok_or_else(|| fmt("truncated header"))?;
    let header = std::str::from_utf8(&bytes[hstart..hend]).map_err(|_| fmt("header is not text"))?;
    let descr = header_value(header, "descr").ok_or_else(|| fmt("no 'descr'"))?;
    let descr = descr.trim_start_matches(['\'', '"']);
    let descr: String = descr.chars().take_while(|c| *c != '\'' && *c != '"').collect();
    let fortran = header_value(header, "fortran_order").ok_or_else(|| fmt("no 'fortran_order'"))?.starts_with("True");
    let shape_s = header_value(header, "shape").ok_or_else(|| fmt("no 'shape'"))?;
    let shape_s = shape_s.strip_prefix('(').ok_or_else(|| fmt("bad 'shape'"))?;
    let shape_s = &shape_s[..shape_s.find(')').ok_or_else(|| fmt("bad 'shape'"))?];
    let shape: Vec<usize> = shape_s
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| fmt("bad 'shape'")))
        .collect::<Result<_, _>>()?;
    let count: usize = shape.iter().try_fold(1usize, |a, &b| a.checked_mul(b)).ok_or_else(|| fmt("shape overflows"))?;
    let (little, kind, size) = {
        let mut c = descr.chars();
        let order = c.next().ok_or_else(|| fmt("empty 'descr'"))?;
        let kind = c.next().ok_or_else(|| fmt("bad 'descr'"))?;
        let size: usize = c.as_str().parse().map_err(|_| fmt("bad 'descr'"))?;
        let little = match order {
            '<' | '=' | '|' => true,
            '>' => false,
            _ => return Err(fmt("bad byte order in 'descr'")),
        };
        (little, kind, size)
    };
    if !matches!((kind, size), ('f', 8 | 4) | ('i', 8 | 4)) {
        return Err(fmt(&format!("unsupported dtype `{descr}`")));
    }
    let body = &bytes[hend..];
    let need = count.checked_mul(size).ok_or_else(|| fmt("size overflows"))?;
    if body.len() < need {
        return Err(fmt(&format!("data is {} bytes, shape needs {need}", body.len())));
    }
    let mut data = Vec::with_capacity(count);
    for ch in body[..need].chunks_exact(size) {
        let v = match (kind, size) {
            ('f', 8) => {
                let a: [u8; 8] = ch.try_into().map_err(|_| fmt("bad element"))?;
                if little { f64::from_le_bytes(a) } else { f64::from_be_bytes(a) }
            }
            ('f', 4) => {
                let a: [u8; 4] = ch.try_into().map_err(|_| fmt("bad element"))?;
                (if little { f32::from_le_bytes(a) } else { f32::from_be_bytes(a) }) as f64
            }
            ('i', 8) => {
                let a: [u8; 8] = ch.try_into().map_err(|_| fmt("bad element"))?;
                (if little { i64::from_le_bytes(a) } else { i64::from_be_bytes(a) }) as f64
            }
            ('i', 4) => {
                let a: [u8; 4] = ch.try_into().map_err(|_| fmt("bad element"))?;
                (if little { i32::from_le_bytes(a) } else { i32::from_be_bytes(a) }) as f64
            }
            _ => return Err(fmt(&format!("unsupported dtype `{descr}`"))),
        };
        data.push(v);
    }
    if fortran && shape.len() > 1 {
        // column-major → row-major
        let mut out = vec![0.0; count];
        let nd = shape.len();
        let mut idx = vec![0usize; nd];
        for (k, v) in data.iter().enumerate() {
            // k is the Fortran linear index of idx
            let mut rem = k;
            for d in 0..nd {
                idx[d] = rem % shape[d];
                rem /= shape[d];
            }
            let mut c = 0;
            for d in 0..nd {
                c = c * shape[d] + idx[d];
            }
            out[c] = *v;
        }
        data = out;
    }
    Ok(NpyArray { shape, data })
}

/// Read a `.npy` file.
pub fn read_npy(path: impl AsRef<Path>) -> Result<NpyArray, NpyError> {
    let p = path.as_ref();
    // A ground-truth array is small: a regular file within the input limit (docs/limits.md).
    let bytes = reel_engine::read::read_bytes_limited(p, reel_engine::limits::MAX_FILE_BYTES)
        .map_err(|e| NpyError::Io { path: p.to_path_buf(), source: e.into_io() })?;
    parse_npy(&bytes, p)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn npy(header: &str, body: &[u8]) -> Vec<u8> {
        let mut h = header.to_string();
        while !(10 + h.len() + 1).is_multiple_of(16) {
            h.push(' ');
        }
        h.push('\n');
        let mut v = b"\x93NUMPY\x01\x00".to_vec();
        v.extend_from_slice(&(h.len() as u16).to_le_bytes());
        v.extend_from_slice(h.as_bytes());
        v.extend_from_slice(body);
        v
    }

    #[test]
    fn reads_c_and_fortran_order() {
        let vals = [1.0f64, 2.0, 3.0, 4.0, 5.0, 6.0];
        let body: Vec<u8> = vals.iter().flat_map(|v| v.to_le_bytes()).collect();
        let c = parse_npy(&npy("{'descr': '<f8', 'fortran_order': False, 'shape': (2, 3), }", &body), Path::new("c.npy")).unwrap();
        assert_eq!(c.rows(3).unwrap(), vec![vec![1.0, 2.0, 3.0], vec![4.0, 5.0, 6.0]]);
        // the same bytes in Fortran order are the columns
        let f = parse_npy(&npy("{'descr': '<f8', 'fortran_order': True, 'shape': (2, 3), }", &body), Path::new("f.npy")).unwrap();
        assert_eq!(f.rows(3).unwrap(), vec![vec![1.0, 3.0, 5.0], vec![2.0, 4.0, 6.0]]);
        let i4: Vec<u8> = [7i32, -1].iter().flat_map(|v| v.to_be_bytes()).collect();
        let a = parse_npy(&npy("{'descr': '>i4', 'fortran_order': False, 'shape': (2,), }", &i4), Path::new("i.npy")).unwrap();
        assert_eq!(a.data, vec![7.0, -1.0]);
    }

    proptest::proptest! {
        /// Arbitrary bytes, and headers with arbitrary dtype and shape, are an error or an
        /// array, never a panic (a zero-size dtype once divided the data by zero).
        #[test]
        fn arbitrary_files_never_panic(bytes in proptest::collection::vec(proptest::num::u8::ANY, 0..256),
                                       descr in "[<>=|]?[a-z]?[0-9]{0,3}", shape in "[0-9, ]{0,12}", fortran in proptest::bool::ANY) {
            let _ = parse_npy(&bytes, Path::new("x.npy"));
            let header = format!("{{'descr': '{descr}', 'fortran_order': {}, 'shape': ({shape}), }}", if fortran { "True" } else { "False" });
            let _ = parse_npy(&npy(&header, &bytes), Path::new("x.npy"));
        }
    }

    #[test]
    fn a_device_is_refused_before_it_is_read() {
        let e = read_npy("/dev/zero").unwrap_err().to_string();
        assert!(e.contains("/dev/zero") && e.contains("it is a device, not a regular file"), "{e}");
    }

    #[test]
    fn rejects_malformed_files() {
        let table: [(&str, Vec<u8>); 5] = [
            ("no magic", b"hello world, not numpy".to_vec()),
            ("truncated data", npy("{'descr': '<f8', 'fortran_order': False, 'shape': (3, 3), }", &[0u8; 16])),
            ("bad dtype", npy("{'descr': '<c16', 'fortran_order': False, 'shape': (1,), }", &[0u8; 16])),
            ("no shape", npy("{'descr': '<f8', 'fortran_order': False, }", &[0u8; 8])),
            ("zero-size dtype", npy("{'descr': '<f0', 'fortran_order': False, 'shape': (2,), }", &[0u8; 8])),
        ];
        for (what, bytes) in table {
            let e = parse_npy(&bytes, Path::new("x.npy")).unwrap_err();
            assert!(matches!(e, NpyError::Format { .. }), "{what}: {e}");
            assert!(e.to_string().contains("x.npy"));
        }
    }
}
