//! Depth frames as files (CONVENTIONS): 16-bit single-channel PNG (Z16 / 16UC1), 0 = no data,
//! metres = value × depth scale. Reading checks the format and names the file in every error.

use std::fs::File;
use std::io::{BufReader, BufWriter};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why a depth frame file could not be read or written.
#[derive(Debug, Error)]
pub enum DepthPngError {
    /// Opening or writing failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Not a PNG, or a damaged or truncated one.
    #[error("{}: not a readable PNG ({reason})", path.display())]
    Decode {
        /// The file.
        path: PathBuf,
        /// The decoder's reason.
        reason: String,
    },
    /// A PNG of another size than the camera's (or larger than any depth camera's).
    #[error("{}: frame is {}×{}, the camera says {}×{}", path.display(), found.0, found.1, expected.0, expected.1)]
    Size {
        /// The file.
        path: PathBuf,
        /// Its header's width and height.
        found: (u32, u32),
        /// What was expected (or the largest allowed).
        expected: (u32, u32),
    },
    /// A PNG, but not 16-bit single-channel.
    #[error("{}: a depth frame must be a 16-bit single-channel PNG, this is {found}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What it is.
        found: String,
    },
}

/// A decoded depth frame.
#[derive(Debug, Clone, PartialEq)]
pub struct DepthImage {
    /// Width, pixels.
    pub width: u32,
    /// Height, pixels.
    pub height: u32,
    /// Row-major depth values.
    pub data: Vec<u16>,
}

/// Largest image side read, pixels: a depth camera's frame (as a mission's camera may be),
/// whatever a header claims.
const MAX_SIDE: u32 = planner_mission::bounds::MAX_IMAGE_SIDE;

/// Reads a 16-bit single-channel PNG of at most [`MAX_SIDE`] pixels a side.
pub fn read(path: &Path) -> Result<DepthImage, DepthPngError> {
    read_sized(path, None)
}

/// Reads a 16-bit single-channel PNG, refusing from its header, before anything is decoded,
/// one that is not `size` (width, height) when given. The decoder's memory is bounded by the
/// size so checked: a small file declaring a huge image allocates nothing.
pub fn read_sized(path: &Path, size: Option<(u32, u32)>) -> Result<DepthImage, DepthPngError> {
    let mut data = Vec::new();
    let (width, height) = read_into(path, size, &mut Vec::new(), &mut data)?;
    Ok(DepthImage {
        width,
        height,
        data,
    })
}

/// [`read_sized`] into buffers the caller keeps (`bytes` for the decoder, `data` for the
/// depths), so that reading frame after frame allocates and faults in no fresh memory; returns
/// the width and height.
pub fn read_into(
    path: &Path,
    size: Option<(u32, u32)>,
    bytes: &mut Vec<u8>,
    data: &mut Vec<u16>,
) -> Result<(u32, u32), DepthPngError> {
    let file = File::open(path).map_err(|source| DepthPngError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let decode = |e: png::DecodingError| DepthPngError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let mut decoder = png::Decoder::new_with_limits(
        BufReader::new(file),
        png::Limits {
            bytes: (MAX_SIDE as usize).pow(2) * 2 + (1 << 20),
        },
    );
    decoder.set_ignore_text_chunk(true);
    let mut reader = decoder.read_info().map_err(decode)?;
    let info = reader.info();
    let (color, depth) = (info.color_type, info.bit_depth);
    if color != png::ColorType::Grayscale || depth != png::BitDepth::Sixteen {
        return Err(DepthPngError::Format {
            path: path.to_path_buf(),
            found: format!("{}-bit {color:?}", depth as u8),
        });
    }
    let (w, h) = (info.width, info.height);
    if let Some((ew, eh)) = size
        && (w, h) != (ew, eh)
    {
        return Err(DepthPngError::Size {
            path: path.to_path_buf(),
            found: (w, h),
            expected: (ew, eh),
        });
    }
    if w > MAX_SIDE || h > MAX_SIDE {
        return Err(DepthPngError::Size {
            path: path.to_path_buf(),
            found: (w, h),
            expected: (MAX_SIDE, MAX_SIDE),
        });
    }
    bytes.resize(reader.output_buffer_size().unwrap_or(0), 0);
    let frame = reader.next_frame(bytes).map_err(decode)?;
    // PNG stores 16-bit samples big-endian.
    data.clear();
    data.extend(
        bytes[..frame.buffer_size()]
            .chunks_exact(2)
            .map(|b| u16::from_be_bytes([b[0], b[1]])),
    );
    Ok((w, h))
}

/// Writes a 16-bit single-channel PNG.
pub fn write(path: &Path, width: u32, height: u32, data: &[u16]) -> Result<(), DepthPngError> {
    let io = |source: std::io::Error| DepthPngError::Io {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(io)?;
    let mut enc = png::Encoder::new(BufWriter::new(file), width, height);
    enc.set_color(png::ColorType::Grayscale);
    enc.set_depth(png::BitDepth::Sixteen);
    let encode = |e: png::EncodingError| DepthPngError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let mut w = enc.write_header().map_err(encode)?;
    let bytes: Vec<u8> = data.iter().flat_map(|v| v.to_be_bytes()).collect();
    w.write_image_data(&bytes).map_err(encode)?;
    w.finish().map_err(encode)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_and_format_errors() {
        let dir = std::env::temp_dir().join(format!("depth-png-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("a.png");
        let data: Vec<u16> = (0..12).map(|i| i * 5000).collect();
        write(&p, 4, 3, &data).unwrap();
        let back = read(&p).unwrap();
        assert_eq!((back.width, back.height), (4, 3));
        assert_eq!(back.data, data);
        // An 8-bit PNG is refused by format.
        let q = dir.join("b.png");
        let mut enc = png::Encoder::new(File::create(&q).unwrap(), 2, 2);
        enc.set_color(png::ColorType::Grayscale);
        enc.set_depth(png::BitDepth::Eight);
        enc.write_header()
            .unwrap()
            .write_image_data(&[0, 1, 2, 3])
            .unwrap();
        assert!(matches!(read(&q), Err(DepthPngError::Format { .. })));
        // A truncated one is a decode error naming the file.
        let bytes = std::fs::read(&p).unwrap();
        let t = dir.join("c.png");
        std::fs::write(&t, &bytes[..bytes.len() / 2]).unwrap();
        let e = read(&t).unwrap_err();
        assert!(e.to_string().contains("c.png"), "{e}");
        // Not a PNG at all.
        let n = dir.join("d.png");
        std::fs::write(&n, b"hello").unwrap();
        assert!(matches!(read(&n), Err(DepthPngError::Decode { .. })));
    }
}
