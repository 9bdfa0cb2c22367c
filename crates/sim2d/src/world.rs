//! The static world: obstacles as one parry compound shape with a BVH, and the geometric
//! queries the simulator needs (ray casts, distance to the nearest surface, inside tests).

use std::path::Path;
use std::sync::Arc;

use rapier2d::parry::math::{Pose, Vector};
use rapier2d::parry::query::{PointQuery, Ray, RayCast};
use rapier2d::parry::shape::{Ball, Compound, Segment, SharedShape};

use crate::error::SimError;
use crate::pose::Pose2;
use crate::world_file::{ShapeSpec, WorldFile};
use crate::worlds;

/// One surface of the world, in metres (double precision view of the geometry).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Surface {
    /// A wall segment from `a` to `b`.
    Segment {
        /// First end, metres.
        a: [f64; 2],
        /// Second end, metres.
        b: [f64; 2],
    },
    /// The outline of a disc.
    Circle {
        /// Centre, metres.
        center: [f64; 2],
        /// Radius, metres.
        radius: f64,
    },
}

impl Surface {
    /// Distance from `p` to this surface (segment or circle outline), metres.
    pub fn distance_to(&self, p: [f64; 2]) -> f64 {
        match *self {
            Surface::Segment { a, b } => {
                let e = [b[0] - a[0], b[1] - a[1]];
                let len2 = e[0] * e[0] + e[1] * e[1];
                let t = if len2 > 0.0 {
                    (((p[0] - a[0]) * e[0] + (p[1] - a[1]) * e[1]) / len2).clamp(0.0, 1.0)
                } else {
                    0.0
                };
                (p[0] - a[0] - t * e[0]).hypot(p[1] - a[1] - t * e[1])
            }
            Surface::Circle { center, radius } => {
                ((p[0] - center[0]).hypot(p[1] - center[1]) - radius).abs()
            }
        }
    }

    /// Distance along the unit vector `d` from `o` to this surface in double precision, when
    /// the intersection is well conditioned (`None` when parallel or tangent within 1e-12).
    fn ray_distance(&self, o: [f64; 2], d: [f64; 2]) -> Option<f64> {
        match *self {
            Surface::Segment { a, b } => {
                let e = [b[0] - a[0], b[1] - a[1]];
                let cross = |u: [f64; 2], v: [f64; 2]| u[0] * v[1] - u[1] * v[0];
                let denom = cross(d, e);
                if denom.abs() < 1e-12 {
                    return None;
                }
                let r = [a[0] - o[0], a[1] - o[1]];
                let t = cross(r, e) / denom;
                let u = cross(r, d) / denom;
                (t >= 0.0 && (0.0..=1.0).contains(&u)).then_some(t)
            }
            Surface::Circle { center, radius } => {
                let m = [o[0] - center[0], o[1] - center[1]];
                let b = m[0] * d[0] + m[1] * d[1];
                let c = m[0] * m[0] + m[1] * m[1] - radius * radius;
                let disc = b * b - c;
                if disc < 1e-12 {
                    return None;
                }
                let t = -b - disc.sqrt();
                (t >= 0.0).then_some(t)
            }
        }
    }
}

/// A surface as parry sees it; same order as the compound's parts (= BVH leaf ids).
#[derive(Clone, Debug)]
enum Part {
    Segment(Segment),
    Circle { center: Vector, ball: Ball },
}

/// A static 2D world: solid polygons, solid discs and zero-thickness segments.
///
/// All surfaces live in one [`Compound`] (shared with the rapier collider of the world), whose
/// BVH accelerates every query. Queries take `&self` and can run from many threads at once.
/// Geometry is stored by parry in single precision (about 2 µm at 20 m from the origin).
#[derive(Clone)]
pub struct World {
    name: String,
    source: String,
    spawn: Pose2,
    route: Option<Vec<[f64; 2]>>,
    surfaces: Vec<Surface>,
    parts: Vec<Part>,
    polygons: Vec<Vec<[f64; 2]>>,
    discs: Vec<([f64; 2], f64)>,
    compound: Arc<Compound>,
    bounds_min: [f64; 2],
    bounds_max: [f64; 2],
}

impl std::fmt::Debug for World {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("World")
            .field("name", &self.name)
            .field("surfaces", &self.surfaces.len())
            .field("bounds_min", &self.bounds_min)
            .field("bounds_max", &self.bounds_max)
            .finish()
    }
}

fn vector(p: [f64; 2]) -> Vector {
    Vector::new(p[0] as f32, p[1] as f32)
}

impl World {
    /// Builds a world from JSON text in the shared format (see [`crate::world_file`]).
    pub fn from_json(json: &str) -> Result<Self, SimError> {
        Self::from_file(WorldFile::parse(json)?)
    }

    /// Reads and builds a world from a JSON file.
    pub fn from_json_path(path: impl AsRef<Path>) -> Result<Self, SimError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::Io(format!("{}: {e}", path.display())))?;
        Self::from_json(&text)
    }

    /// One of the built-in worlds by name (see [`World::builtin_names`]).
    pub fn builtin(name: &str) -> Result<Self, SimError> {
        Self::from_json(Self::builtin_json(name)?)
    }

    /// The JSON text of the built-in world `name` (the crate's `worlds/<name>.json`).
    pub fn builtin_json(name: &str) -> Result<&'static str, SimError> {
        worlds::builtin_json(name).ok_or_else(|| {
            SimError::UnknownWorld(format!(
                "'{name}'; built-in worlds: {}",
                worlds::BUILTIN_NAMES.join(", ")
            ))
        })
    }

    /// Names of the built-in worlds.
    pub fn builtin_names() -> &'static [&'static str] {
        &worlds::BUILTIN_NAMES
    }

    /// Builds a world from a parsed, validated world file.
    pub fn from_file(file: WorldFile) -> Result<Self, SimError> {
        let mut surfaces = Vec::new();
        let mut polygons = Vec::new();
        let mut discs = Vec::new();
        let push_chain = |points: &[[f64; 2]], closed: bool, surfaces: &mut Vec<Surface>| {
            let n = points.len();
            let edges = if closed { n } else { n - 1 };
            for i in 0..edges {
                let (a, b) = (points[i], points[(i + 1) % n]);
                if a != b {
                    surfaces.push(Surface::Segment { a, b });
                }
            }
        };
        for shape in &file.shapes {
            match shape {
                ShapeSpec::Polygon { points, .. } => {
                    push_chain(points, true, &mut surfaces);
                    polygons.push(points.clone());
                }
                ShapeSpec::Segment { points, .. } => push_chain(points, false, &mut surfaces),
                ShapeSpec::Circle { center, radius, .. } => {
                    surfaces.push(Surface::Circle {
                        center: *center,
                        radius: *radius,
                    });
                    discs.push((*center, *radius));
                }
            }
        }
        if surfaces.is_empty() {
            return Err(SimError::InvalidWorld(format!(
                "world '{}' has no non-degenerate surface",
                file.name
            )));
        }
        let mut parts = Vec::with_capacity(surfaces.len());
        let mut shapes = Vec::with_capacity(surfaces.len());
        let mut bounds_min = [f64::INFINITY; 2];
        let mut bounds_max = [f64::NEG_INFINITY; 2];
        let mut grow = |p: [f64; 2], r: f64| {
            for k in 0..2 {
                bounds_min[k] = bounds_min[k].min(p[k] - r);
                bounds_max[k] = bounds_max[k].max(p[k] + r);
            }
        };
        for s in &surfaces {
            match *s {
                Surface::Segment { a, b } => {
                    grow(a, 0.0);
                    grow(b, 0.0);
                    let seg = Segment::new(vector(a), vector(b));
                    shapes.push((Pose::IDENTITY, SharedShape::new(seg)));
                    parts.push(Part::Segment(seg));
                }
                Surface::Circle { center, radius } => {
                    grow(center, radius);
                    let ball = Ball::new(radius as f32);
                    shapes.push((
                        Pose::from_translation(vector(center)),
                        SharedShape::new(ball),
                    ));
                    parts.push(Part::Circle {
                        center: vector(center),
                        ball,
                    });
                }
            }
        }
        let [sx, sy, syaw] = file.spawn;
        Ok(Self {
            name: file.name,
            source: file.source.to_string(),
            spawn: Pose2::new(sx, sy, syaw),
            route: file.route,
            surfaces,
            parts,
            polygons,
            discs,
            compound: Arc::new(Compound::new(shapes)),
            bounds_min,
            bounds_max,
        })
    }

    /// The world's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// The `source` attribution of the world file, as JSON text.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The spawn pose (metres, radians).
    pub fn spawn(&self) -> Pose2 {
        self.spawn
    }

    /// The world's exploration route, if its file has one (waypoints, metres).
    pub fn route(&self) -> Option<&[[f64; 2]]> {
        self.route.as_deref()
    }

    /// All surfaces (polygon edges, segments, circle outlines), metres.
    pub fn surfaces(&self) -> &[Surface] {
        &self.surfaces
    }

    /// Axis-aligned bounds of all surfaces: `(min, max)`, metres.
    pub fn bounds(&self) -> ([f64; 2], [f64; 2]) {
        (self.bounds_min, self.bounds_max)
    }

    /// The BVH over [`World::surfaces`] (leaf `i` is surface `i`).
    pub fn bvh(&self) -> &rapier2d::parry::partitioning::Bvh {
        self.compound.bvh()
    }

    /// The obstacles as one parry shape (a compound of segments and balls, with a BVH).
    pub fn shape(&self) -> SharedShape {
        SharedShape(self.compound.clone())
    }

    /// Distance (metres) from `origin` along the unit vector `direction` to the first surface,
    /// if there is one within `max_range` metres.
    ///
    /// The BVH search runs in parry's single precision; the distance to the surface it finds is
    /// then recomputed in double precision, so ranges are exact to about 1e-9 m even for long,
    /// grazing beams.
    #[inline]
    pub fn cast_ray(&self, origin: [f64; 2], direction: [f64; 2], max_range: f64) -> Option<f64> {
        let ray = Ray::new(vector(origin), vector(direction));
        let (leaf, toi) = self
            .compound
            .bvh()
            .cast_ray(&ray, max_range as f32, |leaf, best| {
                match &self.parts[leaf as usize] {
                    Part::Segment(segment) => segment.cast_local_ray(&ray, best, true),
                    Part::Circle { center, ball } => {
                        let local = Ray::new(ray.origin - *center, ray.dir);
                        ball.cast_local_ray(&local, best, true)
                    }
                }
            })?;
        let refined = self.surfaces[leaf as usize]
            .ray_distance(origin, direction)
            .unwrap_or(f64::from(toi));
        (refined <= max_range).then_some(refined)
    }

    /// [`World::distance_to_surface`] of every point, computed in parallel.
    pub fn distances_to_surface(&self, points: &[[f64; 2]]) -> Vec<f64> {
        use rayon::prelude::*;
        points
            .par_iter()
            .map(|p| self.distance_to_surface(*p))
            .collect()
    }

    /// Distance (metres) from `point` to the nearest surface (0 on a surface; points inside a
    /// solid get their distance to its boundary). The BVH search is single precision, the
    /// distance to the surface found double precision.
    pub fn distance_to_surface(&self, point: [f64; 2]) -> f64 {
        let p = vector(point);
        self.compound
            .bvh()
            .project_point(p, f32::MAX, |leaf, _| {
                Some(match &self.parts[leaf as usize] {
                    Part::Segment(segment) => segment.project_local_point(p, false),
                    Part::Circle { center, ball } => {
                        let mut projection = ball.project_local_point(p - *center, false);
                        projection.point += *center;
                        projection
                    }
                })
            })
            .map_or(f64::INFINITY, |(leaf, _)| {
                self.surfaces[leaf as usize].distance_to(point)
            })
    }

    /// Whether `point` lies inside a solid obstacle (a polygon or a disc). Segments have no
    /// inside.
    pub fn is_inside_solid(&self, point: [f64; 2]) -> bool {
        self.discs.iter().any(|(c, r)| {
            let (dx, dy) = (point[0] - c[0], point[1] - c[1]);
            dx * dx + dy * dy < r * r
        }) || self
            .polygons
            .iter()
            .any(|ring| point_in_polygon(point, ring))
    }

    /// Whether a disc of `radius` metres centred at `point` is free: not inside a solid and at
    /// least `radius` from every surface.
    pub fn is_disc_free(&self, point: [f64; 2], radius: f64) -> bool {
        !self.is_inside_solid(point) && self.distance_to_surface(point) >= radius
    }
}

/// Even–odd point-in-polygon test; `ring` is a closed ring without the repeated first vertex.
pub fn point_in_polygon(p: [f64; 2], ring: &[[f64; 2]]) -> bool {
    let mut inside = false;
    let n = ring.len();
    let mut j = n - 1;
    for i in 0..n {
        let (a, b) = (ring[i], ring[j]);
        if (a[1] > p[1]) != (b[1] > p[1]) {
            let x_cross = a[0] + (p[1] - a[1]) / (b[1] - a[1]) * (b[0] - a[0]);
            if p[0] < x_cross {
                inside = !inside;
            }
        }
        j = i;
    }
    inside
}

#[cfg(test)]
mod tests {
    use super::*;

    const SQUARE_ROOM: &str = r#"{"name": "room", "spawn": [0, 0, 0], "shapes": [
        {"kind": "polygon", "points": [[-2, -2], [2, -2], [2, 2], [-2, 2]]},
        {"kind": "circle", "center": [5, 0], "radius": 0.5},
        {"kind": "segment", "points": [[0, 3], [1, 3], [1, 4]]}]}"#;

    #[test]
    fn parses_and_queries_a_small_world() {
        let w = World::from_json(SQUARE_ROOM).unwrap();
        assert_eq!(w.surfaces().len(), 4 + 1 + 2);
        let d = w.cast_ray([-5.0, 0.0], [1.0, 0.0], 100.0).unwrap();
        assert!((d - 3.0).abs() < 1e-5);
        let d = w.cast_ray([3.0, 0.0], [1.0, 0.0], 100.0).unwrap();
        assert!((d - 1.5).abs() < 1e-5);
        assert!(w.cast_ray([3.0, 0.0], [1.0, 0.0], 1.0).is_none());
        assert!(w.is_inside_solid([0.0, 0.0]));
        assert!(w.is_inside_solid([5.1, 0.0]));
        assert!(!w.is_inside_solid([3.0, 0.0]));
        assert!((w.distance_to_surface([3.0, 0.0]) - 1.0).abs() < 1e-6);
        assert!((w.distance_to_surface([0.0, 0.0]) - 2.0).abs() < 1e-6);
        assert!((w.distance_to_surface([5.1, 0.0]) - 0.4).abs() < 1e-6);
        let (lo, hi) = w.bounds();
        assert_eq!(lo, [-2.0, -2.0]);
        assert_eq!(hi, [5.5, 4.0]);
    }

    #[test]
    fn rejects_bad_worlds() {
        assert!(World::from_json("{").is_err());
        let no_radius = r#"{"name": "x", "spawn": [0,0,0], "shapes": [
            {"kind": "circle", "center": [0, 0], "radius": -1}]}"#;
        assert!(matches!(
            World::from_json(no_radius),
            Err(SimError::InvalidWorld(_))
        ));
        assert!(matches!(
            World::builtin("nope"),
            Err(SimError::UnknownWorld(_))
        ));
    }
}
