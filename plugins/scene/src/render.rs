//! The renderer: every pixel's ray cast onto the plate or the floor, then the camera's error
//! laid on top (see [`crate::profile`] for what each profile models).
//!
//! Built for speed, since a simulated run renders ten frames a second of mission time. One pass
//! per row does almost everything: within a row a pixel's ray direction is linear in its
//! column, so the ray, its hit on the plate or floor, the correlated error (a precomputed field
//! read at a fresh offset per frame), the dropout and the quantisation are a few arithmetic
//! operations per pixel in a loop the compiler vectorises, streaming nothing but the output, a
//! label byte and the field. The steps where the plate ends are then found by comparing whole
//! rows, and only the few pixels about them are touched again (bleeding, occlusion, mixed
//! pixels). A row meets the plate in one run whose ends are found per row in f64, with a
//! tolerance for f32's rounding, the bow and the edges' rounding (`Frame::row_run`): a pixel
//! then needs only its depth, and the few pixels near the run's ends are cast in full, so every
//! frame is the one the full cast gives. Every buffer is reused: no allocation per frame once
//! warm. The row pass can be split
//! in bands ([`Renderer::with_threads`]), halved between the SDK's helper core and the caller's
//! ([`planner_sdk::join`]: a band is not worth a thread's start, 40–60 µs here). A
//! frame can be rendered in part, only where a localizer reads ([`Renderer::render_in`]), each
//! pixel as the whole frame has it.

use crate::field::{self, FIELD_ROWS, FIELD_UNIT, FIELD_WIDTH, HOLE_BITS, HOLE_CELL, HOLE_CELLS};
use crate::profile::Profile;
use crate::rng::hashed;
use crate::{BASELINE, Rng, Scene, Shot};
use planner_sdk::Regions;
use planner_sdk::math::{Point2, Rotation3, Vector3};
use std::ops::Range;
use std::sync::Arc;

/// Size of the per-pixel white-noise tables (a power of two, longer than any image row).
const TABLE: usize = 1 << 16;

/// Labels of a pixel: floor (or nothing) and plate top (bled pixels count as plate).
const FLOOR: u8 = 0;
const PLATE: u8 = 1;

/// Widest occlusion band drawn, pixels. A wider one needs a step of more than 1.5 m⁻¹ in inverse
/// depth at the reference D435's f·B, beyond any plate seen from a crawler; the bound is what
/// lets a part of a frame be rendered on its own exactly (see [`Renderer::render_in`]).
const MAX_BAND: usize = 32;

/// Salts of the hashed draws: a step's mixed pixels at its near and far side (whether, and
/// where between the two surfaces), its occlusion band's dithered width, and a pixel's
/// reflection (whether, and how far off).
const SALT_FLYING: u64 = 0;
const SALT_BAND: u64 = 4;
const SALT_SPECULAR: u64 = 5;

/// The hole mask's setting: share and blob size.
type HoleKey = (f64, f64);

/// Ray-casts depth frames.
#[derive(Debug, Clone)]
pub struct Renderer {
    rng: Rng,
    /// Column numbers as f32 (the row loop's only per-column input besides the tables), and
    /// those of every fourth column (the blocks the hole mask is looked up for).
    cols: Vec<f32>,
    blocks: Vec<f32>,
    /// Per frame: the label of each pixel.
    label: Vec<u8>,
    /// Per row, for each thread rendering rows: each pixel's cell of the hole mask and its
    /// exact depth.
    scratch: Vec<Scratch>,
    /// Threads the row pass runs on (1: the calling thread only).
    threads: usize,
    /// Per frame: each row's offsets into the white-noise tables.
    offsets: Vec<(u32, u32)>,
    /// Per frame: how far the near surface bleeds along each row and down each column.
    reach_rows: Vec<usize>,
    reach_cols: Vec<usize>,
    /// Per frame: the vertical steps (pixel index, +1 plate above / −1 plate below).
    steps: Vec<(u32, i8)>,
    /// Per frame: the columns rendered of each row (all of them for a whole frame), and each
    /// row's columns asked for widened along the row.
    spans: Vec<(u32, u32)>,
    wide: Vec<(usize, usize)>,
    /// Per frame: where each thread's band of rows ends.
    ends: Vec<usize>,
    /// Per frame: the seed of the draws made per pixel or per step ([`hashed`]).
    seed: u64,
    /// Per-pixel tables, 16 bits a value so that both stay in the second-level cache: unit
    /// normals in steps of [`FIELD_UNIT`], uniforms in steps of 2⁻¹⁶.
    normals: Vec<i16>,
    uniforms: Vec<u16>,
    field: Option<(f64, Arc<Vec<i16>>)>,
    /// A row of zeros: the correlated error's row where there is no field.
    no_field: Vec<i16>,
    holes: Option<(HoleKey, Arc<Vec<u8>>)>,
    hole_offset: (i32, i32),
}

/// One row's working buffers.
#[derive(Debug, Clone, Default)]
struct Scratch {
    cells: Vec<u32>,
    zs: Vec<f32>,
    /// The steps between the band's rows ([`column_steps`]).
    steps: Vec<(u32, i8)>,
}

/// What the row pass reads besides the frame: the tables, the fields and each row's offsets.
struct Tables<'a> {
    cols: &'a [f32],
    blocks: &'a [f32],
    offsets: &'a [(u32, u32)],
    normals: &'a [i16],
    uniforms: &'a [u16],
    field: Option<&'a [i16]>,
    no_field: &'a [i16],
    holes: Option<&'a [u8]>,
    /// The seed of the frame's hashed draws and each row's reach of the bleed.
    seed: u64,
    reach_rows: &'a [usize],
}

impl Tables<'_> {
    /// Pixel (u, v) rendered at exact depth `z`, with the same error the row pass gave it.
    fn repaint(&self, f: &Frame, u: usize, v: usize, z: f32) -> u16 {
        let n = self.normals[self.offsets[v].0 as usize + u] as f32;
        let c = match self.field {
            Some(g) => g[((f.field_y + v) & (FIELD_ROWS - 1)) * FIELD_WIDTH + f.field_x + u] as f32,
            None => 0.0,
        };
        f.quantise(z, c, n, u as f32, true)
    }
}

/// Everything a frame's pixels share, in the f32 the row loop uses.
#[derive(Clone, Copy)]
struct Frame {
    /// Camera centre and the ray of pixel (0, 0) with its steps per column and per row, all
    /// turned into the plate frame (optical z = 1, so a hit's ray parameter is its optical
    /// depth); `cz` is the camera's height over the plate top.
    c: [f32; 2],
    cz: f32,
    r0: [f32; 3],
    ru: [f32; 3],
    rv: [f32; 3],
    length: f32,
    width: f32,
    /// Bow: the plate top below the crawler's tangent plane by q·(X − X₀)²; the floor below it
    /// by d0 + d1·(X − X₀).
    q: f32,
    x0: f32,
    d0: f32,
    d1: f32,
    radius: f32,
    inv_cz: f32,
    /// Error: σ = sigma_k·Z², split into correlated (a) and white (b) parts, each per step of
    /// its table ([`FIELD_UNIT`], a power of two: the products are exactly those of the unit
    /// errors, for a multiplication less per pixel).
    sigma_k: f32,
    a: f32,
    b: f32,
    max: f32,
    inv_scale: f32,
    /// f·B where the image's left band is invalid (0 without occlusion).
    left_band: f32,
    /// Whether the surface has holes, and where their mask lies on the plate, cells.
    holes: bool,
    hole_offset: (i32, i32),
    /// Column offset into the correlated field.
    field_x: usize,
    field_y: usize,
}

/// One pixel's geometry.
#[derive(Clone, Copy)]
struct Hit {
    /// Optical depth of the plate top (as if the plate went on) and of the floor; 0 when the ray
    /// does not go down.
    plate_plane: f32,
    floor: f32,
    /// The plate top with the edge rounding, and whether the ray lands on the plate.
    plate: f32,
    on: bool,
    x: f32,
    y: f32,
}

/// `x` rounded down, or up with the chance of its fraction: `u` uniform in [0, 1).
fn dithered(x: f64, u: f64) -> usize {
    let f = x.floor();
    f as usize + usize::from(u < x - f)
}

/// The lesser of two values, without `f32::min`'s NaN handling (one instruction); a NaN
/// `a` yields `b`.
#[inline(always)]
fn min(a: f32, b: f32) -> f32 {
    if a < b { a } else { b }
}

/// The greater of two values, as [`min`].
#[inline(always)]
fn max(a: f32, b: f32) -> f32 {
    if a > b { a } else { b }
}

/// Whether two label runs of up to 32 pixels differ: compared as four words in registers (a
/// call to `memcmp` per run cost more than the comparison).
#[inline(always)]
fn differ(a: &[u8], b: &[u8]) -> bool {
    if let (Ok(a), Ok(b)) = (<&[u8; 32]>::try_from(a), <&[u8; 32]>::try_from(b)) {
        let word = |s: &[u8; 32], i: usize| u64::from_ne_bytes(s[i..i + 8].try_into().unwrap());
        (0..4).any(|k| word(a, 8 * k) != word(b, 8 * k))
    } else {
        a != b
    }
}

impl Frame {
    #[inline(always)]
    fn ray(&self, u: f32, v: f32) -> [f32; 3] {
        [
            self.r0[0] + u * self.ru[0] + v * self.rv[0],
            self.r0[1] + u * self.ru[1] + v * self.rv[1],
            self.r0[2] + u * self.ru[2] + v * self.rv[2],
        ]
    }

    #[inline(always)]
    fn hit(&self, d: [f32; 3]) -> Hit {
        self.hit_with::<true>(d)
    }

    /// Where ray `d` meets the plane of the plate's top: whether it goes down, its optical depth
    /// there (0 when it does not) and the point's X and Y.
    #[inline(always)]
    fn on_plane(&self, d: [f32; 3]) -> (bool, f32, f32, f32) {
        let down = d[2] < -1e-6;
        let zt = if down { -self.cz / d[2] } else { 0.0 };
        (down, zt, self.c[0] + d[0] * zt, self.c[1] + d[1] * zt)
    }

    /// Depths along a ray that meets the plane of the top at depth `zt`, `dx` past X₀: of the
    /// top (the bow below the plane taken, an edge's rounding not) and of the floor. On a flat
    /// plate (not `SHAPED`) the plane's depth and a multiple of it.
    #[inline(always)]
    fn depths<const SHAPED: bool>(&self, zt: f32, dx: f32) -> (f32, f32) {
        if SHAPED {
            let bow = self.q * dx * dx;
            (
                zt * (1.0 + bow * self.inv_cz),
                zt * (1.0 + (self.d0 + self.d1 * dx) * self.inv_cz),
            )
        } else {
            (zt, zt * (1.0 + self.d0 * self.inv_cz))
        }
    }

    /// [`Frame::hit`], for a flat plate with sharp edges when `SHAPED` is false (no bow or
    /// rounding to compute per pixel).
    #[inline(always)]
    fn hit_with<const SHAPED: bool>(&self, d: [f32; 3]) -> Hit {
        let (down, zt, tx, ty) = self.on_plane(d);
        let dx = tx - self.x0;
        let (plate_plane, floor) = self.depths::<SHAPED>(zt, dx);
        if !SHAPED {
            let inside = min(min(tx, self.length - tx), min(ty, self.width - ty));
            return Hit {
                plate_plane,
                plate: plate_plane,
                floor,
                on: (inside >= 0.0) & down,
                x: tx,
                y: ty,
            };
        }
        // The bowed top lies q·(X − X₀)² below the tangent plane: the ray meets it that much
        // lower, so further along (by the share of the camera's height it falls), and it is
        // there that it is on the plate or not.
        let bow = self.q * dx * dx;
        let reach = 1.0 + bow * self.inv_cz;
        let x = self.c[0] + (tx - self.c[0]) * reach;
        let y = self.c[1] + (ty - self.c[1]) * reach;
        let inside = min(min(x, self.length - x), min(y, self.width - y));
        // The rounded edge: the top falls by r − √(r² − (r − d)²) within r of the edge.
        let r = self.radius;
        let t = r - min(max(inside, 0.0), r);
        let drop = r - max(r * r - t * t, 0.0).sqrt();
        Hit {
            plate_plane,
            plate: zt * (1.0 + (drop + bow) * self.inv_cz),
            floor,
            on: (inside >= 0.0) & down,
            x,
            y,
        }
    }

    /// The plate's run along row `v` between columns `u0` and `u1` ([`RowRun`]), or `None`
    /// where the pixels to cast alone would be more than half the row: where a boundary runs so
    /// nearly along the row that the rounding could move it by many pixels (or, `SHAPED`, the
    /// bow could).
    ///
    /// A ray goes down and meets the plane of the plate's top within the plate where five
    /// functions of its column are positive ([`Frame::hit_with`]: the ray's fall, and each
    /// edge's side times the fall), each linear along a row, so each one's sign changes once at
    /// most. Evaluated in f64 from the f32 constants the row pass uses, they differ from the row
    /// pass's f32 results by far less than the tolerance allowed each: a place on the plate off
    /// by 100 µm, where f32 is off by a micrometre or so at the distances a plate's edge can be
    /// seen at. A pixel further than that from every boundary has the sign the f64 functions
    /// give it. A bowed plate is met further along the ray than its plane (by the share of the
    /// camera's height the bow falls) and a rounded edge falls within its radius of the edge:
    /// both widen the tolerance, by a bound of the bow's shift along the row and the radius.
    fn row_run<const SHAPED: bool>(&self, v: f32, u0: f32, u1: f32) -> Option<RowRun> {
        let (v, u0, u1) = (v as f64, u0 as f64, u1 as f64);
        let c = |x: f32| x as f64;
        let a: [f64; 3] = std::array::from_fn(|i| c(self.r0[i]) + v * c(self.rv[i]));
        let b: [f64; 3] = self.ru.map(c);
        let (cz, cx, cy) = (c(self.cz), c(self.c[0]), c(self.c[1]));
        let (l, w) = (c(self.length), c(self.width));
        let shape = if SHAPED {
            // The hits on the plane at the row's ends: between them the distance from the
            // camera and (X − X₀)² are convex along the row's line, so at most their values
            // at the ends; the bow moves a hit by distance · bow / height.
            let at = |u: f64| {
                let d2 = a[2] + b[2] * u;
                let z = -cz / d2;
                let (x, y) = (cx + (a[0] + b[0] * u) * z, cy + (a[1] + b[1] * u) * z);
                (d2 < -1e-6).then_some(((x - cx).hypot(y - cy), (x - c(self.x0)).powi(2)))
            };
            let ((r0, x0), (r1, x1)) = (at(u0)?, at(u1)?);
            let shift = r0.max(r1) * c(self.q).abs() * x0.max(x1) / cz;
            c(self.radius) + 1.5 * shift
        } else {
            0.0
        };
        // A coordinate on the plate is off by ε only where (side)·fall is off by ε·|fall|.
        let fall = (a[2] + b[2] * u0).abs().max((a[2] + b[2] * u1).abs());
        let eps = (1e-4 + shape) * fall;
        // (p, q, tolerance): p + q·u > 0 for the ray to go down and land on the plate.
        let lines = [
            (-a[2] - 1e-6, -b[2], 1e-5),
            (cz * a[0] - cx * a[2], cz * b[0] - cx * b[2], eps),
            (
                (cx - l) * a[2] - cz * a[0],
                (cx - l) * b[2] - cz * b[0],
                eps,
            ),
            (cz * a[1] - cy * a[2], cz * b[1] - cy * b[2], eps),
            (
                (cy - w) * a[2] - cz * a[1],
                (cy - w) * b[2] - cz * b[1],
                eps,
            ),
        ];
        let (mut lo, mut hi, mut cast) = (f64::NEG_INFINITY, f64::INFINITY, 0.0);
        let mut run = RowRun {
            lo: 0.0,
            hi: 0.0,
            zones: [(0.0, 0.0); 5],
            n: 0,
        };
        for (p, q, tol) in lines {
            // The two ends of the row bound where the function can be within its tolerance.
            let (e0, e1) = (p + q * u0, p + q * u1);
            if e0.min(e1) > tol {
                continue;
            }
            if e0.max(e1) < -tol {
                lo = f64::INFINITY;
                continue;
            }
            let at = -p / q;
            // Two pixels more than the tolerance, for margin.
            let half = tol / q.abs() + 2.0;
            if half.is_nan() {
                return None;
            }
            // Pixels to cast alone, of the row's: past half of it, casting all is cheaper.
            cast += ((at + half).min(u1) - (at - half).max(u0)).max(0.0);
            if cast > 0.5 * (u1 - u0) + 8.0 {
                return None;
            }
            run.zones[run.n] = (at - half, at + half);
            run.n += 1;
            if q > 0.0 {
                lo = lo.max(at);
            } else {
                hi = hi.min(at);
            }
        }
        (run.lo, run.hi) = if lo <= hi {
            (lo as f32, hi as f32)
        } else {
            (f32::INFINITY, f32::NEG_INFINITY)
        };
        Some(run)
    }

    /// Cosine of the ray's incidence on the plate (the profile's dropout and reflections
    /// depend on it; asked a few times a row, not per pixel).
    fn cos_incidence(&self, d: [f32; 3]) -> f64 {
        let [x, y, z] = d.map(f64::from);
        (-z / (x * x + y * y + z * z).sqrt()).clamp(0.0, 1.0)
    }

    /// The reported value for exact depth `z` with errors `c` (correlated) and `n` (white), in
    /// steps of [`FIELD_UNIT`], at column `u`: 0 when dropped out (not `kept`), out of range or
    /// in the image's left band.
    #[inline(always)]
    fn quantise(&self, z: f32, c: f32, n: f32, u: f32, kept: bool) -> u16 {
        let zn = z + (self.a * c + self.b * n) * self.sigma_k * z * z;
        let keep = kept & (z > 0.0) & (zn > 0.0) & (zn <= self.max) & (u * zn >= self.left_band);
        let q = if keep {
            min(zn * self.inv_scale + 0.5, 65535.0)
        } else {
            0.0
        };
        // SAFETY: a kept `zn` is positive and finite, so `q` is within [0, 65535]: exactly
        // representable in an i32. The unchecked conversion is what lets the row loop
        // vectorise (the checked `as` does not).
        unsafe { q.to_int_unchecked::<i32>() as u16 }
    }
}

/// A row's inputs besides the frame's constants.
struct Row<'a> {
    v: f32,
    cols: &'a [f32],
    /// The columns of the row's blocks of four (the hole mask's look-ups), from the first.
    blocks: &'a [f32],
    bits: &'a [u16],
    /// The correlated field's row, in steps of [`FIELD_UNIT`].
    corr: &'a [i16],
    white: &'a [i16],
    /// Dropout probability along the row: c0 + c1·u + c2·u².
    dropout: [f32; 3],
}

/// The row pass's two loops: geometry (label, hit, exact depth), then error, dropout and
/// quantisation. Written once and compiled twice, for any x86-64 and for AVX2 (twice the
/// lanes), chosen when the row is rendered. Returns the row's run of plate pixels.
#[inline(always)]
fn row_kernel(
    f: &Frame,
    r: &Row<'_>,
    label: &mut [u8],
    cells: &mut [u32],
    zs: &mut [f32],
    out: &mut [u16],
) -> Pass {
    let w = r.cols.len();
    let (cols, bits, corr, white) = (&r.cols[..w], &r.bits[..w], &r.corr[..w], &r.white[..w]);
    let (label, cells, zs) = (&mut label[..w], &mut cells[..w], &mut zs[..w]);
    let out = &mut out[..w];
    let shaped = f.radius > 0.0 || f.q != 0.0;
    let pass = if shaped {
        geometry_row::<true>(f, r.v, cols, label, zs)
    } else {
        geometry_row::<false>(f, r.v, cols, label, zs)
    };
    let plate = pass.plate.clone();
    if f.holes {
        // Only the blocks where the row meets the plate are looked up.
        let blocks = plate.start / 4..plate.end.div_ceil(4);
        let (blocks, cells) = (&r.blocks[blocks.clone()], &mut cells[blocks]);
        if shaped {
            hole_cells::<true>(f, r.v, blocks, cells);
        } else {
            hole_cells::<false>(f, r.v, blocks, cells);
        }
    }
    // The uniforms are in steps of 2⁻¹⁶: the dropout's probability is scaled to them (by a
    // power of two, so exactly) rather than each uniform to [0, 1).
    let [c0, c1, c2] = r.dropout.map(|c| c * 65536.0);
    for u in 0..w {
        let uf = cols[u];
        let kept = bits[u] as f32 >= c0 + uf * (c1 + uf * c2);
        out[u] = f.quantise(zs[u], corr[u] as f32, white[u] as f32, uf, kept);
    }
    pass
}

/// [`row_kernel`] for CPUs with AVX2.
///
/// # Safety
/// The CPU must support AVX2.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn row_avx2(
    f: &Frame,
    r: &Row<'_>,
    label: &mut [u8],
    cells: &mut [u32],
    zs: &mut [f32],
    out: &mut [u16],
) -> Pass {
    row_kernel(f, r, label, cells, zs, out)
}

/// The geometry of one row: label, hit and exact depth of every pixel, from the row's run where
/// it has one ([`Frame::row_run`]), cast pixel by pixel where not. Returns the row's run of
/// plate pixels and where its labels can change.
#[inline(always)]
fn geometry_row<const SHAPED: bool>(
    f: &Frame,
    v: f32,
    cols: &[f32],
    label: &mut [u8],
    zs: &mut [f32],
) -> Pass {
    let w = cols.len();
    let (label, zs) = (&mut label[..w], &mut zs[..w]);
    let run = match (cols.first(), cols.last()) {
        (Some(&a), Some(&b)) => f.row_run::<SHAPED>(v, a, b),
        _ => None,
    };
    let Some(run) = run else {
        cast_row::<SHAPED>(f, v, cols, 0..w, label, zs);
        let plate = plate_run(label);
        // Every change is between the run's ends, or at them.
        let mut changes = Changes::default();
        if !plate.is_empty() {
            changes.add(plate.start.saturating_sub(1), plate.end);
        }
        return Pass { plate, changes };
    };
    // Where the run says whether a pixel is on the plate, that is all its depth needs: on a
    // flat plate the depth to the plane of the top or a multiple of it; on a bowed one that
    // with the bow below the point, the rounding being out of the run.
    let (lo, hi) = (run.lo, run.hi);
    for u in 0..w {
        let uf = cols[u];
        let on = (uf >= lo) & (uf <= hi);
        let (_, zt, tx, _) = f.on_plane(f.ray(uf, v));
        let (top, floor) = f.depths::<SHAPED>(zt, tx - f.x0);
        zs[u] = if on { top } else { floor };
        label[u] = on as u8;
    }
    let first = cols[0] as f64;
    // Beside a pixel cast alone, the labels are the run's, which change only about its ends:
    // within a zone, or from a zone's pixel to the next.
    let mut changes = Changes::default();
    for &(a, b) in &run.zones[..run.n] {
        let a = (a - first).ceil().max(0.0) as usize;
        let b = ((b - first).floor() + 1.0).clamp(0.0, w as f64) as usize;
        cast_row::<SHAPED>(f, v, cols, a.min(b)..b, label, zs);
        if a < b {
            changes.add(a.saturating_sub(1), b);
        }
    }
    Pass {
        plate: plate_run(label),
        changes,
    }
}

/// What a row pass tells the passes after it.
struct Pass {
    /// The row's run of plate pixels.
    plate: std::ops::Range<usize>,
    /// Where its labels can change.
    changes: Changes,
}

/// Where along a row its labels can change from one pixel to the next: `label[j] !=
/// label[j + 1]` only for `j` in these ranges, kept ascending and apart.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Changes {
    at: [(usize, usize); 6],
    n: usize,
}

impl Changes {
    /// Adds `a..b` (room for a row's five boundaries and its whole run).
    fn add(&mut self, a: usize, b: usize) {
        assert!(
            self.n < self.at.len(),
            "more ranges of changes than a row has"
        );
        self.at[self.n] = (a, b);
        self.n += 1;
        let at = &mut self.at[..self.n];
        at.sort_unstable();
        let mut k = 0;
        for i in 1..at.len() {
            if at[i].0 <= at[k].1 {
                at[k].1 = at[k].1.max(at[i].1);
            } else {
                k += 1;
                at[k] = at[i];
            }
        }
        self.n = k + 1;
    }

    fn ranges(&self) -> &[(usize, usize)] {
        &self.at[..self.n]
    }

    /// The same ranges `by` columns on.
    fn shifted(mut self, by: usize) -> Changes {
        for r in &mut self.at[..self.n] {
            *r = (r.0 + by, r.1 + by);
        }
        self
    }
}

/// Pixels `range` of a row (columns `cols`) cast one by one: label and exact depth.
#[inline(always)]
fn cast_row<const SHAPED: bool>(
    f: &Frame,
    v: f32,
    cols: &[f32],
    range: Range<usize>,
    label: &mut [u8],
    zs: &mut [f32],
) {
    for u in range {
        let hit = f.hit_with::<SHAPED>(f.ray(cols[u], v));
        zs[u] = if hit.on { hit.plate } else { hit.floor };
        label[u] = hit.on as u8;
    }
}

/// Where a row meets the plate: every pixel between `lo` and `hi` and none outside, except in
/// the `zones`, where a pixel is as near a boundary as the row pass's rounding (and a shaped
/// plate's bow and edge radius) could move it and has to be cast in full.
struct RowRun {
    lo: f32,
    hi: f32,
    zones: [(f64, f64); 5],
    n: usize,
}

/// The span of a row's labels from its first plate pixel to its last (empty, at the end, when
/// it has none). Found from both ends eight labels at a time: that costs less than keeping the
/// span as the row loop goes, which would take registers the loop needs.
#[inline(always)]
fn plate_run(label: &[u8]) -> std::ops::Range<usize> {
    let w = label.len();
    let word = |c: &[u8]| u64::from_le_bytes(c.try_into().expect("eight labels"));
    let head = label.chunks_exact(8);
    let rest = head.remainder();
    let first = head
        .enumerate()
        .find_map(|(i, c)| {
            let x = word(c);
            (x != 0).then(|| 8 * i + x.trailing_zeros() as usize / 8)
        })
        .or_else(|| {
            rest.iter()
                .position(|&l| l != FLOOR)
                .map(|k| w - rest.len() + k)
        });
    let Some(first) = first else {
        return w..w;
    };
    // From the end the chunks come first and the few labels left over are at the start.
    let tail = label.rchunks_exact(8);
    let rest = tail.remainder();
    let last = tail
        .enumerate()
        .find_map(|(i, c)| {
            let x = word(c);
            (x != 0).then(|| w - 8 * i - x.leading_zeros() as usize / 8)
        })
        .or_else(|| rest.iter().rposition(|&l| l != FLOOR).map(|k| k + 1))
        .unwrap_or(first + 1);
    first..last
}

/// Each block's cell of the hole mask (as the bit index the holes pass reads): that of the
/// hit of its first pixel, at column `blocks[i]`. A blob spans many pixels, so a look-up
/// serves four; computed apart from the rest of the geometry, at a quarter of the columns.
#[inline(always)]
fn hole_cells<const SHAPED: bool>(f: &Frame, v: f32, blocks: &[f32], cells: &mut [u32]) {
    let cells = &mut cells[..blocks.len()];
    let (ox, oy) = f.hole_offset;
    let m = HOLE_CELLS as i32 - 1;
    let inv = 1.0 / HOLE_CELL as f32;
    let cell = |x: f32| {
        let c = max(min(x * inv, 1e6), -1e6);
        // SAFETY: `c` is finite and within ±10⁶ (a NaN yields a bound): it fits an i32.
        unsafe { c.to_int_unchecked::<i32>() }
    };
    for (c, &u) in cells.iter_mut().zip(blocks) {
        let hit = f.hit_with::<SHAPED>(f.ray(u, v));
        // Wrapping arithmetic and a shift: the mask keeps the result in range, and an
        // overflow check (on in test builds) would keep this loop from vectorising.
        let (cx, cy) = (
            cell(hit.x).wrapping_add(ox) & m,
            cell(hit.y).wrapping_add(oy) & m,
        );
        *c = ((cy << HOLE_BITS) | cx) as u32;
    }
}

/// The row pass: geometry, error, dropout, quantisation and holes of the columns `span` of row
/// `v` into `out` and `label` (that row's, whole). `span` starts at a multiple of four. Returns
/// where the row's labels can change.
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn row(
    t: &Tables<'_>,
    f: &Frame,
    profile: &Profile,
    v: usize,
    span: Range<usize>,
    out: &mut [u16],
    label: &mut [u8],
    scratch: &mut Scratch,
) -> Changes {
    let w = t.cols.len();
    let (s0, n) = (span.start, span.len());
    let (on, ou) = t.offsets[v];
    let white = &t.normals[on as usize + s0..on as usize + span.end];
    let bits = &t.uniforms[ou as usize + s0..ou as usize + span.end];
    let corr: &[i16] = match t.field {
        Some(g) => {
            let r = ((f.field_y + v) & (FIELD_ROWS - 1)) * FIELD_WIDTH + f.field_x;
            &g[r + s0..r + span.end]
        }
        None => &t.no_field[..n],
    };
    let cols = &t.cols[span.clone()];
    let label = &mut label[span.clone()];
    let (cells, zs) = (&mut scratch.cells[..n], &mut scratch.zs[..n]);
    let out = &mut out[span.clone()];
    let vf = v as f32;
    // The dropout's grazing term varies slowly along a row: a quadratic through its values
    // at both ends and the middle stands for it.
    let end = (w - 1) as f32;
    let g = |u: f32| profile.dropout_at(f.cos_incidence(f.ray(u, vf))) as f32;
    let (g0, g1, g2) = (g(0.0), g(0.5 * end), g(end));
    let dropout = [
        g0,
        (4.0 * g1 - 3.0 * g0 - g2) / end.max(1.0),
        (2.0 * (g0 + g2) - 4.0 * g1) / (end * end).max(1.0),
    ];
    let row = Row {
        v: vf,
        cols,
        blocks: &t.blocks[s0 / 4..],
        bits,
        corr,
        white,
        dropout,
    };
    #[cfg(target_arch = "x86_64")]
    let pass = if std::arch::is_x86_feature_detected!("avx2") {
        // SAFETY: the CPU has just been found to have AVX2.
        unsafe { row_avx2(f, &row, label, cells, zs, out) }
    } else {
        row_kernel(f, &row, label, cells, zs, out)
    };
    #[cfg(not(target_arch = "x86_64"))]
    let pass = row_kernel(f, &row, label, cells, zs, out);
    let plate = pass.plate;
    if let Some(mask) = t.holes {
        // Blobs of the plate surface that return no depth, fixed to the plate (the row
        // loop gave each block of four where the row meets the plate its cell; the span
        // starts at a multiple of four).
        // A fixed size and a masked index, so that the look-up carries no bounds check.
        let mask: &[u8; HOLE_CELLS * HOLE_CELLS / 8] = mask[..HOLE_CELLS * HOLE_CELLS / 8]
            .try_into()
            .expect("a hole mask");
        let first = plate.start / 4;
        for (b, &c) in cells[first..plate.end.div_ceil(4)].iter().enumerate() {
            let c = c as usize & (HOLE_CELLS * HOLE_CELLS - 1);
            if mask[c >> 3] >> (c & 7) & 1 != 0 {
                let u = 4 * (first + b);
                in_hole(&mut out[u..plate.end.min(u + 4)], &label[u..]);
            }
        }
    }
    pass.changes.shifted(s0)
}

/// A block in a hole: its plate pixels have no depth. Out of the loop over the blocks, which
/// is then the look-up alone: a block is in a hole twice in a thousand.
#[cold]
#[inline(never)]
fn in_hole(out: &mut [u16], label: &[u8]) {
    for (o, &l) in out.iter_mut().zip(label) {
        if l == PLATE {
            *o = 0;
        }
    }
}

/// A reflection of something elsewhere: a confident, wrong depth, on pixels of row `v` (its
/// `out`) with one at grazing incidence.
fn specular_row(
    t: &Tables<'_>,
    f: &Frame,
    p: &Profile,
    v: usize,
    span: Range<usize>,
    out: &mut [u16],
) {
    let (w, vf) = (t.cols.len(), v as f32);
    for u in span {
        let o = &mut out[u];
        let cos = f.cos_incidence(f.ray(u as f32, vf));
        let i = (v * w + u) as u64;
        if *o > 0 && hashed(t.seed, i, SALT_SPECULAR) < p.specular_at(cos) {
            let scale = 0.6 + 1.9 * hashed(t.seed, i, SALT_SPECULAR + 1);
            *o = (*o as f64 * scale).min(u16::MAX as f64) as u16;
        }
    }
}

/// Along row `v` (its `out` and `label`, rendered over `span`, its labels changing only within
/// `changes`): where the plate ends, bleed it outward by the fattening (or, on the side the
/// right imager cannot see, leave a band with no depth), and mixed pixels.
#[allow(clippy::too_many_arguments)]
fn steps_along_row(
    t: &Tables<'_>,
    f: &Frame,
    p: &Profile,
    v: usize,
    span: Range<usize>,
    changes: &Changes,
    out: &mut [u16],
    label: &mut [u8],
) {
    let s = p.stereo;
    if s.fattening_px <= 0.0 && !s.occlusion && p.flying <= 0.0 {
        return;
    }
    let (w, fb) = (t.cols.len(), f.left_band);
    let (s0, s1) = (span.start, span.end);
    let mut found: [(usize, bool); 16] = [(0, false); 16];
    let mut n = 0;
    for &(a, b) in changes.ranges() {
        let (mut u, b) = (a.max(s0), b.min(s1.saturating_sub(1)));
        while u < b && n < found.len() {
            let end = (u + 32).min(b);
            if differ(&label[u..end], &label[u + 1..end + 1]) {
                for j in u..end {
                    if label[j] != label[j + 1] && n < found.len() {
                        found[n] = (j, label[j] == PLATE);
                        n += 1;
                    }
                }
            }
            u = end;
        }
    }
    let reach = t.reach_rows[v];
    let vf = v as f32;
    for &(j, plate_left) in &found[..n] {
        let (near, far, dir): (usize, isize, isize) = if plate_left {
            (j, j as isize + 1, 1)
        } else {
            (j + 1, j as isize, -1)
        };
        let hn = f.hit(f.ray(near as f32, vf));
        let hf = f.hit(f.ray(far as f32, vf));
        // This step's own draws, whatever else of the frame is rendered.
        let draw = |salt: u64| hashed(t.seed, (v * w + j) as u64, salt);
        if p.flying > 0.0 {
            for (k, (i, hit)) in [(near, hn), (far as usize, hf)].into_iter().enumerate() {
                let salt = SALT_FLYING + 2 * k as u64;
                if draw(salt) < p.flying {
                    let d = draw(salt + 1) as f32;
                    let z = hit.plate + (hit.floor - hit.plate) * d;
                    out[i] = t.repaint(f, i, v, z);
                }
            }
        }
        if !plate_left && s.occlusion && fb > 0.0 {
            // Left of a nearer surface the right imager sees the nearer one: no match over
            // the disparity difference, f·B·(1/Z_near − 1/Z_far) pixels.
            let band = (fb * (1.0 / hn.plate - 1.0 / hf.floor)).max(0.0) as f64;
            let band = dithered(band, draw(SALT_BAND)).min(MAX_BAND);
            for m in 0..band as isize {
                let i = far - m;
                if i < s0 as isize || label[i as usize] != FLOOR {
                    break;
                }
                out[i as usize] = 0;
            }
            continue;
        }
        let mut i = far;
        for _ in 0..reach {
            if i < s0 as isize || i as usize >= s1 || label[i as usize] != FLOOR {
                break;
            }
            let hit = f.hit(f.ray(i as f32, vf));
            out[i as usize] = t.repaint(f, i as usize, v, hit.plate_plane);
            label[i as usize] = PLATE;
            i += dir;
        }
    }
}

/// The steps between rows `v` and `v + 1` for each `v` of `pairs`, where both were rendered
/// (`label` holds the rows from `first`): the pixel on the floor's side and the way to bleed
/// into it (+1 down, the plate above; −1 up), in the rows' order then the columns'.
fn column_steps(
    label: &[u8],
    first: usize,
    spans: &[(u32, u32)],
    w: usize,
    pairs: Range<usize>,
    steps: &mut Vec<(u32, i8)>,
) {
    for v in pairs {
        let (a, b) = ((v - first) * w, (v + 1 - first) * w);
        let mut u = spans[v].0.max(spans[v + 1].0) as usize;
        let last = spans[v].1.min(spans[v + 1].1) as usize;
        while u < last {
            let end = (u + 32).min(last);
            if differ(&label[a + u..a + end], &label[b + u..b + end]) {
                for j in u..end {
                    let (up, down) = (label[a + j], label[b + j]);
                    if up != down {
                        if up == PLATE {
                            steps.push(((v + 1) as u32 * w as u32 + j as u32, 1));
                        } else {
                            steps.push((v as u32 * w as u32 + j as u32, -1));
                        }
                    }
                }
            }
            u = end;
        }
    }
}

/// Down each column: the same bleeding across the `steps` between rows (found on the rows'
/// result, so the two together bleed over a square window, as a matching window does), over
/// the rows' rendered `spans` with each column's reach.
fn bleed_down_columns(
    t: &Tables<'_>,
    f: &Frame,
    (spans, reach_cols): (&[(u32, u32)], &[usize]),
    steps: &[(u32, i8)],
    out: &mut [u16],
    label: &mut [u8],
) {
    let (w, h) = (t.cols.len(), spans.len());
    let rendered = |u: usize, v: isize| {
        v >= 0
            && (v as usize) < h
            && (spans[v as usize].0..spans[v as usize].1).contains(&(u as u32))
    };
    for &(start, dir) in steps {
        let (u, mut v) = (start as usize % w, (start as usize / w) as isize);
        for _ in 0..reach_cols[u] {
            if !rendered(u, v) || label[v as usize * w + u] != FLOOR {
                break;
            }
            let hit = f.hit(f.ray(u as f32, v as f32));
            out[v as usize * w + u] = t.repaint(f, u, v as usize, hit.plate_plane);
            label[v as usize * w + u] = PLATE;
            v += dir as isize;
        }
    }
}

/// Where each of `n` bands of rows ends (the last at the last row), each with about as many
/// pixels of `spans` to render: ascending, none empty unless there are fewer rows than bands.
fn bands(spans: &[(u32, u32)], n: usize, ends: &mut Vec<usize>) {
    ends.clear();
    let pixels = spans.iter().map(|&(a, b)| b.saturating_sub(a) as u64);
    ends.extend(planner_sdk::join::cuts(pixels, n));
}

/// Renders the bands ending at `ends` (the first starting at row `first`) into `out` and
/// `label`, halving them between the helper core and this one ([`planner_sdk::join`]).
fn in_bands<R>(
    rows: &R,
    ends: &[usize],
    first: usize,
    w: usize,
    out: &mut [u16],
    label: &mut [u8],
    scratch: &mut [Scratch],
) where
    R: Fn(usize, &mut [u16], &mut [u8], &mut Scratch) + Sync,
{
    if let [_] = ends {
        rows(first, out, label, &mut scratch[0]);
        return;
    }
    let half = ends.len() / 2;
    let split = ends[half - 1];
    let (o1, o2) = out.split_at_mut((split - first) * w);
    let (l1, l2) = label.split_at_mut((split - first) * w);
    let (s1, s2) = scratch.split_at_mut(half);
    planner_sdk::join::join(
        || in_bands(rows, &ends[..half], first, w, o1, l1, s1),
        || in_bands(rows, &ends[half..], split, w, o2, l2, s2),
    );
}

impl Renderer {
    /// A renderer whose noise is drawn from `seed`.
    pub fn new(seed: u64) -> Self {
        let mut rng = Rng::new(seed);
        let normals = (0..TABLE)
            .map(|_| {
                (rng.normal() as f32 / FIELD_UNIT)
                    .round()
                    .clamp(-32767.0, 32767.0) as i16
            })
            .collect();
        let uniforms = (0..TABLE).map(|_| rng.next_u64() as u16).collect();
        let hole_offset = (
            (rng.next_u64() % HOLE_CELLS as u64) as i32,
            (rng.next_u64() % HOLE_CELLS as u64) as i32,
        );
        Renderer {
            rng,
            cols: Vec::new(),
            blocks: Vec::new(),
            label: Vec::new(),
            scratch: vec![Scratch::default()],
            threads: 1,
            offsets: Vec::new(),
            steps: Vec::new(),
            spans: Vec::new(),
            wide: Vec::new(),
            ends: Vec::new(),
            seed: 0,
            reach_rows: Vec::new(),
            reach_cols: Vec::new(),
            normals,
            uniforms,
            field: None,
            no_field: Vec::new(),
            holes: None,
            hole_offset,
        }
    }

    /// The same renderer with its row pass in `n` bands (1, the default: on the calling thread
    /// only), shared between the calling thread and the helper core. The frames do not depend
    /// on it.
    pub fn with_threads(mut self, n: usize) -> Self {
        self.threads = n.max(1);
        self
    }

    fn fields(&mut self, p: &Profile) {
        let s = p.stereo;
        if s.white < 1.0 && self.field.as_ref().is_none_or(|f| f.0 != s.correlation_px) {
            self.field = Some((s.correlation_px, field::correlated(s.correlation_px)));
        }
        let hk = (s.hole_fraction, s.hole_size);
        if s.hole_fraction > 0.0 && self.holes.as_ref().is_none_or(|h| h.0 != hk) {
            self.holes = Some((hk, field::holes(s.hole_fraction, s.hole_size)));
        }
    }

    /// An integer whose mean is `x` (the fraction dithered), drawn in turn.
    fn dither(&mut self, x: f64) -> usize {
        dithered(x, self.rng.uniform())
    }

    /// `n` bleeding reaches, one a row (or column): the mean fattening plus its jitter, an
    /// AR(1) sequence correlated over the profile's correlation length, each dithered to whole
    /// pixels.
    fn reaches(&mut self, s: &crate::Stereo, n: usize, out: &mut Vec<usize>) {
        out.clear();
        let rho = (-1.0 / s.correlation_px.max(1e-3)).exp();
        let innovation = (1.0 - rho * rho).sqrt();
        let mut xi = self.rng.normal();
        for _ in 0..n {
            let k = (s.fattening_px + s.fattening_jitter_px * xi).max(0.0);
            let r = self.dither(k);
            out.push(r);
            if s.fattening_jitter_px > 0.0 {
                xi = rho * xi + innovation * self.rng.normal();
            }
        }
    }

    fn frame(&mut self, scene: &Scene, shot: &Shot, profile: &Profile) -> Frame {
        let k = &shot.intrinsics;
        // Rays turned from the optical frame into the crawler frame, then about the crawler's
        // heading into the plate frame (the plate's Z is up in both).
        let heading = Rotation3::from_axis_angle(&Vector3::z_axis(), shot.pose.heading);
        let rot = heading * shot.mount.optical_to_crawler();
        let r0 = rot * Vector3::new(-k.ppx / k.fx, -k.ppy / k.fy, 1.0);
        let ru = rot * Vector3::new(1.0 / k.fx, 0.0, 0.0);
        let rv = rot * Vector3::new(0.0, 1.0 / k.fy, 0.0);
        let c = shot.mount.position;
        let cp = shot.pose.to_plate(Point2::new(c.x, c.y));
        let f3 = |v: Vector3| [v.x as f32, v.y as f32, v.z as f32];
        // Bow along the length: the plate top 4·b·X(L − X)/L² above the straight line between
        // its ends, seen from the crawler's tangent plane at X₀ (the floor then tilts by the
        // slope there).
        let (l, x0) = (scene.length, shot.pose.x);
        let q = 4.0 * scene.bow / (l * l);
        let s = profile.stereo;
        let fb = (k.fx * BASELINE) as f32;
        let w = k.width as usize;
        Frame {
            c: [cp.x as f32, cp.y as f32],
            cz: c.z as f32,
            r0: f3(r0),
            ru: f3(ru),
            rv: f3(rv),
            length: scene.length as f32,
            width: scene.width as f32,
            q: q as f32,
            x0: x0 as f32,
            // A plate lies on its lowest points: its ends when bowed up, its middle when sagging.
            d0: (scene.thickness + q * x0 * (l - x0) - scene.bow.min(0.0)) as f32,
            d1: (q * (l - 2.0 * x0)) as f32,
            radius: scene.edge_radius as f32,
            inv_cz: (1.0 / c.z) as f32,
            sigma_k: (profile.subpixel / (k.fx * BASELINE)) as f32,
            a: if self.field.is_some() && s.white < 1.0 {
                (1.0 - s.white).max(0.0).sqrt() as f32 * FIELD_UNIT
            } else {
                0.0
            },
            b: s.white.clamp(0.0, 1.0).sqrt() as f32 * FIELD_UNIT,
            max: profile.max_range as f32,
            inv_scale: (1.0 / k.depth_scale) as f32,
            left_band: if s.occlusion { fb } else { 0.0 },
            holes: self.holes.is_some() && s.hole_fraction > 0.0,
            hole_offset: self.hole_offset,
            field_x: self.rng.next_u64() as usize % (FIELD_WIDTH - w.min(FIELD_WIDTH - 1)),
            field_y: self.rng.next_u64() as usize,
        }
    }

    /// Renders one frame into `out` (resized to width × height): Z16 values in depth units.
    pub fn render(&mut self, scene: &Scene, shot: &Shot, profile: &Profile, out: &mut Vec<u16>) {
        self.render_in(scene, shot, profile, None, out);
    }

    /// Renders the pixels `regions` holds (every pixel with `None`) into `out`, resized to
    /// width × height; the others keep what they held. Each pixel held is exactly what the
    /// whole frame would give it, and the renderer's draws do not depend on the regions, so
    /// the frames after are the same too: around the regions it renders the pixels the camera
    /// effects reach them from (a bleed's reach and the widest occlusion band along a row, the
    /// reach down a column), and what is drawn per pixel or per step is hashed from the frame's
    /// seed and the pixel rather than drawn in turn.
    pub fn render_in(
        &mut self,
        scene: &Scene,
        shot: &Shot,
        profile: &Profile,
        regions: Option<&Regions>,
        out: &mut Vec<u16>,
    ) {
        self.fields(profile);
        let k = shot.intrinsics;
        let (w, h) = (k.width as usize, k.height as usize);
        assert!(w < FIELD_WIDTH, "image rows of {w} pixels are too long");
        // Every pixel is written by its row pass: no clearing.
        out.resize(w * h, 0);
        self.label.resize(w * h, FLOOR);
        if self.cols.len() != w {
            self.cols = (0..w).map(|u| u as f32).collect();
            self.blocks = (0..w.div_ceil(4)).map(|b| (4 * b) as f32).collect();
            self.no_field.resize(w, 0);
        }
        let threads = self.threads.clamp(1, h.max(1));
        self.scratch.resize(threads, Scratch::default());
        for s in &mut self.scratch {
            s.cells.resize(w, 0);
            s.zs.resize(w, 0.0);
        }
        let f = self.frame(scene, shot, profile);
        self.offsets.clear();
        for _ in 0..h {
            let a = (self.rng.next_u64() % (TABLE - w) as u64) as u32;
            let b = (self.rng.next_u64() % (TABLE - w) as u64) as u32;
            self.offsets.push((a, b));
        }
        self.seed = self.rng.next_u64();
        let mut reach = std::mem::take(&mut self.reach_rows);
        self.reaches(&profile.stereo, h, &mut reach);
        self.reach_rows = reach;
        let mut reach = std::mem::take(&mut self.reach_cols);
        self.reaches(&profile.stereo, w, &mut reach);
        self.reach_cols = reach;
        self.spans(regions, w, h);
        let tables = Tables {
            cols: &self.cols,
            blocks: &self.blocks,
            offsets: &self.offsets,
            normals: &self.normals,
            uniforms: &self.uniforms,
            field: self.field.as_ref().map(|(_, g)| g.as_slice()),
            no_field: &self.no_field,
            holes: self
                .holes
                .as_ref()
                .filter(|_| f.holes)
                .map(|(_, m)| m.as_slice()),
            seed: self.seed,
            reach_rows: &self.reach_rows,
        };
        // Rows are independent: in bands of about as many pixels to render, on two cores.
        // Each pixel's draws are fixed by its row's offsets or hashed, so the
        // frame does not depend on the threads. A row's reflections and its steps along the
        // row are its own too, and are made with it.
        let (t, f_ref, spans) = (&tables, &f, &self.spans);
        let rows = move |first: usize, out: &mut [u16], label: &mut [u8], scratch: &mut Scratch| {
            for (j, (o, l)) in out.chunks_mut(w).zip(label.chunks_mut(w)).enumerate() {
                let (v, (a, b)) = (first + j, spans[first + j]);
                if a < b {
                    let span = a as usize..b as usize;
                    let changes = row(t, f_ref, profile, v, span.clone(), o, l, scratch);
                    if profile.specular > 0.0 {
                        specular_row(t, f_ref, profile, v, span.clone(), o);
                    }
                    steps_along_row(t, f_ref, profile, v, span, &changes, o, l);
                }
            }
            // The steps between this band's rows, now that they are done.
            scratch.steps.clear();
            if profile.stereo.fattening_px > 0.0 {
                let pairs = first..(first + label.len() / w).saturating_sub(1);
                column_steps(label, first, spans, w, pairs, &mut scratch.steps);
            }
        };
        let mut ends = std::mem::take(&mut self.ends);
        bands(spans, threads, &mut ends);
        in_bands(&rows, &ends, 0, w, out, &mut self.label, &mut self.scratch);
        // The steps between rows in the rows' order: each band's, and those across the
        // boundary after it.
        let mut steps = std::mem::take(&mut self.steps);
        steps.clear();
        if profile.stereo.fattening_px > 0.0 {
            // Room for the bands' steps as their own buffers have grown and a row of steps
            // across each boundary: a frame allocates only when the bands' buffers do.
            let room = self
                .scratch
                .iter()
                .map(|s| s.steps.capacity())
                .sum::<usize>();
            steps.reserve(room + (ends.len() - 1) * w);
            let mut last = 0;
            for (&end, scratch) in ends.iter().zip(&self.scratch) {
                steps.extend_from_slice(&scratch.steps);
                // An empty band has no boundary of its own.
                if end > last && end < h {
                    last = end;
                    let boundary = end - 1..end;
                    column_steps(&self.label, 0, &self.spans, w, boundary, &mut steps);
                }
            }
        }
        self.ends = ends;
        bleed_down_columns(
            &tables,
            &f,
            (&self.spans, &self.reach_cols),
            &steps,
            out,
            &mut self.label,
        );
        self.steps = steps;
    }

    /// The columns to render of each row: all of them, or those of `regions` widened by what
    /// reaches them. Along a row a pixel is reached from a step up to a bleed's reach or the
    /// widest occlusion band away, and that step's row from its own steps a reach further; down
    /// a column from a step a column's reach away. Spans start at a multiple of four (the holes'
    /// look-ups are).
    fn spans(&mut self, regions: Option<&Regions>, w: usize, h: usize) {
        self.spans.clear();
        let Some(r) = regions else {
            self.spans.resize(h, (0, w as u32));
            return;
        };
        let along = 2 * self.reach_rows.iter().copied().max().unwrap_or(0) + MAX_BAND + 1;
        let down = self.reach_cols.iter().copied().max().unwrap_or(0) + 1;
        let mut wide = std::mem::take(&mut self.wide);
        wide.clear();
        wide.extend((0..h).map(|v| {
            let s = r.span(v as u32);
            let (a, b) = (s.start as usize, (s.end as usize).min(w));
            if a < b {
                (a.saturating_sub(along), (b + along).min(w))
            } else {
                (w, 0)
            }
        }));
        for v in 0..h {
            let (mut a, mut b) = (w, 0);
            for &(x, y) in &wide[v.saturating_sub(down)..(v + down + 1).min(h)] {
                a = a.min(x);
                b = b.max(y);
            }
            self.spans.push(if a < b {
                ((a & !3) as u32, b as u32)
            } else {
                (0, 0)
            });
        }
        self.wide = wide;
    }

    /// Renders with no noise, dropout, bleeding or quantisation beyond the depth unit.
    pub fn render_exact(scene: &Scene, shot: &Shot, out: &mut Vec<u16>) {
        Renderer::new(0).render(scene, shot, &Profile::EXACT, out);
    }
}

#[cfg(test)]
mod tests {
    use super::{Changes, Renderer, bands, cast_row, geometry_row, plate_run};
    use crate::{Profile, Rng, Scene, Shot};
    use planner_sdk::{CameraMount, Intrinsics, Pose2, math::Point3};

    #[test]
    fn a_plate_s_rows_cast_from_its_run_are_the_rows_cast_pixel_by_pixel() {
        // Plates from a strip to a large one, flat, rounded, bowed up or sagging, seen from
        // anywhere about them in any heading, from looking at the horizon to straight down:
        // every row of the fast path is the row cast pixel by pixel, bit for bit, whole and in
        // parts, and every change of label lies where the pass says changes can be.
        let mut rng = Rng::new(17);
        let k = Intrinsics::D435_848X480;
        let cols: Vec<f32> = (0..k.width).map(|u| u as f32).collect();
        let n = k.width as usize;
        // Rows cast from their run, and rows, per shape (flat, rounded, bowed, both).
        let mut fast = [(0, 0); 4];
        for i in 0..160 {
            let shape = i % 4;
            let mut scene = Scene::flat(rng.range(0.3, 12.0), rng.range(0.2, 3.0), 0.006);
            if shape & 1 == 1 {
                scene.edge_radius = rng.range(0.0005, 0.006);
            }
            if shape & 2 == 2 {
                scene.bow = rng.range(-0.012, 0.012);
            }
            let shot = Shot {
                pose: Pose2 {
                    x: rng.range(-0.5, scene.length + 0.5),
                    y: rng.range(-0.5, scene.width + 0.5),
                    heading: rng.range(-3.2, 3.2),
                },
                mount: CameraMount {
                    position: Point3::new(rng.range(-0.2, 0.2), 0.0, rng.range(0.05, 1.2)),
                    yaw: rng.range(-0.4, 0.4),
                    pitch: rng.range(-0.1, 1.6),
                    roll: rng.range(-0.2, 0.2),
                },
                intrinsics: k,
            };
            let f = Renderer::new(1).frame(&scene, &shot, &Profile::EXACT);
            let shaped = shape != 0;
            for v in 0..k.height {
                let v = v as f32;
                let start = 4 * (rng.next_u64() % 200) as usize;
                let end = start + (rng.next_u64() % (n - start) as u64) as usize;
                for span in [0..n, start..end] {
                    let cols = &cols[span.clone()];
                    let m = cols.len();
                    let (mut la, mut za) = (vec![7u8; m], vec![-1f32; m]);
                    let (mut lb, mut zb) = (vec![7u8; m], vec![-1f32; m]);
                    let pass = if shaped {
                        cast_row::<true>(&f, v, cols, 0..m, &mut lb, &mut zb);
                        geometry_row::<true>(&f, v, cols, &mut la, &mut za)
                    } else {
                        cast_row::<false>(&f, v, cols, 0..m, &mut lb, &mut zb);
                        geometry_row::<false>(&f, v, cols, &mut la, &mut za)
                    };
                    let same = |u: usize| la[u] == lb[u] && za[u].to_bits() == zb[u].to_bits();
                    if let Some(u) = (0..m).find(|&u| !same(u)) {
                        panic!(
                            "shape {shape}, row {v}, columns {span:?}: pixel {u} is {} at {}, \
                             cast {} at {}",
                            la[u], za[u], lb[u], zb[u]
                        );
                    }
                    assert_eq!(pass.plate, plate_run(&lb));
                    for j in (0..m.saturating_sub(1)).filter(|&j| lb[j] != lb[j + 1]) {
                        assert!(
                            pass.changes
                                .ranges()
                                .iter()
                                .any(|r| (r.0..r.1).contains(&j)),
                            "row {v}, columns {span:?}: a change at {j} outside {:?}",
                            pass.changes
                        );
                    }
                    if let (Some(&a), Some(&b)) = (cols.first(), cols.last()) {
                        let run = if shaped {
                            f.row_run::<true>(v, a, b)
                        } else {
                            f.row_run::<false>(v, a, b)
                        };
                        fast[shape].0 += usize::from(run.is_some());
                        fast[shape].1 += 1;
                    }
                }
            }
        }
        // The fast path is the rule on a flat plate and common on shaped ones, and the test
        // saw it on each.
        let share = fast.map(|(f, n)| f as f64 / n as f64);
        assert!(share[0] > 0.95, "{fast:?}");
        assert!(share.iter().all(|&s| s > 0.5), "{fast:?}");
    }

    #[test]
    fn ranges_of_changes_stay_ascending_and_apart() {
        let mut c = Changes::default();
        for (a, b) in [(40, 45), (3, 8), (44, 50), (8, 9), (60, 61), (0, 1)] {
            c.add(a, b);
        }
        assert_eq!(c.ranges(), [(0, 1), (3, 9), (40, 50), (60, 61)]);
        assert_eq!(c.shifted(4).ranges(), [(4, 5), (7, 13), (44, 54), (64, 65)]);
    }

    #[test]
    fn the_plate_run_spans_the_first_plate_label_to_the_last() {
        // Every run and gap within rows of every length about the eight a word holds, with
        // labels off the run too (a row can have a floor pixel inside the plate).
        for w in 0..27 {
            for a in 0..=w {
                for b in a..=w {
                    let mut label = vec![0u8; w];
                    label[a..b].fill(1);
                    if b - a > 2 {
                        label[a + 1] = 0;
                    }
                    let on: Vec<usize> = (0..w).filter(|&u| label[u] == 1).collect();
                    let want = match (on.first(), on.last()) {
                        (Some(&f), Some(&l)) => f..l + 1,
                        _ => w..w,
                    };
                    assert_eq!(plate_run(&label), want, "{label:?}");
                }
            }
        }
    }

    #[test]
    fn bands_share_the_pixels_to_render_not_the_rows() {
        let mut ends = Vec::new();
        // The lower half of a frame rendered whole, the upper not at all.
        let spans: Vec<(u32, u32)> = (0..480)
            .map(|v| if v < 240 { (0, 0) } else { (0, 848) })
            .collect();
        bands(&spans, 2, &mut ends);
        assert_eq!(ends, [360, 480]);
        bands(&spans, 3, &mut ends);
        assert_eq!(ends, [320, 400, 480]);
        // Nothing to render, or fewer rows than bands: still ascending, the last at the end.
        bands(&[(0, 0); 4], 2, &mut ends);
        assert_eq!(ends, [1, 4]);
        bands(&[(0, 8)], 3, &mut ends);
        assert_eq!(ends, [1, 1]);
    }
}
