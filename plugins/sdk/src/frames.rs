//! The plate frame's named edges, the side of the crawler an edge lies on, and travel directions.
//!
//! Plate frame (CONVENTIONS): origin at the corner where the mission starts, X along the length,
//! Y along the width, Z up. Edges are named by the side they lie on: `south` (Y = 0), `east`
//! (X = length), `north` (Y = width), `west` (X = 0).

use serde::{Deserialize, Serialize};
use std::fmt;

/// One of the four straight edges of a rectangular plate, named as in the plate frame.
#[derive(
    Debug,
    Clone,
    Copy,
    PartialEq,
    Eq,
    Hash,
    PartialOrd,
    Ord,
    Serialize,
    Deserialize,
    schemars::JsonSchema,
)]
#[serde(rename_all = "kebab-case")]
pub enum PlateEdge {
    /// The edge at Y = 0.
    South,
    /// The edge at X = length.
    East,
    /// The edge at Y = width.
    North,
    /// The edge at X = 0.
    West,
}

impl PlateEdge {
    /// All four edges, counter-clockwise from south.
    pub const ALL: [PlateEdge; 4] = [
        PlateEdge::South,
        PlateEdge::East,
        PlateEdge::North,
        PlateEdge::West,
    ];

    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            PlateEdge::South => "south",
            PlateEdge::East => "east",
            PlateEdge::North => "north",
            PlateEdge::West => "west",
        }
    }

    /// The edge on the other side of the plate.
    pub fn opposite(self) -> PlateEdge {
        match self {
            PlateEdge::South => PlateEdge::North,
            PlateEdge::North => PlateEdge::South,
            PlateEdge::East => PlateEdge::West,
            PlateEdge::West => PlateEdge::East,
        }
    }

    /// The direction of travel that drives straight at this edge.
    pub fn approached_by(self) -> Travel {
        match self {
            PlateEdge::South => Travel::South,
            PlateEdge::East => Travel::East,
            PlateEdge::North => Travel::North,
            PlateEdge::West => Travel::West,
        }
    }

    /// True for the edges that run along the plate's length (south and north).
    pub fn runs_along_x(self) -> bool {
        matches!(self, PlateEdge::South | PlateEdge::North)
    }
}

impl fmt::Display for PlateEdge {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// Which side of the crawler an edge lies on (CONVENTIONS: `right` is negative y).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum EdgeSide {
    /// The edge is on the crawler's left (positive y).
    Left,
    /// The edge is on the crawler's right (negative y).
    Right,
}

impl EdgeSide {
    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            EdgeSide::Left => "left",
            EdgeSide::Right => "right",
        }
    }

    /// +1 for left (positive y), -1 for right.
    pub fn sign(self) -> f64 {
        match self {
            EdgeSide::Left => 1.0,
            EdgeSide::Right => -1.0,
        }
    }
}

impl fmt::Display for EdgeSide {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A direction of travel along a plate axis, named by the edge it drives towards.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Travel {
    /// Towards +X.
    East,
    /// Towards +Y.
    North,
    /// Towards −X.
    West,
    /// Towards −Y.
    South,
}

impl Travel {
    /// The heading in the plate frame, radians counter-clockwise from +X.
    pub fn heading(self) -> f64 {
        use std::f64::consts::{FRAC_PI_2, PI};
        match self {
            Travel::East => 0.0,
            Travel::North => FRAC_PI_2,
            Travel::West => PI,
            Travel::South => -FRAC_PI_2,
        }
    }

    /// The edge this travel drives towards (the edge ahead).
    pub fn edge_ahead(self) -> PlateEdge {
        match self {
            Travel::East => PlateEdge::East,
            Travel::North => PlateEdge::North,
            Travel::West => PlateEdge::West,
            Travel::South => PlateEdge::South,
        }
    }

    /// The edge behind the crawler.
    pub fn edge_behind(self) -> PlateEdge {
        self.edge_ahead().opposite()
    }

    /// The reverse direction.
    pub fn reversed(self) -> Travel {
        self.edge_behind().approached_by()
    }

    /// True when travelling along X (east or west).
    pub fn along_x(self) -> bool {
        matches!(self, Travel::East | Travel::West)
    }

    /// The side of the crawler on which `edge` lies when travelling this way, or `None` if the
    /// edge is ahead or behind.
    pub fn side_of(self, edge: PlateEdge) -> Option<EdgeSide> {
        let left = match self {
            Travel::East => PlateEdge::North,
            Travel::North => PlateEdge::West,
            Travel::West => PlateEdge::South,
            Travel::South => PlateEdge::East,
        };
        if edge == left {
            Some(EdgeSide::Left)
        } else if edge == left.opposite() {
            Some(EdgeSide::Right)
        } else {
            None
        }
    }

    /// The name used in files and messages.
    pub fn name(self) -> &'static str {
        match self {
            Travel::East => "east",
            Travel::North => "north",
            Travel::West => "west",
            Travel::South => "south",
        }
    }
}

impl fmt::Display for Travel {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn east_travel_has_south_edge_on_the_right() {
        assert_eq!(
            Travel::East.side_of(PlateEdge::South),
            Some(EdgeSide::Right)
        );
        assert_eq!(Travel::East.side_of(PlateEdge::North), Some(EdgeSide::Left));
        assert_eq!(Travel::East.side_of(PlateEdge::East), None);
        assert_eq!(
            Travel::West.side_of(PlateEdge::North),
            Some(EdgeSide::Right)
        );
        assert_eq!(
            Travel::North.side_of(PlateEdge::East),
            Some(EdgeSide::Right)
        );
        assert_eq!(
            Travel::South.side_of(PlateEdge::West),
            Some(EdgeSide::Right)
        );
    }

    #[test]
    fn reversing_twice_is_identity() {
        for t in [Travel::East, Travel::North, Travel::West, Travel::South] {
            assert_eq!(t.reversed().reversed(), t);
            assert_ne!(t.reversed(), t);
            assert_eq!(t.edge_ahead().approached_by(), t);
        }
    }
}
