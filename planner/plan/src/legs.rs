//! Scan lines become edge-following legs: for each line and each direction, where the crawler
//! drives, which edge it follows at what offset, how it stops, and why it might not be able to.
//!
//! The crawler only knows where it is from plate edges it can see ahead (Section III), so a leg
//! follows the nearer parallel edge within the localizer's reach; with none in reach it holds its
//! heading on odometry until the edge ahead comes into view, up to a limit. Every leg starts and
//! stops on the *ring*: the lines at one inset from each edge where the crawler has room to
//! pivot and can see the edge ahead to stop.

use crate::pattern::{Axis, Layout, ScanLine, Zone};
use crate::view::{AHEAD_HALF_WIDTH, EDGE_VIEW_MARGIN, View};
use planner_mission::model::Mission;
use planner_sdk::math::{Point2, Real, to_mm};
use planner_sdk::{EdgeSide, Guidance, LegKind, PlateEdge, StopCondition, Travel};
use serde::Serialize;

/// What the camera geometry allows on this mission, m.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Geometry {
    /// Largest offset of a followed edge on the crawler's left, m.
    pub reach_left: Real,
    /// Largest offset of a followed edge on the crawler's right, m.
    pub reach_right: Real,
    /// Distance to the edge ahead at which legs stop, m.
    pub stop_distance: Real,
    /// Inset of the ring on which legs start, end and transit, m.
    pub ring: Real,
    /// Least distance from any edge at which the crawler may pivot, m.
    pub pivot_room: Real,
    /// Furthest distance at which the edge ahead is seen, m.
    pub furthest_ahead: Real,
}

impl Geometry {
    /// Works out the geometry from the mission's crawler, camera, localizer and safety limits.
    pub fn of(m: &Mission) -> Geometry {
        // The localizer sees an edge only where the plate stands out of the floor's noise.
        let camera = m.crawler.camera.for_plate(m.plate.thickness);
        let view = View::needing(&camera, m.localization.min_edge_points());
        let c = m.safety.min_edge_clearance;
        let half_l = m.crawler.footprint_length / 2.0;
        let half_w = m.crawler.footprint_width / 2.0;
        let pivot_room = m.crawler.pivot_radius() + c;
        // An edge ahead never seen makes every stop impossible; a huge stop distance says so.
        let near = view.nearest_ahead().unwrap_or(Real::INFINITY);
        let stop_distance = near.max(half_l + c);
        let ring = stop_distance.max(pivot_room).max(half_w + c);
        let loc = &m.localization;
        let reach = |side| {
            loc.reach
                .unwrap_or_else(|| view.reach(loc.raster_start, loc.raster_length, side))
        };
        Geometry {
            reach_left: reach(EdgeSide::Left),
            reach_right: reach(EdgeSide::Right),
            stop_distance,
            ring,
            pivot_room,
            furthest_ahead: view.furthest_ahead(),
        }
    }

    /// The reach on `side`, m.
    pub fn reach(&self, side: EdgeSide) -> Real {
        match side {
            EdgeSide::Left => self.reach_left,
            EdgeSide::Right => self.reach_right,
        }
    }
}

/// Why a leg cannot be driven as planned.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "flag", rename_all = "kebab-case")]
pub enum Flag {
    /// No parallel edge within reach, and too long a stretch with no edge in view.
    OffsetBeyondReach {
        /// Distance to the nearer parallel edge, mm.
        offset_mm: Real,
        /// The localizer's reach on that side, mm.
        reach_mm: Real,
        /// Stretch that would be driven with no edge in view, mm.
        dead_reckoned_mm: Real,
        /// The mission's limit on that stretch, mm.
        max_dead_reckoning_mm: Real,
    },
    /// The footprint comes closer to an edge than the safety minimum.
    EdgeClearance {
        /// The edge.
        edge: PlateEdge,
        /// Footprint-to-edge distance, mm.
        clearance_mm: Real,
        /// The safety minimum, mm.
        min_mm: Real,
    },
    /// The line ends so close to a side edge that the crawler cannot stop and turn there: the
    /// edge-ahead raster runs off the plate, or the pivot would break the clearance.
    TooCloseToCorner {
        /// The side edge.
        edge: PlateEdge,
        /// Distance from the crawler origin to it, mm.
        distance_mm: Real,
        /// The distance needed, mm.
        needed_mm: Real,
    },
    /// Between the ring's stop points nothing of the line is left to scan.
    TooShort {
        /// The part of the line the crawler can cover, mm.
        covered_mm: Real,
    },
}

impl Flag {
    /// A sentence for people.
    pub fn message(&self) -> String {
        match self {
            Flag::OffsetBeyondReach {
                offset_mm,
                reach_mm,
                dead_reckoned_mm,
                max_dead_reckoning_mm,
            } => format!(
                "offset beyond reach: nearest parallel edge {offset_mm:.0} mm away, localizer reach {reach_mm:.0} mm; \
                 {dead_reckoned_mm:.0} mm would be driven blind (limit {max_dead_reckoning_mm:.0} mm)"
            ),
            Flag::EdgeClearance {
                edge,
                clearance_mm,
                min_mm,
            } => format!(
                "footprint {clearance_mm:.0} mm from the {edge} edge, less than the {min_mm:.0} mm safety minimum"
            ),
            Flag::TooCloseToCorner {
                edge,
                distance_mm,
                needed_mm,
            } => format!(
                "too close to a corner to stop and turn: {distance_mm:.0} mm from the {edge} edge, needs {needed_mm:.0} mm"
            ),
            Flag::TooShort { covered_mm } => {
                format!(
                    "too short: only {covered_mm:.0} mm of the line lies between the stop points"
                )
            }
        }
    }
}

/// One way of driving a line.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Variant {
    /// Direction of travel.
    pub travel: Travel,
    /// Cross position of the crawler origin, m.
    pub cross: Real,
    /// Along-track start of the crawler origin, m.
    pub start: Real,
    /// Along-track end of the crawler origin, m.
    pub end: Real,
    /// How the crawler localizes.
    pub guidance: Guidance,
    /// How it stops.
    pub stop: StopCondition,
    /// Along-track interval of the line the probe covers, m (empty when `from >= to`).
    pub covered: (Real, Real),
    /// Why it cannot be driven; empty when it can.
    pub flags: Vec<Flag>,
}

impl Variant {
    /// Plate-frame point for an along-track position on this variant's lane.
    pub fn point(&self, along: Real) -> Point2 {
        lane_point(self.travel, along, self.cross)
    }

    /// Where the crawler origin starts.
    pub fn entry(&self) -> Point2 {
        self.point(self.start)
    }

    /// Where it stops.
    pub fn exit(&self) -> Point2 {
        self.point(self.end)
    }

    /// True when nothing stops it.
    pub fn feasible(&self) -> bool {
        self.flags.is_empty()
    }

    /// Along-track crawler position at which the probe is over `probe_along`.
    pub fn crawler_at(&self, probe_along: Real, probe_x: Real) -> Real {
        probe_along - probe_x * direction(self.travel)
    }
}

/// A line to drive: a scan line, or a row of spot gauges no scan line passes.
#[derive(Debug, Clone, Serialize)]
pub struct Job {
    /// The line (for a gauge row, the row's line).
    pub line: ScanLine,
    /// Scan or gauge.
    pub kind: LegKind,
    /// Ids of the gauges measured on it.
    pub gauges: Vec<usize>,
    /// The directions worth considering: the feasible ones, or the least-flagged if none is.
    pub variants: Vec<Variant>,
}

/// +1 when travel increases the along-track coordinate, −1 otherwise.
pub fn direction(t: Travel) -> Real {
    match t {
        Travel::East | Travel::North => 1.0,
        Travel::West | Travel::South => -1.0,
    }
}

/// Plate-frame point of (along, cross) on a lane travelled in `t`.
pub fn lane_point(t: Travel, along: Real, cross: Real) -> Point2 {
    if t.along_x() {
        Point2::new(along, cross)
    } else {
        Point2::new(cross, along)
    }
}

/// +1 when the crawler's left points towards increasing cross coordinate.
fn left_sign(t: Travel) -> Real {
    match t {
        Travel::East | Travel::South => 1.0,
        Travel::West | Travel::North => -1.0,
    }
}

/// The edges at cross = 0 and cross = extent for travel `t`.
pub fn side_edges(t: Travel) -> (PlateEdge, PlateEdge) {
    if t.along_x() {
        (PlateEdge::South, PlateEdge::North)
    } else {
        (PlateEdge::West, PlateEdge::East)
    }
}

/// Plans one line in one direction.
pub fn variant(m: &Mission, g: &Geometry, line: &ScanLine, travel: Travel) -> Variant {
    let extent = m.plate.extent_along(travel);
    let across = m.plate.extent_across(travel);
    let cross = line.position - m.probe.y * left_sign(travel);
    let dir = direction(travel);
    let ring_lo = g.ring.min(extent / 2.0);
    let ring_hi = (extent - g.ring).max(extent / 2.0);
    let (start, end) = if dir > 0.0 {
        (ring_lo, ring_hi)
    } else {
        (ring_hi, ring_lo)
    };
    let probe_a = start.min(end) + m.probe.x * dir;
    let probe_b = start.max(end) + m.probe.x * dir;
    let covered = (probe_a.max(line.from), probe_b.min(line.to));
    let mut flags = Vec::new();
    let clear = m.safety.min_edge_clearance;
    let half_w = m.crawler.footprint_width / 2.0;
    let (lo_edge, hi_edge) = side_edges(travel);
    for (edge, distance) in [(lo_edge, cross), (hi_edge, across - cross)] {
        if distance - half_w < clear - 1e-9 {
            flags.push(Flag::EdgeClearance {
                edge,
                clearance_mm: to_mm(distance - half_w),
                min_mm: to_mm(clear),
            });
        }
    }
    for (edge, distance) in [(lo_edge, cross), (hi_edge, across - cross)] {
        let needed = (AHEAD_HALF_WIDTH + EDGE_VIEW_MARGIN).max(g.pivot_room);
        if distance < needed - 1e-9 && distance - half_w >= clear - 1e-9 {
            flags.push(Flag::TooCloseToCorner {
                edge,
                distance_mm: to_mm(distance),
                needed_mm: to_mm(needed),
            });
        }
    }
    if covered.1 - covered.0 <= 1e-9 {
        flags.push(Flag::TooShort {
            covered_mm: to_mm((covered.1 - covered.0).max(0.0)),
        });
    }
    let length = (end - start).abs();
    let (guidance, beyond) = guidance(m, g, travel, cross, length, g.ring.min(extent / 2.0));
    flags.extend(beyond);
    Variant {
        travel,
        cross,
        start,
        end,
        guidance,
        stop: StopCondition::EdgeAhead {
            edge: travel.edge_ahead(),
            distance: g.ring.min(extent / 2.0),
        },
        covered,
        flags,
    }
}

/// How to localize on a lane travelled in `travel` at `cross`, `length` long and starting
/// `behind` from the edge behind: follow the nearer parallel edge within reach, else the farther,
/// else hold heading on odometry until the edge ahead is in view, flagged when that stretch is
/// longer than the mission allows.
pub fn guidance(
    m: &Mission,
    g: &Geometry,
    travel: Travel,
    cross: Real,
    length: Real,
    behind: Real,
) -> (Guidance, Option<Flag>) {
    let camera = m.crawler.camera.for_plate(m.plate.thickness);
    let view = View::needing(&camera, m.localization.min_edge_points());
    let across = m.plate.extent_across(travel);
    let extent = m.plate.extent_along(travel);
    let (lo_edge, hi_edge) = side_edges(travel);
    let mut candidates = [(lo_edge, cross), (hi_edge, across - cross)];
    candidates.sort_by(|a, b| a.1.total_cmp(&b.1));
    let loc = &m.localization;
    let follow = candidates.iter().find_map(|&(edge, offset)| {
        let side = travel.side_of(edge)?;
        if offset > g.reach(side) {
            return None;
        }
        let raster_start = view
            .raster_start(loc.raster_start, loc.raster_length, side, offset)
            .unwrap_or(loc.raster_start);
        Some(Guidance::ParallelEdge {
            edge,
            side,
            offset,
            raster_start,
        })
    });
    if let Some(f) = follow {
        return (f, None);
    }
    // Distance to the edge ahead at the start, less what the camera sees of it.
    let dead_reckoned = (extent - behind - g.furthest_ahead).clamp(0.0, length);
    let flag = (dead_reckoned > loc.max_dead_reckoning).then(|| {
        let (edge, offset) = candidates[0];
        let side = travel.side_of(edge).unwrap_or(EdgeSide::Right);
        Flag::OffsetBeyondReach {
            offset_mm: to_mm(offset),
            reach_mm: to_mm(g.reach(side)),
            dead_reckoned_mm: to_mm(dead_reckoned),
            max_dead_reckoning_mm: to_mm(loc.max_dead_reckoning),
        }
    });
    (Guidance::Odometry { dead_reckoned }, flag)
}

/// Turns the layout into jobs: one per scan line, plus one per row of gauges that no scan line
/// passes. Gauges on a line (within a millimetre of its centre) are measured from it.
pub fn jobs(m: &Mission, g: &Geometry, layout: &Layout) -> Vec<Job> {
    let mut jobs: Vec<Job> = layout
        .lines
        .iter()
        .map(|line| Job {
            line: line.clone(),
            kind: LegKind::Scan,
            gauges: Vec::new(),
            variants: Vec::new(),
        })
        .collect();
    // Lines along X sorted by Y, then along Y sorted by X (LineBuilder::finish): search both.
    let split = layout.lines.partition_point(|l| l.axis == Axis::X);
    let on_line = |axis_lines: &[ScanLine], cross: Real, along: Real| -> Option<usize> {
        let i = axis_lines.partition_point(|l| l.position < cross - 1e-3);
        axis_lines[i..]
            .iter()
            .take_while(|l| l.position <= cross + 1e-3)
            .find(|l| along >= l.from - 1e-9 && along <= l.to + 1e-9)
            .map(|l| l.id)
    };
    let mut rows: Vec<(Real, Vec<usize>)> = Vec::new();
    for gauge in &layout.gauges {
        let hit = on_line(&layout.lines[..split], gauge.y, gauge.x)
            .or_else(|| on_line(&layout.lines[split..], gauge.x, gauge.y));
        match hit {
            Some(id) => jobs[id].gauges.push(gauge.id),
            None => match rows.last_mut() {
                // Gauges arrive row by row (sorted by Y), so a row is contiguous.
                Some((y, ids)) if (*y - gauge.y).abs() < 1e-9 => ids.push(gauge.id),
                _ => rows.push((gauge.y, vec![gauge.id])),
            },
        }
    }
    let half_probe = m.probe.footprint_width / 2.0;
    for (y, ids) in rows {
        jobs.push(Job {
            line: ScanLine {
                id: jobs.len(),
                axis: Axis::X,
                position: y,
                from: half_probe,
                to: m.plate.length - half_probe,
                zone: Zone::Body,
            },
            kind: LegKind::Gauge,
            gauges: ids,
            variants: Vec::new(),
        });
    }
    for job in &mut jobs {
        let (a, b) = match job.line.axis {
            Axis::X => (Travel::East, Travel::West),
            Axis::Y => (Travel::North, Travel::South),
        };
        let both = [variant(m, g, &job.line, a), variant(m, g, &job.line, b)];
        let fewest = both.iter().map(|v| v.flags.len()).min().unwrap_or(0);
        job.variants = both
            .into_iter()
            .filter(|v| v.flags.len() == fewest)
            .collect();
    }
    jobs
}
