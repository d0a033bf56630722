//! Example frame-source plugin: replays a folder of 16-bit single-channel depth PNGs (the
//! project's depth-frame format) in file-name order, one per call, as if they came from the
//! camera; `None` once the folder is exhausted.
//!
//! `localization: {source: png-replay, ...}` with the folder and intrinsics in the plugin's
//! configuration: `{"folder": "frames/", "intrinsics": {"width": 848, ...}}`.

use planner_sdk::{FrameSource, Intrinsics, PluginError};
use serde::Deserialize;
use std::path::PathBuf;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Config {
    folder: PathBuf,
    intrinsics: Intrinsics,
}

/// Replays PNG frames.
pub struct PngReplay {
    files: Vec<PathBuf>,
    next: usize,
    intrinsics: Intrinsics,
    frame: Vec<u16>,
}

impl PngReplay {
    /// From the configuration as JSON text.
    pub fn from_config_json(text: &str) -> Result<Self, PluginError> {
        let c: Config =
            serde_json::from_str(text).map_err(|e| PluginError::Config(e.to_string()))?;
        let mut files: Vec<PathBuf> = std::fs::read_dir(&c.folder)
            .map_err(|e| PluginError::Init(format!("{}: {e}", c.folder.display())))?
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "png"))
            .collect();
        files.sort();
        if files.is_empty() {
            return Err(PluginError::Init(format!(
                "{}: no .png frames",
                c.folder.display()
            )));
        }
        Ok(PngReplay {
            files,
            next: 0,
            intrinsics: c.intrinsics,
            frame: Vec::new(),
        })
    }
}

impl FrameSource for PngReplay {
    fn name(&self) -> &str {
        "png-replay"
    }

    fn intrinsics(&self) -> Intrinsics {
        self.intrinsics
    }

    fn frame(&mut self, _time_s: f64) -> Result<Option<&[u16]>, PluginError> {
        let Some(path) = self.files.get(self.next) else {
            return Ok(None);
        };
        self.next += 1;
        let fail = |e: String| PluginError::Runtime(format!("{}: {e}", path.display()));
        let file = std::fs::File::open(path).map_err(|e| fail(e.to_string()))?;
        let mut reader = png::Decoder::new(std::io::BufReader::new(file))
            .read_info()
            .map_err(|e| fail(e.to_string()))?;
        let info = reader.info();
        if info.color_type != png::ColorType::Grayscale || info.bit_depth != png::BitDepth::Sixteen
        {
            return Err(fail("not a 16-bit single-channel PNG".into()));
        }
        if (info.width, info.height) != (self.intrinsics.width, self.intrinsics.height) {
            return Err(fail(format!(
                "{}×{}, the configured stream is {}×{}",
                info.width, info.height, self.intrinsics.width, self.intrinsics.height
            )));
        }
        let mut buf = vec![0u8; reader.output_buffer_size().unwrap_or(0)];
        let f = reader
            .next_frame(&mut buf)
            .map_err(|e| fail(e.to_string()))?;
        self.frame.clear();
        self.frame.extend(
            buf[..f.buffer_size()]
                .chunks_exact(2)
                .map(|b| u16::from_be_bytes([b[0], b[1]])),
        );
        Ok(Some(&self.frame))
    }
}

planner_sdk::export_plugin! {
    kind: frame_source,
    name: "png-replay",
    version: env!("CARGO_PKG_VERSION"),
    schema: r#"{"type": "object", "required": ["folder", "intrinsics"], "properties": {"folder": {"type": "string"}, "intrinsics": {"type": "object"}}}"#,
    docs: "Replays a folder of 16-bit depth PNGs in file-name order as the camera.",
    plugin: PngReplay,
    create: PngReplay::from_config_json,
}
