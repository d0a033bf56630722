//! The robust mode's edge extraction: scans along image rows (parallel edge) and columns (edge
//! ahead) from the plate outward, and finds where the plate ends with support on both sides:
//! a run of plate pixels, then pixels clearly below the plate (the floor) with almost no plate
//! among them. The edge is placed past the last plate pixel by half the mixed pixels before the
//! floor, on the levelled plate plane, so the depth noise does not move it.

use crate::level::{Class, Levelled};
use planner_sdk::math::{Point3, Vector3};

/// Plate pixels needed in a run before an edge is believed.
const MIN_RUN: usize = 4;
/// Missing or odd pixels tolerated inside a plate run.
const MAX_GAP: usize = 3;
/// Pixels looked at beyond a candidate edge.
const LOOK_AHEAD: usize = 10;
/// Floor pixels needed among them.
const MIN_FLOOR: usize = 4;
/// Plate pixels tolerated among them (a stray flying pixel).
const MAX_PLATE_AHEAD: usize = 1;

/// Counters of what a scan saw.
#[derive(Debug, Default, Clone, Copy)]
pub struct Seen {
    /// Pixels looked at.
    pub pixels: usize,
    /// Of which with no depth.
    pub missing: usize,
}

/// A scan line to run: its first pixel, its step and how many pixels it covers.
pub type Start = ((isize, isize), (isize, isize), usize);

/// A frame's scan lines and the buffers to run them on two cores.
#[derive(Debug, Default)]
pub struct Lines {
    /// The lines to run, in order.
    pub lines: Vec<Start>,
    second: Vec<(f64, f64)>,
    bufs: [Vec<(u32, f64)>; 2],
}

impl Lines {
    /// Runs every line with `scan` (given its line, counters and a reused buffer), the first
    /// half of their pixels on the helper core and the rest on this one
    /// ([`planner_sdk::join`]); each line is scanned as on its own, so the halves change no
    /// answer. The points found go to `found` in the lines' order. Returns what the scans saw
    /// and the index of the last line that found a point.
    pub fn run<F>(&mut self, scan: F, found: &mut Vec<(f64, f64)>) -> (Seen, Option<usize>)
    where
        F: Fn(&Start, &mut Seen, &mut Vec<(u32, f64)>) -> Option<(f64, f64)> + Sync,
    {
        let pixels = self.lines.iter().map(|l| l.2 as u64);
        let split = planner_sdk::join::cuts(pixels, 2).next().unwrap_or(0);
        let (first, rest) = self.lines.split_at(split);
        let [b0, b1] = &mut self.bufs;
        let second = &mut self.second;
        found.clear();
        second.clear();
        let part = |lines: &[Start], offset: usize, out: &mut Vec<(f64, f64)>, buf: &mut Vec<_>| {
            let (mut seen, mut last) = (Seen::default(), None);
            for (i, l) in lines.iter().enumerate() {
                if let Some(p) = scan(l, &mut seen, buf) {
                    out.push(p);
                    last = Some(offset + i);
                }
            }
            (seen, last)
        };
        let ((s1, l1), (s2, l2)) = planner_sdk::join::join(
            || part(first, 0, found, b0),
            || part(rest, split, second, b1),
        );
        found.extend_from_slice(second);
        let seen = Seen {
            pixels: s1.pixels + s2.pixels,
            missing: s1.missing + s2.missing,
        };
        (seen, l2.or(l1))
    }
}

/// A scan line through the image: its pixels' raw depths and rays, which are affine along the
/// line (the scans run through tens of thousands of pixels a frame: a matrix product each would
/// be most of the localizer's time).
struct Line<'a> {
    data: &'a [u16],
    width: isize,
    start: (isize, isize),
    step: (isize, isize),
    /// Pixels on the image, from the start.
    len: usize,
    ray0: Vector3,
    ray_step: Vector3,
}

impl<'a> Line<'a> {
    fn new(
        lv: &Levelled,
        data: &'a [u16],
        width: usize,
        start: (isize, isize),
        step: (isize, isize),
        n: usize,
    ) -> Self {
        let height = (data.len() / width.max(1)) as isize;
        // Pixels before the line leaves [0, size) along one axis.
        let fits = |at: isize, by: isize, size: isize| -> usize {
            if at < 0 || at >= size {
                0
            } else if by > 0 {
                ((size - 1 - at) / by + 1) as usize
            } else if by < 0 {
                (at / -by + 1) as usize
            } else {
                usize::MAX
            }
        };
        let len = n
            .min(fits(start.0, step.0, width as isize))
            .min(fits(start.1, step.1, height));
        let ray0 = lv.ray(start.0 as f64, start.1 as f64);
        let ray_step = lv.ray((start.0 + step.0) as f64, (start.1 + step.1) as f64) - ray0;
        Line {
            data,
            width: width as isize,
            start,
            step,
            len,
            ray0,
            ray_step,
        }
    }

    /// The `i`-th pixel's raw depth and ray; `i < self.len`.
    #[inline]
    fn at(&self, i: usize) -> (u16, Vector3) {
        let u = self.start.0 + self.step.0 * i as isize;
        let v = self.start.1 + self.step.1 * i as isize;
        (
            self.data[(v * self.width + u) as usize],
            self.ray0 + self.ray_step * i as f64,
        )
    }

    /// The `i`-th pixel's class, `None` off the image.
    #[inline]
    fn class(&self, lv: &Levelled, i: usize) -> Option<Class> {
        (i < self.len).then(|| {
            let (raw, d) = self.at(i);
            lv.class_on(&d, raw)
        })
    }
}

/// Sub-pixel position `t` steps along the scan line.
fn position(start: (isize, isize), step: (isize, isize), t: f64) -> (f64, f64) {
    (
        start.0 as f64 + step.0 as f64 * t,
        start.1 as f64 + step.1 as f64 * t,
    )
}

/// Scans `n` pixels from (u0, v0) in steps of (du, dv) and returns the sub-pixel position of
/// the plate's end, if one is found with support.
pub fn scan(
    lv: &Levelled,
    data: &[u16],
    width: usize,
    start: (isize, isize),
    step: (isize, isize),
    n: usize,
    seen: &mut Seen,
) -> Option<(f64, f64)> {
    let line = Line::new(lv, data, width, start, step, n);
    let at = |i: usize| line.class(lv, i);
    // Leftwards past a nearer surface's side the floor is what the second imager cannot see:
    // a band with no depth that grows as the step nears the camera, wider than any gap a plate
    // run tolerates. Only with the floor after it is it taken for that band.
    let occluded = if step.0 < 0 {
        MAX_GAP + occlusion_band(lv, start).ceil() as usize
    } else {
        MAX_GAP
    };
    let mut run = 0usize;
    let mut gap = 0usize;
    // Whether the pixels since the last plate one all had no depth.
    let mut only_missing = true;
    let mut last_plate: Option<usize> = None;
    let mut i = 0;
    while i < n {
        let Some(class) = at(i) else { break };
        seen.pixels += 1;
        match class {
            Class::Plate => {
                if gap > MAX_GAP {
                    run = 0;
                }
                run += 1;
                gap = 0;
                only_missing = true;
                last_plate = Some(i);
            }
            Class::Missing => {
                seen.missing += 1;
                gap += 1;
            }
            Class::Below | Class::Other => {
                if run >= MIN_RUN && class == Class::Below {
                    let (mut plate, mut floor, mut first_floor) = (0, 0, i);
                    for j in i..(i + LOOK_AHEAD).min(n) {
                        match at(j) {
                            Some(Class::Plate) => plate += 1,
                            Some(Class::Below) => {
                                if floor == 0 {
                                    first_floor = j;
                                }
                                floor += 1;
                            }
                            _ => {}
                        }
                    }
                    if plate <= MAX_PLATE_AHEAD && floor >= MIN_FLOOR {
                        // The edge lies past the last plate pixel by half the mixed pixels
                        // between it and the floor; pixels with no depth there are the side of
                        // the step the second imager could not see, not the step itself.
                        let lp = last_plate?;
                        let mixed = (lp + 1..first_floor)
                            .filter(|&j| at(j) == Some(Class::Other))
                            .count();
                        let t = lp as f64 + 0.5 + 0.5 * mixed as f64;
                        return Some(position(start, step, t));
                    }
                }
                gap += 1;
                only_missing = false;
            }
        }
        if gap > MAX_GAP && !(only_missing && gap <= occluded) {
            run = 0;
        }
        i += 1;
    }
    None
}

/// Width in pixels of the band the second imager cannot see beside a step of the plate's
/// thickness at the plate pixel `at`: the disparity difference f·B·(1/Z_top − 1/Z_floor), where
/// along one ray Z_floor = Z_top·(H + t)/H for a camera H above the top.
fn occlusion_band(lv: &Levelled, at: (isize, isize)) -> f64 {
    let Some((_, z)) = lv.on_plate(at.0 as f64, at.1 as f64) else {
        return 0.0;
    };
    let h = (lv.centre.z - lv.plate_z).max(1e-3);
    lv.k.fx * planner_sdk::camera::D435_BASELINE * lv.thickness / (z.max(1e-3) * (h + lv.thickness))
}

/// The plate-plane point of sub-pixel (u, v), with its range.
pub fn edge_point(lv: &Levelled, u: f64, v: f64) -> Option<(Point3, f64)> {
    lv.on_plate(u, v)
}

/// Samples on each side of a step needed to believe it.
const MIN_SIDE: usize = 6;
/// Samples on each side of a step its levels are checked on.
const SUPPORT: usize = 12;

/// Deepest floor below the plate top a step is fitted to, in plate thicknesses: a plate lifted
/// off the floor by up to its own thickness (a bowed plate's ends, dunnage).
const DEEPEST_FLOOR: f64 = 2.0;

/// Furthest depth at which a step's levels can be checked on [`SUPPORT`] samples a side: where
/// twice their mean's noise (the errors correlated over a couple of pixels) reaches half the
/// plate's thickness, m.
pub fn checkable_to(lv: &Levelled) -> f64 {
    let sigma = lv.thickness / 4.0 * (SUPPORT as f64 / 2.0).sqrt() / lv.noise;
    (sigma * lv.k.fx * planner_sdk::camera::D435_BASELINE / planner_sdk::camera::D435_SUBPIXEL)
        .sqrt()
}

/// Scans like [`scan`] but finds the plate's end as the best single step from the plate level
/// to the floor level (least squares over the whole scan line), which stays reliable where
/// the depth noise approaches the plate's thickness. `buf` is a reused buffer.
#[allow(clippy::too_many_arguments)]
pub fn step_scan(
    lv: &Levelled,
    data: &[u16],
    width: usize,
    start: (isize, isize),
    step: (isize, isize),
    n: usize,
    seen: &mut Seen,
    buf: &mut Vec<(u32, f64)>,
) -> Option<(f64, f64)> {
    let t = lv.thickness;
    let line = Line::new(lv, data, width, start, step, n);
    seen.pixels += line.len;
    // Written in place rather than pushed: this loop is most of the scan's time, and a push's
    // check for room (and its call to grow) kept the buffer's address from staying in a
    // register. The `m` samples with depth go to the front, in order (m ≤ i); the buffer is
    // only lengthened where the last line left it short, not filled afresh for each.
    if buf.len() < line.len {
        buf.resize(line.len, (0, 0.0));
    }
    let (mut m, mut s1, mut s2) = (0, 0.0, 0.0);
    for i in 0..line.len {
        let (raw, d) = line.at(i);
        let z = raw as f64 * lv.k.depth_scale;
        if raw == 0 || z > lv.max_range {
            continue;
        }
        // Clamp so that reflections and objects weigh no more than a wrong level would.
        let dz = lv.height(&d, z).clamp(-DEEPEST_FLOOR * t, 0.5 * t);
        s1 += dz;
        s2 += dz * dz;
        buf[m] = (i as u32, dz);
        m += 1;
    }
    buf.truncate(m);
    seen.missing += line.len - m;
    if m < 2 * MIN_SIDE {
        return None;
    }
    // The floor's level is fitted too, between one thickness below the top and the deepest
    // (a least-squares level held to an interval is its mean clamped to it): where a bowed
    // plate lies on its middle its ends stand off the floor, as a plate on dunnage does.
    let mut n_floor = m as f64;
    let mut plate_ss = 0.0;
    let mut best: Option<(f64, usize)> = None;
    for (k, &(_, dz)) in buf.iter().enumerate() {
        if k >= MIN_SIDE && m - k >= MIN_SIDE {
            let f = (s1 / n_floor).clamp(-DEEPEST_FLOOR * t, -t);
            let cost = plate_ss + s2 - 2.0 * f * s1 + n_floor * f * f;
            if best.is_none_or(|(c, _)| cost < c) {
                best = Some((cost, k));
            }
        }
        plate_ss += dz * dz;
        n_floor -= 1.0;
        s1 -= dz;
        s2 -= dz * dz;
    }
    let (_, k) = best?;
    // Support: the samples next to the step sit at the plate and floor levels.
    let near = SUPPORT.min(k).min(m - k);
    let mean = |s: &[(u32, f64)]| s.iter().map(|p| p.1).sum::<f64>() / s.len() as f64;
    let before = mean(&buf[k - near..k]);
    let after = mean(&buf[k..k + near]);
    // The levels beside the step are means of a few samples whose errors are correlated over
    // a couple of pixels: allowed to stray by what that noise does, never less than t/3.
    let (u, v) = position(start, step, k as f64);
    let z = lv.on_plate(u, v).map_or(1.0, |(_, s)| s);
    let tol = (t / 3.0).max(2.0 * lv.sigma(z) / (near as f64 / 2.0).sqrt());
    // Where the noise would let any two levels pass, the step cannot be checked: none.
    if z > checkable_to(lv) {
        return None;
    }
    if before.abs() > tol || after > tol - t {
        return None;
    }
    // Past the last plate sample by half a pixel: samples with no depth between it and the
    // floor are the side of the step the second imager could not see, not the step.
    let at = buf[k - 1].0 as f64 + 0.5;
    Some(position(start, step, at))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A stand-in scan: finds a point on lines whose start column is not a multiple of three,
    /// counting each line's pixels and using the buffer as a real scan does.
    fn fake(l: &Start, seen: &mut Seen, buf: &mut Vec<(u32, f64)>) -> Option<(f64, f64)> {
        buf.clear();
        buf.extend((0..l.2 as u32).map(|i| (i, i as f64)));
        seen.pixels += l.2;
        seen.missing += l.2 / 7;
        (l.0.0 % 3 != 0).then_some((l.0.0 as f64, buf.len() as f64))
    }

    #[test]
    fn lines_run_in_halves_give_what_they_give_one_after_the_other() {
        let mut lines = Lines::default();
        for count in [0usize, 1, 2, 3, 17, 200] {
            lines.lines.clear();
            lines
                .lines
                .extend((0..count).map(|i| ((i as isize, 5), (0, -1), 10 + (i * 37) % 90)));
            let (mut found, mut want) = (Vec::new(), Vec::new());
            let (seen, last) = lines.run(fake, &mut found);
            let (mut seen_want, mut last_want, mut buf) = (Seen::default(), None, Vec::new());
            for (i, l) in lines.lines.iter().enumerate() {
                if let Some(p) = fake(l, &mut seen_want, &mut buf) {
                    want.push(p);
                    last_want = Some(i);
                }
            }
            assert_eq!(found, want, "{count} lines");
            assert_eq!(last, last_want);
            assert_eq!(
                (seen.pixels, seen.missing),
                (seen_want.pixels, seen_want.missing)
            );
        }
    }
}
