//! NumPy `.npy` files (format 1.0): `<f4` or `<f2` (points), `|u1` (map rasters) and `<i4` (ids). C order only. The reader checks magic, version, header fields, shape and length.

use std::io::{Read, Write};

/// Why an `.npy` could not be read.
#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum NpyError {
    /// Not an .npy file, or an unsupported version.
    #[error("not a NumPy .npy file (format 1.0/2.0): {0}")]
    Format(String),
    /// A header field is missing or has an unexpected value.
    #[error("npy header: {0}")]
    Header(String),
    /// The data is shorter or longer than the shape says.
    #[error("npy data: {0}")]
    Data(String),
}

/// Element types we read and write.
pub trait NpyElement: Copy {
    /// NumPy's `descr`.
    const DESCR: &'static str;
    /// Bytes per element.
    const SIZE: usize;
    /// Little-endian bytes.
    fn write_le(self, out: &mut Vec<u8>);
    /// From little-endian bytes (`SIZE` of them).
    fn read_le(b: &[u8]) -> Self;
}

impl NpyElement for f32 {
    const DESCR: &'static str = "<f4";
    const SIZE: usize = 4;
    fn write_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn read_le(b: &[u8]) -> Self {
        f32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl NpyElement for half::f16 {
    const DESCR: &'static str = "<f2";
    const SIZE: usize = 2;
    fn write_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn read_le(b: &[u8]) -> Self {
        half::f16::from_le_bytes([b[0], b[1]])
    }
}

impl NpyElement for i32 {
    const DESCR: &'static str = "<i4";
    const SIZE: usize = 4;
    fn write_le(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
    fn read_le(b: &[u8]) -> Self {
        i32::from_le_bytes([b[0], b[1], b[2], b[3]])
    }
}

impl NpyElement for u8 {
    const DESCR: &'static str = "|u1";
    const SIZE: usize = 1;
    fn write_le(self, out: &mut Vec<u8>) {
        out.push(self);
    }
    fn read_le(b: &[u8]) -> Self {
        b[0]
    }
}

/// Encodes `data` (C order) with `shape`.
pub fn encode<T: NpyElement>(shape: &[usize], data: &[T]) -> Result<Vec<u8>, NpyError> {
    let n: usize = shape.iter().product();
    if n != data.len() {
        return Err(NpyError::Data(format!("shape {shape:?} holds {n} elements, got {}", data.len())));
    }
    let dims = match shape {
        [d] => format!("({d},)"),
        _ => format!("({})", shape.iter().map(usize::to_string).collect::<Vec<_>>().join(", ")),
    };
    let mut header = format!("{{'descr': '{}', 'fortran_order': False, 'shape': {dims}, }}", T::DESCR);
    // magic (6) + version (2) + length (2) + header + '\n' is a multiple of 64.
    let total = 10 + header.len() + 1;
    header.push_str(&" ".repeat((64 - total % 64) % 64));
    header.push('\n');
    let mut out = Vec::with_capacity(10 + header.len() + data.len() * T::SIZE);
    out.extend_from_slice(b"\x93NUMPY\x01\x00");
    out.extend_from_slice(&(header.len() as u16).to_le_bytes());
    out.extend_from_slice(header.as_bytes());
    for &v in data {
        v.write_le(&mut out);
    }
    Ok(out)
}

/// Writes an .npy to any writer.
pub fn write<T: NpyElement>(w: &mut impl Write, shape: &[usize], data: &[T]) -> std::io::Result<()> {
    let bytes = encode(shape, data).map_err(std::io::Error::other)?;
    w.write_all(&bytes)
}

/// Decodes an .npy of element type `T`: (shape, data in C order).
pub fn decode<T: NpyElement>(bytes: &[u8]) -> Result<(Vec<usize>, Vec<T>), NpyError> {
    if bytes.len() < 10 || &bytes[..6] != b"\x93NUMPY" {
        return Err(NpyError::Format("missing the \\x93NUMPY magic".into()));
    }
    let (header_len, start) = match bytes[6] {
        1 => (usize::from(u16::from_le_bytes([bytes[8], bytes[9]])), 10usize),
        2 | 3 if bytes.len() >= 12 => (u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize, 12),
        v => return Err(NpyError::Format(format!("version {v}.{} is not supported", bytes[7]))),
    };
    let header = bytes.get(start..start.saturating_add(header_len)).ok_or_else(|| NpyError::Format("header runs past the end of the file".into()))?;
    let header = std::str::from_utf8(header).map_err(|_| NpyError::Header("not ASCII".into()))?;
    let field = |name: &str| -> Result<&str, NpyError> {
        let key = format!("'{name}':");
        let at = header.find(&key).ok_or_else(|| NpyError::Header(format!("no '{name}' field")))?;
        Ok(header[at + key.len()..].trim_start())
    };
    let descr = field("descr")?;
    if !descr.starts_with(&format!("'{}'", T::DESCR)) {
        return Err(NpyError::Header(format!("dtype {}, expected '{}'", descr.split(',').next().unwrap_or(""), T::DESCR)));
    }
    if !field("fortran_order")?.starts_with("False") {
        return Err(NpyError::Header("fortran_order must be False (C order)".into()));
    }
    let shape_text = field("shape")?;
    let close = shape_text.find(')').ok_or_else(|| NpyError::Header("shape is not a tuple".into()))?;
    let inner = shape_text.get(1..close).filter(|_| shape_text.starts_with('(')).ok_or_else(|| NpyError::Header("shape is not a tuple".into()))?;
    let shape = inner
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| NpyError::Header(format!("shape entry '{s}' is not a size"))))
        .collect::<Result<Vec<_>, _>>()?;
    let n = shape.iter().try_fold(1usize, |a, &d| a.checked_mul(d)).ok_or_else(|| NpyError::Header("shape overflows".into()))?;
    let data = &bytes[start + header_len..];
    if Some(data.len()) != n.checked_mul(T::SIZE) {
        return Err(NpyError::Data(format!("shape {shape:?} needs {} bytes, the file has {}", n.saturating_mul(T::SIZE), data.len())));
    }
    Ok((shape, data.chunks_exact(T::SIZE).map(T::read_le).collect()))
}

/// Decodes a float array stored as `<f4` or `<f2` (the two point precisions of a training set), widened to f32.
pub fn decode_float(bytes: &[u8]) -> Result<(Vec<usize>, Vec<f32>), NpyError> {
    match decode::<f32>(bytes) {
        Err(NpyError::Header(m)) if m.starts_with("dtype '<f2'") => {
            let (shape, data) = decode::<half::f16>(bytes)?;
            Ok((shape, data.into_iter().map(f32::from).collect()))
        }
        other => other,
    }
}

/// Reads a whole .npy from a reader.
pub fn read<T: NpyElement>(r: &mut impl Read) -> Result<(Vec<usize>, Vec<T>), NpyError> {
    let mut bytes = Vec::new();
    r.read_to_end(&mut bytes).map_err(|e| NpyError::Format(e.to_string()))?;
    decode(&bytes)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_header_alignment() {
        let pts: Vec<f32> = (0..12).map(|i| i as f32 * 0.5 - 1.0).collect();
        let bytes = encode(&[3, 4], &pts).expect("encode");
        let header_len = usize::from(u16::from_le_bytes([bytes[8], bytes[9]]));
        assert_eq!((10 + header_len) % 64, 0, "data starts 64-byte aligned");
        assert_eq!(bytes[10 + header_len - 1], b'\n');
        assert_eq!(decode::<f32>(&bytes).expect("decode"), (vec![3, 4], pts));
        let raster = vec![0u8, 1, 1, 0, 1, 0];
        assert_eq!(decode::<u8>(&encode(&[1, 2, 3], &raster).expect("u8")).expect("decode"), (vec![1, 2, 3], raster));
        assert_eq!(decode::<u8>(&encode::<u8>(&[0], &[]).expect("empty")).expect("decode"), (vec![0], vec![]));
    }

    #[test]
    fn half_floats_decode_as_f32_within_half_precision_and_other_dtypes_are_refused() {
        let pts = [0.1f32, -3.7, 34.99, 0.83, 120.3, -0.001, 1.0, 0.0];
        let half: Vec<half::f16> = pts.iter().map(|&v| half::f16::from_f32(v)).collect();
        let bytes = encode(&[2, 4], &half).expect("encode");
        assert!(String::from_utf8_lossy(&bytes[..64]).contains("'<f2'"));
        let (shape, back) = decode_float(&bytes).expect("decode f2");
        assert_eq!(shape, vec![2, 4]);
        for (a, b) in pts.iter().zip(&back) {
            // 11 significant bits: relative error at most 2^-11.
            assert!((a - b).abs() <= a.abs() / 2048.0 + 1e-7, "{a} -> {b}");
        }
        assert_ne!(back, pts.to_vec(), "half precision rounds");
        assert_eq!(decode_float(&encode(&[2, 4], &pts).expect("f4")).expect("decode f4").1, pts.to_vec());
        assert!(matches!(decode_float(&encode(&[1], &[7i32]).expect("i4")), Err(NpyError::Header(m)) if m.contains("'<i4'")));
    }

    #[test]
    fn malformed_files_are_errors_not_panics() {
        let good = encode(&[2, 4], &[0f32; 8]).expect("encode");
        assert!(matches!(decode::<f32>(b"hello"), Err(NpyError::Format(_))));
        assert!(matches!(decode::<f32>(&good[..good.len() - 1]), Err(NpyError::Data(_))));
        assert!(matches!(decode::<u8>(&good), Err(NpyError::Header(m)) if m.contains("dtype")));
        let mut bad_shape = good.clone();
        let at = bad_shape.windows(6).position(|w| w == b"(2, 4)").expect("shape in header");
        bad_shape[at + 1] = b'x';
        assert!(matches!(decode::<f32>(&bad_shape), Err(NpyError::Header(_))));
        let mut long_header = good.clone();
        long_header[8] = 0xff;
        long_header[9] = 0xff;
        assert!(decode::<f32>(&long_header).is_err());
    }
}
