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

/// Reads a 16-bit single-channel PNG.
pub fn read(path: &Path) -> Result<DepthImage, DepthPngError> {
    let file = File::open(path).map_err(|source| DepthPngError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let decode = |e: png::DecodingError| DepthPngError::Decode {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    let mut reader = png::Decoder::new(BufReader::new(file))
        .read_info()
        .map_err(decode)?;
    let info = reader.info();
    let (color, depth) = (info.color_type, info.bit_depth);
    if color != png::ColorType::Grayscale || depth != png::BitDepth::Sixteen {
        return Err(DepthPngError::Format {
            path: path.to_path_buf(),
            found: format!("{}-bit {color:?}", depth as u8),
        });
    }
    let (width, height) = (info.width, info.height);
    let mut buf = vec![0u8; reader.output_buffer_size().unwrap_or(0)];
    let frame = reader.next_frame(&mut buf).map_err(decode)?;
    let bytes = &buf[..frame.buffer_size()];
    // PNG stores 16-bit samples big-endian.
    let data = bytes
        .chunks_exact(2)
        .map(|b| u16::from_be_bytes([b[0], b[1]]))
        .collect();
    Ok(DepthImage {
        width,
        height,
        data,
    })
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
