//! The frame source trait: where depth frames come from (a live camera, a recording, the
//! simulator).

use crate::camera::Intrinsics;
use crate::error::PluginError;
use crate::math::Real;
use crate::regions::Regions;

/// A source of depth frames.
pub trait FrameSource {
    /// The plugin's name.
    fn name(&self) -> &str;
    /// Opens the device or recording; called once before the first frame.
    fn start(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// Closes it; called once at the end of a run (also after a stop).
    fn stop(&mut self) -> Result<(), PluginError> {
        Ok(())
    }
    /// The stream's intrinsics (from the device, for a live camera).
    fn intrinsics(&self) -> Intrinsics;
    /// The frame for time `time_s`, or `None` when no frame came. The slice lives until the
    /// next call.
    fn frame(&mut self, time_s: Real) -> Result<Option<&[u16]>, PluginError>;
    /// The frame for time `time_s` where only the pixels `regions` holds are needed: the others
    /// may hold anything. A source that can make fewer pixels (the simulator) makes only those;
    /// the default sends the whole frame.
    fn frame_in(&mut self, time_s: Real, regions: &Regions) -> Result<Option<&[u16]>, PluginError> {
        let _ = regions;
        self.frame(time_s)
    }
    /// The frame for time `time_s` into `out`, resized to the frame's pixels; with `regions`
    /// only the pixels they hold are needed, and the others keep what `out` held. `false` when
    /// no frame came (`out` is then unchanged). The default copies [`FrameSource::frame`] or
    /// [`FrameSource::frame_in`] over (only the regions' rows' spans once `out` has the frame's
    /// size); a source that makes its frames (the simulator) makes them there, without a copy.
    fn frame_into(
        &mut self,
        time_s: Real,
        regions: Option<&Regions>,
        out: &mut Vec<u16>,
    ) -> Result<bool, PluginError> {
        let width = self.intrinsics().width as usize;
        let frame = match regions {
            Some(r) => self.frame_in(time_s, r)?,
            None => self.frame(time_s)?,
        };
        let Some(f) = frame else {
            return Ok(false);
        };
        match regions {
            Some(r) if out.len() == f.len() && width > 0 => {
                for (v, row) in f.chunks_exact(width).enumerate() {
                    let s = r.span(v as u32);
                    let (a, b) = (s.start as usize, (s.end as usize).min(width));
                    if a < b {
                        out[v * width + a..v * width + b].copy_from_slice(&row[a..b]);
                    }
                }
            }
            _ => {
                out.clear();
                out.extend_from_slice(f);
            }
        }
        Ok(true)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::regions::Window;

    /// Frames of one value each, the next value a call.
    struct Counting(u16);

    impl FrameSource for Counting {
        fn name(&self) -> &str {
            "counting"
        }
        fn intrinsics(&self) -> Intrinsics {
            Intrinsics {
                width: 8,
                height: 4,
                ..Intrinsics::D435_848X480
            }
        }
        fn frame(&mut self, _: Real) -> Result<Option<&[u16]>, PluginError> {
            self.0 += 1;
            let v: &'static [u16] = match self.0 {
                1 => &[1; 32],
                2 => &[2; 32],
                _ => return Ok(None),
            };
            Ok(Some(v))
        }
    }

    #[test]
    fn the_default_frame_into_copies_the_whole_frame_or_only_the_regions() {
        let mut s = Counting(0);
        let mut out = Vec::new();
        // A frame asked for in part before `out` has its size comes whole.
        let mut r = Regions::default();
        r.push(Window {
            rows: 1..3,
            row_step: 1,
            cols: 2..5,
        });
        assert!(s.frame_into(0.0, Some(&r), &mut out).unwrap());
        assert_eq!(out, [1; 32]);
        assert!(s.frame_into(0.1, Some(&r), &mut out).unwrap());
        for (i, &p) in out.iter().enumerate() {
            let (u, v) = (i % 8, i / 8);
            let inside = (1..3).contains(&v) && (2..5).contains(&u);
            assert_eq!(p, if inside { 2 } else { 1 }, "pixel ({u}, {v})");
        }
        // No frame leaves `out` as it was.
        assert!(!s.frame_into(0.2, None, &mut out).unwrap());
        assert_eq!(out.iter().filter(|&&p| p == 2).count(), 6);
    }
}
