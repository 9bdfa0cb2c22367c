//! The JSON world format shared by the project (`worlds/*.json`).
//!
//! ```json
//! {
//!   "name": "office_loop",
//!   "source": "free text or an object naming where the geometry comes from",
//!   "units": "metres",
//!   "spawn": [x, y, yaw],
//!   "shapes": [
//!     {"kind": "polygon", "name": "wall", "points": [[x, y], ...]},
//!     {"kind": "circle", "name": "pillar", "center": [x, y], "radius": r},
//!     {"kind": "segment", "name": "glass", "points": [[x, y], [x, y], ...]}
//!   ],
//!   "route": [[x, y], ...]
//! }
//! ```
//!
//! A `polygon` is a closed, solid ring (at least 3 points); a `circle` a solid disc; a `segment`
//! an open chain of zero-thickness walls (at least 2 points). `route` (optional, an extension of
//! the shared format) is the world's exploration route: waypoints in metres, driven in order from
//! `spawn`. Unknown keys are ignored; all coordinates are metres, `yaw` radians.

use serde::Deserialize;

use crate::error::SimError;

/// One shape of a world file.
#[derive(Clone, Debug, Deserialize)]
#[serde(tag = "kind", rename_all = "lowercase")]
pub enum ShapeSpec {
    /// A closed solid polygon; points in metres.
    Polygon {
        /// Optional label.
        #[serde(default)]
        name: Option<String>,
        /// Vertices, metres, in order (either orientation).
        points: Vec<[f64; 2]>,
    },
    /// A solid disc.
    Circle {
        /// Optional label.
        #[serde(default)]
        name: Option<String>,
        /// Centre, metres.
        center: [f64; 2],
        /// Radius, metres.
        radius: f64,
    },
    /// An open chain of line segments (zero thickness).
    Segment {
        /// Optional label.
        #[serde(default)]
        name: Option<String>,
        /// Chain vertices, metres.
        points: Vec<[f64; 2]>,
    },
}

/// A world file as parsed, before validation.
#[derive(Clone, Debug, Deserialize)]
pub struct WorldFile {
    /// World name.
    pub name: String,
    /// Attribution of the geometry (kept verbatim).
    #[serde(default)]
    pub source: serde_json::Value,
    /// Free-text description of the units and frame.
    #[serde(default)]
    pub units: Option<String>,
    /// Spawn pose `[x, y, yaw]` (metres, metres, radians).
    pub spawn: [f64; 3],
    /// Static obstacles.
    pub shapes: Vec<ShapeSpec>,
    /// Optional exploration route, waypoints in metres.
    #[serde(default)]
    pub route: Option<Vec<[f64; 2]>>,
}

/// How far from the origin a world's coordinates may reach, metres. The ray casts and
/// collisions run in 32-bit floats: at 10 km their resolution is about a millimetre.
pub const MAX_COORDINATE_M: f64 = 1e4;
const OUT_OF_RANGE: &str = "not finite or beyond ±10000 m (the simulator's 32-bit geometry)";

impl WorldFile {
    /// Parses a world from JSON text and validates its numbers (finite coordinates, enough
    /// points per shape, positive radii).
    pub fn parse(json: &str) -> Result<Self, SimError> {
        let file: WorldFile = serde_json::from_str(json)
            .map_err(|e| SimError::InvalidWorld(format!("world JSON: {e}")))?;
        file.validate()?;
        Ok(file)
    }

    fn validate(&self) -> Result<(), SimError> {
        let bad = |msg: String| {
            Err(SimError::InvalidWorld(format!(
                "world '{}': {msg}",
                self.name
            )))
        };
        // Within ±MAX_COORDINATE_M, which also rules out NaN and infinities.
        let finite2 =
            |p: &[f64; 2]| p[0].abs() <= MAX_COORDINATE_M && p[1].abs() <= MAX_COORDINATE_M;
        if !self.spawn.iter().all(|v| v.is_finite()) || !finite2(&[self.spawn[0], self.spawn[1]]) {
            return bad(format!(
                "spawn must be finite and within ±{MAX_COORDINATE_M} m, got {:?}",
                self.spawn
            ));
        }
        if self.shapes.is_empty() {
            return bad("has no shapes".into());
        }
        for (i, shape) in self.shapes.iter().enumerate() {
            match shape {
                ShapeSpec::Polygon { points, .. } => {
                    if points.len() < 3 {
                        return bad(format!("shape {i}: a polygon needs >= 3 points"));
                    }
                    if !points.iter().all(finite2) {
                        return bad(format!("shape {i}: a polygon point is {OUT_OF_RANGE}"));
                    }
                }
                ShapeSpec::Segment { points, .. } => {
                    if points.len() < 2 {
                        return bad(format!("shape {i}: a segment needs >= 2 points"));
                    }
                    if !points.iter().all(finite2) {
                        return bad(format!("shape {i}: a segment point is {OUT_OF_RANGE}"));
                    }
                }
                ShapeSpec::Circle { center, radius, .. } => {
                    if !(finite2(center) && *radius > 0.0 && *radius <= MAX_COORDINATE_M) {
                        return bad(format!(
                            "shape {i}: a circle needs a centre within ±{MAX_COORDINATE_M} m and \
                             a radius > 0 m and at most {MAX_COORDINATE_M} m"
                        ));
                    }
                }
            }
        }
        if let Some(route) = &self.route {
            if route.is_empty() {
                return bad(
                    "its 'route' is empty: give at least one waypoint, or no 'route'".into(),
                );
            }
            if !route.iter().all(finite2) {
                return bad(format!("a route waypoint is {OUT_OF_RANGE}"));
            }
        }
        Ok(())
    }
}
