//! Capsule-against-wall contacts, with rapier's own contact generation but without its waste.
//!
//! rapier asks parry for a contact manifold between the capsule and every stomach triangle whose bounding
//! box meets the capsule's (loosened by a tenth of its extent): about 117 triangles per substep, each with
//! its normal constraints, manifold bookkeeping and a GJK run, although only the few within the capsule's
//! radius of its axis can touch it. That was two thirds of a control step (perf, issue 11).
//! [`WallContactDispatcher`] wraps parry's [`DefaultQueryDispatcher`] and replaces its trimesh-vs-shape
//! routine for the capsule: it keeps the BVH's candidates for a box around the capsule, measures each
//! candidate's exact distance to the capsule's axis, and hands only the triangles that can give the solver
//! a contact to parry's own capsule-triangle manifold (GJK + feature clipping, with the mesh's normal
//! constraints), so every contact the solver sees is still parry's.
//!
//! In reach means: the exact distance between the triangle and the capsule is below rapier's prediction
//! distance (the margin parry is given; fast motion is CCD's business, as in plain rapier). The
//! candidates are kept while the capsule stays inside their box, and each candidate's distance is
//! measured again only when the capsule's travel since could have brought it into reach. That test, and
//! the cheap bounds that settle most candidates after it, run on eight candidates at once ([`LaneGroup`]);
//! only the few they leave open are measured one by one.
//!
//! The manifolds keep the BVH's order: rapier runs one solver iteration per substep, so the order of the
//! contact constraints matters, and sorting them by triangle id moved the lawnmower's coverage at 60 s by
//! −2.6 points (20 episodes), where the BVH's order moves it by less than one.
//!
//! With `closest_points` ([`WallContacts::InReachClosestPoints`](crate::physics::WallContacts)), each manifold
//! starts from the exact closest points the reach test found instead of parry's GJK, which stops when its
//! distance bounds agree to 0.1 % and so leaves the contact normal loose where the distance barely changes
//! with it (a capsule across a triangle's edge: 4.2° off and 13 µm too far in
//! `closest_points_manifold_has_the_exact_distance_and_normal_where_gjk_stops_early`). It is not the default:
//! it changes the lawnmower's coverage by more than the 1 point the default world is held to (docs/RESULTS.md).
//!
//! What changes: a triangle that comes back into reach starts a fresh manifold, where parry would have
//! kept its GJK warm-start direction; and parry's GJK, whose tolerances are absolute, reports speculative
//! contacts up to ~0.2 mm beyond its margin on millimetre triangles, which the exact test leaves out. So
//! contacts differ from the plain rapier world in small ways, the trajectories of the two worlds are not
//! bit-equal; docs/RESULTS.md ("Speed") states how far the results differ.

use rapier3d::parry::bounding_volume::Aabb;
use wide::f32x8;
use rapier3d::parry::math::{Pose, Real, Vector};
use rapier3d::parry::bounding_volume::BoundingVolume;
use rapier3d::parry::query::details::{NormalConstraints, TypedWorkspaceData, WorkspaceData};
use rapier3d::parry::query::{
    ClosestPoints, Contact, ContactManifold, ContactManifoldsWorkspace, DefaultQueryDispatcher,
    NonlinearRigidMotion, PersistentQueryDispatcher, QueryDispatcher, ShapeCastHit, ShapeCastOptions,
    ShapeDistance, ShapeIntersection, Unsupported,
};
use rapier3d::parry::query::details::NormalConstraintsPair;
use rapier3d::parry::query::TrackedContact;
use rapier3d::parry::shape::{
    Capsule, PackedFeatureId, PolygonalFeature, PolygonalFeatureMap, Shape, Triangle, TriMesh, TrianglePseudoNormals,
};

/// Slack added to the contact margin before a pair is skipped: covers f32 rounding in the distance below
/// (coordinates ≤ 1 m, so rounding stays near 1e-7 m) with room to spare.
const SKIP_SLACK_M: Real = 1e-5;

/// How far (m) the box whose BVH candidates are kept extends beyond the capsule's reach: the candidates
/// are looked up again when the capsule has moved about this far. Measured (lawnmower): 1 mm beat 0.2,
/// 0.5, 2 and 4 mm (env-steps/s) while each candidate was tested on its own; with the candidates tested
/// eight at a time ([`LaneGroup`]) 2 mm beats 1 and 4 mm (criterion, issue 11). The size changes only how
/// often the look-up runs: the BVH gives any two triangles in one order, so the triangles in reach, and
/// their order, are the same.
const CANDIDATE_BOX_MARGIN_M: Real = 0.002;

/// The dispatcher's per-pair state: the kept BVH candidates and the triangles in reach.
#[derive(Clone, Default)]
struct WallWorkspace {
    /// The box (trimesh frame) whose triangles `candidates` holds; `None` before the first look-up.
    candidate_box: Option<Aabb>,
    /// The triangles whose bounding boxes meet `candidate_box`, in the BVH's order.
    candidates: Vec<Candidate>,
    /// The same candidates' cheap-test data and last bounds, [`LANES`] to a group.
    lanes: Vec<LaneGroup>,
    /// Every triangle of the mesh as a fresh candidate, indexed by id: built on the first look-up, so a
    /// look-up copies what it would otherwise recompute (a normal's square root per triangle). A pair's
    /// mesh never changes: a world inserts its one wall collider once.
    all_triangles: Option<std::sync::Arc<Vec<Candidate>>>,
    /// Every triangle's normal constraints (parry's pseudo-normals), indexed by id, built at the first
    /// substep: parry normalises four vectors each time it is asked (1.6 % of a control step, issue
    /// 11), for the same mesh every substep.
    all_normals: Option<std::sync::Arc<Vec<Option<TrianglePseudoNormals>>>>,
    /// The candidates within reach this substep (id, and the closest points in the mesh frame when the
    /// manifolds are built from them), in the same order.
    near: Vec<(u32, Option<Closest>)>,
    /// The capsule axis's end points at the previous substep (mesh frame).
    last_axis: Option<(Vector, Vector)>,
    /// An upper bound on how far any point of the axis has moved since the candidates were looked up, m:
    /// the sum over substeps of the larger end-point displacement (a point of the segment moves at most
    /// as far as the farther end).
    travel: Real,
}

impl WorkspaceData for WallWorkspace {
    fn as_typed_workspace_data(&self) -> TypedWorkspaceData<'_> {
        TypedWorkspaceData::Custom
    }
    fn clone_dyn(&self) -> Box<dyn WorkspaceData> {
        Box::new(self.clone())
    }
}

/// parry's default dispatcher, except that a capsule against a triangle mesh is tested only against the
/// triangles in reach (module docs).
#[derive(Clone, Copy, Debug, Default)]
pub struct WallContactDispatcher {
    /// Each manifold from the exact closest points the reach test found, where parry would run GJK to find
    /// them again ([`closest_points_manifold`]); parry's GJK otherwise.
    pub closest_points: bool,
}

/// cos 1°: how far the contact normal may turn before a manifold's points are computed again rather than
/// moved with the bodies (parry's `COS_1_DEGREES`, which its polygonal-feature manifolds use; crate-private
/// there).
const COS_1_DEGREE: Real = 0.999_847_7;

/// parry's polygonal-feature manifold (`contact_manifold_pfm_pfm`, parry3d 0.31.1) for a triangle and the
/// capsule's core segment, with GJK's closest points replaced by `closest` (mesh frame), the exact ones the
/// reach test computed: the same normal correction, feature clipping, extra closest-point contact, radius
/// offset and impulse transfer, in the same order. `pos12` is shape 2's pose in shape 1's frame; `flipped`
/// when shape 1 is the capsule (then shape 2 is the mesh's triangle). GJK stops within its tolerance of the
/// closest points; these are exact to f32 rounding, so the contacts differ from GJK's in the last bits.
#[allow(clippy::too_many_arguments)]
fn closest_points_manifold<ManifoldData, ContactData, S1, S2>(
    pos12: &Pose,
    pfm1: &S1,
    border_radius1: Real,
    normal_constraints1: Option<&dyn NormalConstraints>,
    pfm2: &S2,
    border_radius2: Real,
    normal_constraints2: Option<&dyn NormalConstraints>,
    closest: Closest,
    flipped: bool,
    prediction: Real,
    manifold: &mut ContactManifold<ManifoldData, ContactData>,
) where
    S1: PolygonalFeatureMap,
    S2: PolygonalFeatureMap,
    ContactData: Default + Copy,
{
    if manifold.try_update_contacts_eps(pos12, COS_1_DEGREE, 1.0e-6) {
        return;
    }
    let total_prediction = prediction + border_radius1 + border_radius2;
    // GJK's result, in shape 1's frame: p1 on shape 1, p2_1 on shape 2.
    let (p1, p2_1) = if flipped {
        (*pos12 * closest.on_segment, *pos12 * closest.on_triangle)
    } else {
        (closest.on_triangle, closest.on_segment)
    };
    let old_manifold_points = manifold.points.clone();
    manifold.clear();
    let gap = p2_1 - p1;
    if closest.distance <= 0.0 || gap == Vector::ZERO {
        // The cores intersect (GJK's `Intersection`): no contact, and no cached direction.
        manifold.local_n1 = Vector::ZERO;
    } else if closest.distance > total_prediction {
        // GJK's `NoIntersection`: the direction is kept as a cache.
        manifold.local_n1 = gap.normalize();
    } else {
        let dir = gap.normalize();
        let mut local_n1 = dir;
        let mut local_n2 = pos12.rotation.inverse() * -dir;
        let dist = gap.dot(local_n1);
        if !(normal_constraints1, normal_constraints2).project_local_normals(pos12, &mut local_n1, &mut local_n2) {
            // The contact got completely discarded by the normal correction (parry returns here too).
            return;
        }
        let mut feature1 = PolygonalFeature::default();
        let mut feature2 = PolygonalFeature::default();
        pfm1.local_support_feature_toward(local_n1, p1, &mut feature1);
        pfm2.local_support_feature_toward(local_n2, pos12.inverse_transform_point(p2_1), &mut feature2);
        PolygonalFeature::contacts(pos12, &pos12.inverse(), local_n1, local_n2, &feature1, &feature2, manifold, false);
        if local_n1 == dir {
            manifold.points.push(TrackedContact::new(
                p1,
                pos12.inverse_transform_point(p2_1),
                PackedFeatureId::UNKNOWN,
                PackedFeatureId::UNKNOWN,
                gap.dot(local_n1),
            ));
        }
        if normal_constraints1.is_some() || normal_constraints2.is_some() {
            // parry's guard against normal corrections that give far too deep points.
            manifold.points.retain(|pt| dist >= 0.0 || pt.dist >= 0.0 || pt.dist >= dist * 5.0);
        }
        if border_radius1 != 0.0 || border_radius2 != 0.0 {
            for contact in &mut manifold.points {
                contact.local_p1 += local_n1 * border_radius1;
                contact.local_p2 += local_n2 * border_radius2;
                contact.dist -= border_radius1 + border_radius2;
            }
        }
        manifold.local_n1 = local_n1;
        manifold.local_n2 = local_n2;
    }
    manifold.match_contacts(&old_manifold_points);
}

/// The distance between the segment `[a, b]` and the triangle, both in one frame (0 when the segment
/// pierces the triangle).
pub fn segment_triangle_distance(a: Vector, b: Vector, tri: &Triangle) -> Real {
    segment_triangle_closest(a, b, tri).distance
}

/// The closest points of a segment and a triangle, and their distance.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Closest {
    /// The distance between the two, m (0 when the segment pierces the triangle).
    pub distance: Real,
    /// The point of the segment nearest the triangle.
    pub on_segment: Vector,
    /// The point of the triangle nearest the segment.
    pub on_triangle: Vector,
}

/// The closest points of the segment `[a, b]` and the (solid) triangle, both in one frame: where the
/// segment pierces the triangle, else the nearest of its end points' projections and its closest points to
/// the triangle's edges (Ericson, Real-Time Collision Detection, 5.1.10). Where several pairs are equally
/// near (a segment parallel to the face), the first found.
pub fn segment_triangle_closest(a: Vector, b: Vector, tri: &Triangle) -> Closest {
    let n = (tri.b - tri.a).cross(tri.c - tri.a);
    let (da, db) = ((a - tri.a).dot(n), (b - tri.a).dot(n));
    if da * db <= 0.0 && da != db {
        // The segment meets the triangle's plane: at a point inside the triangle the distance is 0.
        let p = a + (b - a) * (da / (da - db));
        let inside = [(tri.a, tri.b), (tri.b, tri.c), (tri.c, tri.a)].iter().all(|(p0, p1)| (*p1 - *p0).cross(p - *p0).dot(n) >= 0.0);
        if inside {
            return Closest { distance: 0.0, on_segment: p, on_triangle: p };
        }
    }
    let at_a = point_triangle_closest(a, tri);
    let mut best = Closest { distance: (a - at_a).length(), on_segment: a, on_triangle: at_a };
    let at_b = point_triangle_closest(b, tri);
    let to_b = (b - at_b).length();
    if to_b < best.distance {
        best = Closest { distance: to_b, on_segment: b, on_triangle: at_b };
    }
    for (p, q) in [(tri.a, tri.b), (tri.b, tri.c), (tri.c, tri.a)] {
        let (on_segment, on_edge) = segment_segment_closest(a, b, p, q);
        let d = (on_segment - on_edge).length();
        if d < best.distance {
            best = Closest { distance: d, on_segment, on_triangle: on_edge };
        }
    }
    best
}

/// The point of the (solid) triangle nearest `p` (Ericson, Real-Time Collision Detection, 5.1.5); the same
/// as parry's point projection, without the feature bookkeeping this test does not need.
fn point_triangle_closest(p: Vector, tri: &Triangle) -> Vector {
    let (a, b, c) = (tri.a, tri.b, tri.c);
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return a;
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return b;
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return a + ab * (d1 / (d1 - d3));
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return c;
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return a + ac * (d2 / (d2 - d6));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
    }
    let denom = 1.0 / (va + vb + vc);
    a + ab * (vb * denom) + ac * (vc * denom)
}

/// The closest points of segments `[p1, q1]` and `[p2, q2]` (Ericson, Real-Time Collision Detection, 5.1.9).
///
/// Written here rather than taken from parry: parry's `closest_points_segment_segment_with_locations_nD`
/// treats segments as parallel when `|d1|²|d2|² − (d1·d2)²` is below f32's epsilon, an absolute bound
/// that every pair of millimetre segments in metres falls under (it then returns an endpoint, not the
/// closest point: 5.59 mm instead of 5.50 mm in `segment_triangle_distance_matches_hand_built_cases`).
fn segment_segment_closest(p1: Vector, q1: Vector, p2: Vector, q2: Vector) -> (Vector, Vector) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    let (s, t) = if a <= Real::MIN_POSITIVE && e <= Real::MIN_POSITIVE {
        (0.0, 0.0)
    } else if a <= Real::MIN_POSITIVE {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= Real::MIN_POSITIVE {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            // Relative test for parallel segments: any s is then as good as another.
            let mut s = if denom > 1e-6 * a * e { ((b * f - c * e) / denom).clamp(0.0, 1.0) } else { 0.0 };
            let mut t = (b * s + f) / e;
            if t < 0.0 {
                t = 0.0;
                s = (-c / a).clamp(0.0, 1.0);
            } else if t > 1.0 {
                t = 1.0;
                s = ((b - c) / a).clamp(0.0, 1.0);
            }
            (s, t)
        }
    };
    (p1 + d1 * s, p2 + d2 * t)
}

/// A BVH candidate with what the cheap tests need, computed once when the candidates are looked up.
#[derive(Clone, Copy)]
struct Candidate {
    id: u32,
    triangle: Triangle,
    /// The triangle's centroid, and the largest distance from it to a vertex.
    centre: Vector,
    reach: Real,
    /// Unit normal (zero for a degenerate triangle).
    normal: Vector,
}

impl Candidate {
    fn new(id: u32, triangle: Triangle) -> Candidate {
        let centre = (triangle.a + triangle.b + triangle.c) / 3.0;
        let reach = (triangle.a - centre).length().max((triangle.b - centre).length()).max((triangle.c - centre).length());
        let normal = (triangle.b - triangle.a).cross(triangle.c - triangle.a).normalize_or_zero();
        Candidate { id, triangle, centre, reach, normal }
    }

    /// A lower bound on the distance between the segment `[a, b]` (the capsule's axis, in the mesh
    /// frame) and the triangle, from two cheap tests; [`LaneGroup::cheap_bound`] computes it for eight.
    #[cfg(test)]
    fn cheap_bound(&self, a: Vector, b: Vector) -> Real {
        // Both ends on one side of the triangle's plane: at least the nearer end's height above it.
        let (da, db) = ((a - self.centre).dot(self.normal), (b - self.centre).dot(self.normal));
        let above_plane = if self.normal != Vector::ZERO && da * db > 0.0 { da.abs().min(db.abs()) } else { 0.0 };
        // The triangle lies within `reach` of its centroid.
        above_plane.max(point_segment_distance(self.centre, a, b) - self.reach)
    }

    /// Whether the triangle is within `margin` of the axis `[a, b]` once the cheap bounds have not ruled it
    /// out, and the new lower bound on their distance: `Some` when it is, with the closest points when
    /// `exact` asks for them. Without `exact` only the answer is wanted (the manifold is then parry's own),
    /// so a vertex within `margin` of the axis settles it, and the distance test stops at the first
    /// feature in reach.
    fn measure(&self, a: Vector, b: Vector, margin: Real, exact: bool) -> (Option<Option<Closest>>, Real) {
        if exact {
            let closest = segment_triangle_closest(a, b, &self.triangle);
            return ((closest.distance <= margin).then_some(Some(closest)), closest.distance);
        }
        let t = &self.triangle;
        let vertex_in_reach = [t.a, t.b, t.c].into_iter().any(|v| (v - point_segment_closest(v, a, b)).length() <= margin);
        match (!vertex_in_reach).then(|| segment_triangle_distance_beyond(a, b, t, margin)).flatten() {
            Some(distance) => (None, distance),
            // In reach now, so measured again next substep (0 is a lower bound).
            None => (Some(None), 0.0),
        }
    }
}

/// Candidates per [`LaneGroup`].
const LANES: usize = 8;

/// [`LANES`] candidates' cheap-test data and the lower bound each was last given, in the candidates'
/// order: the tests that settle most candidates each substep (the last bound less the travel since; then
/// the cheap bounds, [`Candidate::cheap_bound`]) run on eight at once with the same arithmetic as one at a
/// time (issue 11). The last group is padded with lanes whose bound never expires.
#[derive(Clone, Copy)]
struct LaneGroup {
    centre: [f32x8; 3],
    normal: [f32x8; 3],
    reach: f32x8,
    /// A lower bound on the triangle's distance to the capsule axis when it was last measured, and the
    /// axis's travel then: the distance now is at least `distance - (travel now - travel_at)`.
    distance: f32x8,
    travel_at: f32x8,
}

impl LaneGroup {
    /// The lanes of up to [`LANES`] candidates, none measured yet.
    fn new(candidates: &[Candidate]) -> LaneGroup {
        let lane = |f: fn(&Candidate) -> Real, pad: Real| f32x8::new(std::array::from_fn(|j| candidates.get(j).map_or(pad, f)));
        LaneGroup {
            centre: [lane(|c| c.centre.x, 0.0), lane(|c| c.centre.y, 0.0), lane(|c| c.centre.z, 0.0)],
            normal: [lane(|c| c.normal.x, 0.0), lane(|c| c.normal.y, 0.0), lane(|c| c.normal.z, 0.0)],
            reach: lane(|c| c.reach, 0.0),
            // A candidate is measured at its first substep (its bound is −∞ then); padding never is.
            distance: lane(|_| 0.0, Real::INFINITY),
            travel_at: lane(|_| Real::NEG_INFINITY, 0.0),
        }
    }

    /// For the axis `[a, b]` after `travel`: records the cheap bound of every lane whose last bound has
    /// expired and returns the lanes the cheap bound does not rule out either (a bit per lane), whose
    /// bounds the caller sets.
    fn settle(&mut self, a: Vector, b: Vector, margin: Real, travel: Real) -> u32 {
        let (margin, travel_now) = (f32x8::splat(margin), f32x8::splat(travel));
        let settled = (self.distance - (travel_now - self.travel_at)).simd_gt(margin);
        let bound = self.cheap_bound(a, b);
        let ruled_out = bound.simd_gt(margin);
        self.distance = (ruled_out & !settled).select(bound, self.distance);
        self.travel_at = settled.select(self.travel_at, travel_now);
        (!(settled | ruled_out)).to_bitmask()
    }

    /// [`Candidate::cheap_bound`] of the lanes, operation for operation.
    fn cheap_bound(&self, a: Vector, b: Vector) -> f32x8 {
        let dot = |u: [f32x8; 3], v: [f32x8; 3]| u[0] * v[0] + u[1] * v[1] + u[2] * v[2];
        let splat = |p: Vector| [f32x8::splat(p.x), f32x8::splat(p.y), f32x8::splat(p.z)];
        let minus = |u: [f32x8; 3], v: [f32x8; 3]| [u[0] - v[0], u[1] - v[1], u[2] - v[2]];
        let (da, db) = (dot(minus(splat(a), self.centre), self.normal), dot(minus(splat(b), self.centre), self.normal));
        // A zero normal gives da = db = 0, so the scalar test's `normal != 0` changes nothing here.
        let above_plane = (da * db).simd_gt(f32x8::ZERO).select(da.abs().min(db.abs()), f32x8::ZERO);
        // point_segment_distance(centre, a, b), with the segment's terms shared by the lanes.
        let ab = b - a;
        let len2 = ab.length_squared();
        let (a, ab) = (splat(a), splat(ab));
        let t = if len2 > 0.0 { (dot(minus(self.centre, a), ab) / f32x8::splat(len2)).max(f32x8::ZERO).min(f32x8::ONE) } else { f32x8::ZERO };
        let off = minus(self.centre, [a[0] + ab[0] * t, a[1] + ab[1] * t, a[2] + ab[2] * t]);
        above_plane.max(dot(off, off).sqrt() - self.reach)
    }
}

/// The distance between the segment `[a, b]` and the (solid) triangle when it is above `margin`, else
/// `None`: [`segment_triangle_closest`]'s distance to the bit (the same features, measured the same way,
/// and the square root of their least squared length is the least of their lengths), without its points,
/// with one square root instead of one per feature, and stopping at the first feature clearly in reach.
fn segment_triangle_distance_beyond(a: Vector, b: Vector, tri: &Triangle, margin: Real) -> Option<Real> {
    let n = (tri.b - tri.a).cross(tri.c - tri.a);
    let (da, db) = ((a - tri.a).dot(n), (b - tri.a).dot(n));
    if da * db <= 0.0 && da != db {
        let p = a + (b - a) * (da / (da - db));
        if [(tri.a, tri.b), (tri.b, tri.c), (tri.c, tri.a)].iter().all(|(p0, p1)| (*p1 - *p0).cross(p - *p0).dot(n) >= 0.0) {
            return None;
        }
    }
    // Below this squared length a feature is within `margin` whatever the rounding of its square root.
    let surely_within = margin * margin * (1.0 - 1e-5);
    let mut least = Real::INFINITY;
    let features = [a, b].into_iter().map(|p| (p, point_triangle_closest(p, tri)));
    let edges = [(tri.a, tri.b), (tri.b, tri.c), (tri.c, tri.a)].into_iter().map(|(p, q)| segment_segment_closest(a, b, p, q));
    for (on_segment, on_triangle) in features.chain(edges) {
        least = least.min((on_segment - on_triangle).length_squared());
        if least <= surely_within {
            return None;
        }
    }
    let distance = least.sqrt();
    (distance > margin).then_some(distance)
}

/// Distance from `p` to the segment `[a, b]`.
#[cfg(test)]
fn point_segment_distance(p: Vector, a: Vector, b: Vector) -> Real {
    (p - point_segment_closest(p, a, b)).length()
}

/// The point of the segment `[a, b]` nearest `p`.
fn point_segment_closest(p: Vector, a: Vector, b: Vector) -> Vector {
    let ab = b - a;
    let len2 = ab.length_squared();
    let t = if len2 > 0.0 { ((p - a).dot(ab) / len2).clamp(0.0, 1.0) } else { 0.0 };
    a + ab * t
}

/// Whether the capsule (`pos` = its pose in the triangle's frame) is out of reach of the triangle.
#[cfg(test)]
fn is_beyond_contact(tri: &Triangle, capsule: &Capsule, pos: &Pose, prediction: Real) -> bool {
    let (a, b) = (pos * capsule.segment.a, pos * capsule.segment.b);
    let (candidate, margin) = (Candidate::new(0, *tri), prediction + capsule.radius + SKIP_SLACK_M);
    candidate.cheap_bound(a, b) > margin || candidate.measure(a, b, margin, true).0.is_none()
}

impl QueryDispatcher for WallContactDispatcher {
    // Queries other than contact manifolds (CCD's shape casts among them) are parry's own.
    fn intersection_test(&self, pos12: &Pose, g1: &dyn Shape, g2: &dyn Shape) -> Result<ShapeIntersection, Unsupported> {
        DefaultQueryDispatcher.intersection_test(pos12, g1, g2)
    }

    fn distance(&self, pos12: &Pose, g1: &dyn Shape, g2: &dyn Shape) -> Result<ShapeDistance, Unsupported> {
        DefaultQueryDispatcher.distance(pos12, g1, g2)
    }

    fn contact(&self, pos12: &Pose, g1: &dyn Shape, g2: &dyn Shape, prediction: Real) -> Result<Option<Contact>, Unsupported> {
        DefaultQueryDispatcher.contact(pos12, g1, g2, prediction)
    }

    fn closest_points(&self, pos12: &Pose, g1: &dyn Shape, g2: &dyn Shape, max_dist: Real) -> Result<ClosestPoints, Unsupported> {
        DefaultQueryDispatcher.closest_points(pos12, g1, g2, max_dist)
    }

    fn cast_shapes(
        &self,
        pos12: &Pose,
        local_vel12: Vector,
        g1: &dyn Shape,
        g2: &dyn Shape,
        options: ShapeCastOptions,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        DefaultQueryDispatcher.cast_shapes(pos12, local_vel12, g1, g2, options)
    }

    fn cast_shapes_nonlinear(
        &self,
        motion1: &NonlinearRigidMotion,
        g1: &dyn Shape,
        motion2: &NonlinearRigidMotion,
        g2: &dyn Shape,
        start_time: Real,
        end_time: Real,
        stop_at_penetration: bool,
    ) -> Result<Option<ShapeCastHit>, Unsupported> {
        DefaultQueryDispatcher.cast_shapes_nonlinear(motion1, g1, motion2, g2, start_time, end_time, stop_at_penetration)
    }
}

impl WallContactDispatcher {
    /// The manifolds between the stomach mesh and the capsule (`pos` = the capsule's pose in the mesh's
    /// frame; `flipped` when the capsule is rapier's first collider), one per triangle in reach, in
    /// ascending triangle order, each kept from the previous substep when its triangle stays in reach.
    #[allow(clippy::too_many_arguments)]
    fn wall_manifolds<ManifoldData, ContactData>(
        &self,
        pos: &Pose,
        mesh: &TriMesh,
        capsule: &Capsule,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold<ManifoldData, ContactData>>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
        flipped: bool,
    ) where
        ManifoldData: Default + Clone + Send + Sync,
        ContactData: Default + Copy + Send + Sync,
    {
        if !workspace.as_ref().is_some_and(|w| w.0.downcast_ref::<WallWorkspace>().is_some()) {
            *workspace = Some(ContactManifoldsWorkspace(Box::new(WallWorkspace::default())));
        }
        let ws: &mut WallWorkspace = workspace.as_mut().and_then(|w| w.0.downcast_mut()).expect("just set");
        let capsule_box = capsule.compute_aabb(pos).loosened(prediction + SKIP_SLACK_M);
        if !ws.candidate_box.is_some_and(|b| b.contains(&capsule_box)) {
            let candidate_box = capsule_box.loosened(CANDIDATE_BOX_MARGIN_M);
            ws.candidates.clear();
            let all = ws.all_triangles.get_or_insert_with(|| {
                std::sync::Arc::new((0..mesh.num_triangles() as u32).map(|id| Candidate::new(id, mesh.triangle(id))).collect())
            });
            let ids = mesh.bvh().intersect_aabb(&candidate_box).filter(|&id| id < mesh.num_triangles() as u32);
            ws.candidates.extend(ids.map(|id| all[id as usize]));
            ws.lanes.clear();
            ws.lanes.extend(ws.candidates.chunks(LANES).map(LaneGroup::new));
            ws.candidate_box = Some(candidate_box);
            ws.travel = 0.0;
        }
        let (a, b) = (pos * capsule.segment.a, pos * capsule.segment.b);
        if let Some((last_a, last_b)) = ws.last_axis.replace((a, b)) {
            ws.travel += (a - last_a).length().max((b - last_b).length());
        }
        let margin = prediction + capsule.radius + SKIP_SLACK_M;
        let WallWorkspace { candidates, lanes, near, travel, all_normals, .. } = ws;
        let all_normals = all_normals.get_or_insert_with(|| {
            std::sync::Arc::new((0..mesh.num_triangles() as u32).map(|id| mesh.triangle_normal_constraints(id)).collect())
        });
        near.clear();
        for (g, group) in lanes.iter_mut().enumerate() {
            let mut open = group.settle(a, b, margin, *travel);
            while open != 0 {
                let j = open.trailing_zeros() as usize;
                open &= open - 1;
                let candidate = &candidates[g * LANES + j];
                let (in_reach, distance) = candidate.measure(a, b, margin, self.closest_points);
                group.distance.as_mut_array()[j] = distance;
                near.extend(in_reach.map(|closest| (candidate.id, closest)));
            }
        }

        let triangle_of = |m: &ContactManifold<ManifoldData, ContactData>| if flipped { m.subshape2 } else { m.subshape1 };
        let inverse = pos.inverse();
        // The manifolds are put in `near`'s order in place: the first `k` are done, and a triangle still in
        // reach takes its manifold from among the rest. Mostly the order is last substep's, so nothing moves
        // (a manifold is 160 bytes; moving each twice was 1.6 % of a control step, issue 11).
        for (k, &(id, closest)) in near.iter().enumerate() {
            match manifolds[k..].iter().position(|m| triangle_of(m) == id) {
                Some(0) => {}
                Some(j) => manifolds.swap(k, k + j),
                None => {
                    let fresh = if flipped { ContactManifold::with_data(0, id, ManifoldData::default()) } else { ContactManifold::with_data(id, 0, ManifoldData::default()) };
                    manifolds.push(fresh);
                    let last = manifolds.len() - 1;
                    manifolds.swap(k, last);
                }
            }
            let manifold = &mut manifolds[k];
            let triangle = mesh.triangle(id);
            let normals = all_normals[id as usize].as_ref().map(|n| n as &dyn NormalConstraints);
            if let Some(closest) = closest {
                // Only with `closest_points` does the reach test hand its closest points over.
                if flipped {
                    closest_points_manifold(&inverse, &capsule.segment, capsule.radius, None, &triangle, 0.0, normals, closest, true, prediction, manifold);
                } else {
                    closest_points_manifold(pos, &triangle, 0.0, normals, &capsule.segment, capsule.radius, None, closest, false, prediction, manifold);
                }
                continue;
            }
            // Unsupported cannot happen: parry handles every convex pair, and a capsule-triangle one is convex.
            let _ = if flipped {
                DefaultQueryDispatcher.contact_manifold_convex_convex(&inverse, capsule, &triangle, None, normals, prediction, manifold)
            } else {
                DefaultQueryDispatcher.contact_manifold_convex_convex(pos, &triangle, capsule, normals, None, prediction, manifold)
            };
        }
        // The triangles no longer in reach.
        manifolds.truncate(near.len());
    }
}

impl<ManifoldData, ContactData> PersistentQueryDispatcher<ManifoldData, ContactData> for WallContactDispatcher
where
    ManifoldData: Default + Clone + Send + Sync,
    ContactData: Default + Copy + Send + Sync,
{
    fn contact_manifolds(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        prediction: Real,
        manifolds: &mut Vec<ContactManifold<ManifoldData, ContactData>>,
        workspace: &mut Option<ContactManifoldsWorkspace>,
    ) -> Result<(), Unsupported> {
        match (g1.as_trimesh(), g2.as_capsule(), g1.as_capsule(), g2.as_trimesh()) {
            (Some(mesh), Some(capsule), _, _) => self.wall_manifolds(pos12, mesh, capsule, prediction, manifolds, workspace, false),
            (_, _, Some(capsule), Some(mesh)) => {
                self.wall_manifolds(&pos12.inverse(), mesh, capsule, prediction, manifolds, workspace, true)
            }
            _ => return DefaultQueryDispatcher.contact_manifolds(pos12, g1, g2, prediction, manifolds, workspace),
        }
        Ok(())
    }

    fn contact_manifold_convex_convex(
        &self,
        pos12: &Pose,
        g1: &dyn Shape,
        g2: &dyn Shape,
        normal_constraints1: Option<&dyn NormalConstraints>,
        normal_constraints2: Option<&dyn NormalConstraints>,
        prediction: Real,
        manifold: &mut ContactManifold<ManifoldData, ContactData>,
    ) -> Result<(), Unsupported> {
        DefaultQueryDispatcher.contact_manifold_convex_convex(
            pos12,
            g1,
            g2,
            normal_constraints1,
            normal_constraints2,
            prediction,
            manifold,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(x: f32, y: f32, z: f32) -> Vector {
        Vector::new(x, y, z)
    }

    #[test]
    fn segment_triangle_distance_matches_hand_built_cases() {
        let tri = Triangle::new(v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0));
        // Above the interior, parallel: the plane distance.
        assert!((segment_triangle_distance(v(0.1, 0.1, 0.5), v(0.2, 0.2, 0.5), &tri) - 0.5).abs() < 1e-6);
        // Piercing the interior.
        assert_eq!(segment_triangle_distance(v(0.2, 0.2, -1.0), v(0.2, 0.2, 1.0), &tri), 0.0);
        // Crossing the plane outside the triangle, nearest to the hypotenuse's midpoint... (1,1) is
        // √2/2 from the edge x + y = 1.
        let d = segment_triangle_distance(v(1.0, 1.0, -1.0), v(1.0, 1.0, 1.0), &tri);
        assert!((d - 0.5f32.sqrt()).abs() < 1e-6, "{d}");
        // Beside an edge, skew: closest between the segment and the edge y = 0.
        let d = segment_triangle_distance(v(0.5, -0.3, -1.0), v(0.5, -0.3, 1.0), &tri);
        assert!((d - 0.3).abs() < 1e-6, "{d}");
        // Millimetre scale, where parry's parallel test fails: 5.5 mm from the edge x = 0 at y = 1 mm.
        let small = Triangle::new(v(0.0, 0.0, 0.0), v(0.002, 0.0, 0.0), v(0.0, 0.002, 0.0));
        let d = segment_triangle_distance(v(-0.0055, 0.001, -0.0019), v(-0.0055, 0.001, 0.0131), &small);
        assert!((d - 0.0055).abs() < 1e-8, "{d}");
        // Beyond a vertex along the segment's direction.
        let d = segment_triangle_distance(v(-0.3, -0.4, 0.0), v(-3.0, -4.0, 0.0), &tri);
        assert!((d - 0.5).abs() < 1e-6, "{d}");
    }

    #[test]
    fn skipped_pairs_give_no_contact_within_the_prediction() {
        // Move a capsule past a triangle; wherever the dispatcher skips, no point of parry's manifold may
        // be within the prediction distance (parry may report farther, speculative ones: module docs).
        let tri = Triangle::new(v(0.0, 0.0, 0.0), v(0.002, 0.0, 0.0), v(0.0, 0.002, 0.0));
        let capsule = Capsule::new_z(0.0075, 0.0055);
        let prediction = 2e-5;
        let mut skipped = 0;
        let mut checked = 0;
        for i in 0..40 {
            for j in 0..40 {
                let angle = (i as f32) * 0.08;
                let rot = rapier3d::parry::math::Rotation::from_axis_angle(Vector::X, angle);
                let centre = v(-0.01 + j as f32 * 0.0005, 0.001, 0.0056 + (i % 7) as f32 * 0.0002);
                let pos = Pose::from_parts(centre, rot);
                let mut manifold = ContactManifold::<(), ()>::new();
                DefaultQueryDispatcher
                    .contact_manifold_convex_convex(&pos, &tri, &capsule, None, None, prediction, &mut manifold)
                    .unwrap();
                checked += 1;
                if is_beyond_contact(&tri, &capsule, &pos, prediction) {
                    skipped += 1;
                    let reachable = manifold.points.iter().find(|p| p.dist < prediction);
                    assert!(reachable.is_none(), "skipped a pair with a reachable contact: {reachable:?} at {i},{j}");
                }
            }
        }
        assert!(skipped > checked / 4 && skipped < checked, "the sweep should cover both cases: {skipped}/{checked}");
    }

    /// Capsule axes (7.5 mm long) and millimetre triangles around the origin, seeded: near, far, parallel,
    /// crossing, and some degenerate triangles.
    fn random_axes_and_triangles(n: usize) -> Vec<(Vector, Vector, Triangle)> {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
        let mut point = |scale: f32| v(rng.random_range(-scale..scale), rng.random_range(-scale..scale), rng.random_range(-scale..scale));
        (0..n)
            .map(|i| {
                let a = point(0.012);
                let b = a + point(1.0).normalize_or_zero() * 0.0075;
                let t0 = point(0.002);
                let tri = if i % 50 == 0 { Triangle::new(t0, t0, t0 + v(0.001, 0.0, 0.0)) } else { Triangle::new(t0, t0 + point(0.0015), t0 + point(0.0015)) };
                (a, b, tri)
            })
            .collect()
    }

    #[test]
    fn lane_bounds_equal_the_scalar_cheap_bound_bit_for_bit() {
        // Eight candidates to a group, with the same operations in the same order, so the bounds the lanes
        // keep (and the candidates they skip) are those of testing one candidate at a time.
        let cases = random_axes_and_triangles(4000);
        for chunk in cases.chunks(LANES) {
            let (a, b, _) = chunk[0];
            let candidates: Vec<Candidate> = chunk.iter().enumerate().map(|(i, &(_, _, tri))| Candidate::new(i as u32, tri)).collect();
            let group = LaneGroup::new(&candidates);
            let lanes = group.cheap_bound(a, b).to_array();
            for (c, lane) in candidates.iter().zip(lanes) {
                let scalar = c.cheap_bound(a, b);
                assert!(scalar == lane, "lane {lane} against scalar {scalar} for {:?}", c.triangle);
            }
        }
    }

    #[test]
    fn in_reach_without_closest_points_is_the_exact_answer() {
        // The reach test for parry's manifolds (a vertex shortcut, squared lengths, the first feature in
        // reach) answers as the exact closest points do, and its bound is their distance to the bit.
        let margin = 0.0055 + 2e-5 + SKIP_SLACK_M;
        let (mut near, mut far) = (0, 0);
        // Meshes are checked for degenerate triangles (`mesh::TriMesh::validated`); the exact routine's
        // answer for one is NaN.
        for (a, b, tri) in random_axes_and_triangles(20_000).into_iter().filter(|(_, _, t)| t.area() > 1e-9) {
            let candidate = Candidate::new(0, tri);
            let exact = segment_triangle_closest(a, b, &tri).distance;
            let (in_reach, bound) = candidate.measure(a, b, margin, false);
            assert_eq!(in_reach.is_some(), exact <= margin, "exact {exact} against margin {margin} for {tri:?}");
            if in_reach.is_some() {
                near += 1;
                assert_eq!(bound, 0.0);
            } else {
                far += 1;
                assert_eq!(bound, exact);
            }
        }
        assert!(near > 2000 && far > 2000, "the cases should cover both answers: {near} near, {far} far");
    }

    /// The closest points of `[a, b]` and `tri` by brute force over a grid (f64): the distance, to ~1 µm.
    fn brute_force_distance(a: Vector, b: Vector, tri: &Triangle) -> f64 {
        let (a, b) = (a.as_dvec3(), b.as_dvec3());
        let (ta, tb, tc) = (tri.a.as_dvec3(), tri.b.as_dvec3(), tri.c.as_dvec3());
        let mut best = f64::MAX;
        for si in 0..=1000 {
            let p = a + (b - a) * (si as f64 / 1000.0);
            for ui in 0..=60 {
                for vi in 0..=(60 - ui) {
                    best = best.min((p - (ta + (tb - ta) * (ui as f64 / 60.0) + (tc - ta) * (vi as f64 / 60.0))).length());
                }
            }
        }
        best
    }

    /// A capsule tilted across a triangle's long edge, 0.08 mm clear of it (radius 5.5 mm, 2 mm triangle).
    fn capsule_across_an_edge() -> (Triangle, Capsule, Pose) {
        let tri = Triangle::new(v(0.0, 0.0, 0.0), v(0.002, 0.0, 0.0), v(0.0, 0.002, 0.0));
        let rot = rapier3d::parry::math::Rotation::from_axis_angle(Vector::X, 1.2);
        (tri, Capsule::new_z(0.0075, 0.0055), Pose::from_parts(v(0.0035, 0.001, 0.0054), rot))
    }

    #[test]
    fn closest_points_manifold_has_the_exact_distance_and_normal_where_gjk_stops_early() {
        let (tri, capsule, pos) = capsule_across_an_edge();
        let (a, b) = (pos * capsule.segment.a, pos * capsule.segment.b);
        let closest = segment_triangle_closest(a, b, &tri);
        let exact = brute_force_distance(a, b, &tri);
        assert!((closest.distance as f64 - exact).abs() < 2e-6, "{} vs brute force {exact}", closest.distance);
        let mut m = ContactManifold::<(), ()>::new();
        closest_points_manifold(&pos, &tri, 0.0, None, &capsule.segment, capsule.radius, None, closest, false, 2e-4, &mut m);
        let normal = (closest.on_segment - closest.on_triangle).normalize();
        assert!((m.local_n1 - normal).length() < 1e-5, "normal {:?}, closest points say {normal:?}", m.local_n1);
        let deepest = m.points.iter().map(|p| p.dist).fold(Real::MAX, Real::min);
        assert!((deepest as f64 - (exact - capsule.radius as f64)).abs() < 2e-6, "gap {deepest} vs {}", exact - capsule.radius as f64);
        // parry's GJK stops when its distance bounds agree to 0.1 %, which leaves the direction loose where
        // the distance barely changes with it (a long segment across an edge): here it is off by 4.2°
        // and its contact 13 µm farther (measured, parry3d 0.31.1).
        let mut gjk = ContactManifold::<(), ()>::new();
        DefaultQueryDispatcher.contact_manifold_convex_convex(&pos, &tri, &capsule, None, None, 2e-4, &mut gjk).unwrap();
        assert!(gjk.local_n1.dot(normal) < 0.999, "GJK's normal is no longer off: {:?}", gjk.local_n1);
    }

    #[test]
    fn closest_points_manifold_equals_parrys_for_a_capsule_lying_on_a_face() {
        // Lying flat over the face, 0.05 mm clear: two clipped points and the closest one, as parry's.
        let tri = Triangle::new(v(-0.02, -0.02, 0.0), v(0.03, -0.02, 0.0), v(-0.02, 0.03, 0.0));
        let capsule = Capsule::new_z(0.0075, 0.0055);
        let rot = rapier3d::parry::math::Rotation::from_axis_angle(Vector::Y, std::f32::consts::FRAC_PI_2);
        let pos = Pose::from_parts(v(0.001, 0.002, 0.00555), rot);
        let (a, b) = (pos * capsule.segment.a, pos * capsule.segment.b);
        let mut ours = ContactManifold::<(), ()>::new();
        closest_points_manifold(&pos, &tri, 0.0, None, &capsule.segment, capsule.radius, None, segment_triangle_closest(a, b, &tri), false, 2e-4, &mut ours);
        let mut parrys = ContactManifold::<(), ()>::new();
        DefaultQueryDispatcher.contact_manifold_convex_convex(&pos, &tri, &capsule, None, None, 2e-4, &mut parrys).unwrap();
        assert!((ours.local_n1 - parrys.local_n1).length() < 1e-5, "{:?} vs {:?}", ours.local_n1, parrys.local_n1);
        let dists = |m: &ContactManifold<(), ()>| m.points.iter().map(|p| p.dist).collect::<Vec<_>>();
        assert_eq!(ours.points.len(), parrys.points.len());
        assert!(ours.points.len() >= 2, "two clipped end points at least");
        for (x, y) in dists(&ours).iter().zip(dists(&parrys)) {
            assert!((x - y).abs() < 1e-7 && (x - 5e-5).abs() < 1e-6, "{x} vs {y}");
        }
    }
}
