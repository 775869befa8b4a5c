//! Exact camera coverage of the stomach's vertices (the paper's Algorithm 1, made exact).
//!
//! Vertex v is seen from optical centre c with axis a when |v − c| ≤ range, angle(v − c, a) ≤ FOV/2, and the
//! segment c→v crosses no triangle except those touching v. Seen vertices stay seen.
//!
//! Work skipped per step: vertices already seen (each grid cell keeps a list of its unseen vertices,
//! compacted as they become seen); grid cells (edge = range / 2) farther than the range, or whose
//! bounding sphere lies wholly outside the cone; vertices outside the sphere or the cone (cheap tests
//! before any ray). The cell tests are conservative, so the seen set is exactly that of testing every
//! vertex (`observe_matches_testing_every_vertex`). The ray test uses parry's BVH of the mesh with a
//! per-triangle callback that ignores the triangles touching v.

use crate::camera::CameraModel;
use crate::mesh::TriMesh;
use crate::Vec3;
use rapier3d::math::Vector;
use rapier3d::parry::query::{Ray, RayCast};
use rapier3d::parry::shape::TriMesh as ParryTriMesh;
use std::sync::Arc;

/// The immutable geometry the coverage test needs (shared between environments).
pub struct CoverageGeometry {
    mesh: ParryTriMesh,
    vertices: Vec<Vec3>,
    /// CSR adjacency: triangles touching each vertex.
    adjacency_start: Vec<u32>,
    adjacency: Vec<u32>,
    /// The camera range the grid was built for, m.
    range: f64,
    /// Grid cell edge (half the range, so the cells a range sphere reaches hug it), m.
    cell: f64,
    origin: Vec3,
    /// Cells along x, y, z.
    dims: [i32; 3],
    /// CSR: the vertices of cell i are `cell_vertices[cell_start[i]..cell_start[i + 1]]`, in mesh order.
    cell_start: Vec<u32>,
    cell_vertices: Vec<u32>,
}

/// Cells on each side of the camera's cell that a point within range can lie in (cell edge = range / 2).
const REACH_CELLS: i32 = 2;

impl CoverageGeometry {
    /// Builds the BVH, adjacency and grid for `mesh`, with grid cells sized for `range_m`.
    pub fn new(mesh: &TriMesh, range_m: f64) -> Arc<CoverageGeometry> {
        let verts: Vec<Vector> = mesh.vertices.iter().map(|v| Vector::new(v.x as f32, v.y as f32, v.z as f32)).collect();
        let parry = ParryTriMesh::new(verts, mesh.triangles.clone()).expect("a validated mesh builds a parry trimesh");
        let n = mesh.vertices.len();
        let touching = mesh.triangles.iter().enumerate().flat_map(|(ti, t)| t.iter().map(move |&v| (v as usize, ti as u32)));
        let (counts, adjacency) = compressed_rows(n, touching);
        let (origin, hi) = mesh.bounds();
        let range = range_m.max(2e-4);
        let cell = range / REACH_CELLS as f64;
        let top = cell_of(&hi, &origin, cell);
        let dims = [top[0] + 1, top[1] + 1, top[2] + 1];
        let in_cell = mesh.vertices.iter().enumerate().map(|(i, v)| {
            (grid_index(dims, cell_of(v, &origin, cell)).expect("the grid spans the mesh's bounds"), i as u32)
        });
        let (cell_start, cell_vertices) = compressed_rows((dims[0] * dims[1] * dims[2]) as usize, in_cell);
        Arc::new(CoverageGeometry {
            mesh: parry,
            vertices: mesh.vertices.clone(),
            adjacency_start: counts,
            adjacency,
            range,
            cell,
            origin,
            dims,
            cell_start,
            cell_vertices,
        })
    }

    /// Whether any point of grid cell `cell` can be within range and in the cone of `camera` at `c` looking
    /// along unit `axis`. Conservative: it tests the cell's bounding sphere, with a margin far above
    /// rounding, so it never drops a vertex the per-vertex tests would keep.
    fn cell_may_be_seen(&self, cell: [i32; 3], c: &Vec3, axis: &Vec3, camera: &CameraModel) -> bool {
        const MARGIN: f64 = 1e-9;
        let centre = self.origin + Vec3::new(cell[0] as f64 + 0.5, cell[1] as f64 + 0.5, cell[2] as f64 + 0.5) * self.cell;
        let radius = self.cell * 3f64.sqrt() / 2.0;
        let d = centre - c;
        let l = d.norm();
        if l <= radius + MARGIN {
            return true;
        }
        if l - radius > camera.range_m + MARGIN {
            return false;
        }
        let off_axis = (d.dot(axis) / l).clamp(-1.0, 1.0).acos();
        off_axis <= camera.fov_rad / 2.0 + (radius / l).asin() + MARGIN
    }

    /// Number of vertices.
    pub fn len(&self) -> usize {
        self.vertices.len()
    }

    /// True if the mesh has no vertices (never for a validated mesh).
    pub fn is_empty(&self) -> bool {
        self.vertices.is_empty()
    }

    /// Whether `p` is inside the closed mesh: ray parity, the majority of three oblique rays. One ray
    /// miscounts when it passes through an edge or a vertex (both triangles, or neither, report the
    /// crossing); that happened on the built-in stomach 11 mm from the wall
    /// (`contains_is_not_fooled_by_a_ray_through_an_edge`).
    // 0.707_107 is one component of an arbitrary oblique direction, not 1/√2; changing it would move
    // the rays and so the start points and every result that depends on them.
    #[allow(clippy::approx_constant)]
    pub fn contains(&self, p: &Vec3) -> bool {
        let first = self.ray_parity(p, Vector::new(0.573_412, 0.577_713, 0.580_867));
        let second = self.ray_parity(p, Vector::new(-0.612_372, 0.353_553, 0.707_107));
        if first == second {
            return first;
        }
        self.ray_parity(p, Vector::new(0.267_261, -0.801_784, -0.534_522))
    }

    /// Whether a ray from `p` along `dir` crosses the mesh an odd number of times.
    fn ray_parity(&self, p: &Vec3, dir: Vector) -> bool {
        let ray = Ray::new(Vector::new(p.x as f32, p.y as f32, p.z as f32), dir.normalize());
        let crossings = std::cell::Cell::new(0u32);
        self.mesh.bvh().cast_ray(&ray, f32::MAX, |tri, _| {
            if self.mesh.triangle(tri).cast_local_ray(&ray, f32::MAX, false).is_some() {
                crossings.set(crossings.get() + 1);
            }
            None
        });
        crossings.get() % 2 == 1
    }

    /// Distance from `p` to the mesh surface, m.
    pub fn distance_to_wall(&self, p: &Vec3) -> f64 {
        use rapier3d::parry::query::PointQuery;
        self.mesh.distance_to_local_point(Vector::new(p.x as f32, p.y as f32, p.z as f32), false) as f64
    }

    /// `p` (inside the stomach) moved until no wall point is nearer than `clearance`, m, by a climb of the
    /// distance to the wall: each move is `step_m` along whichever of the 26 lattice directions (faces,
    /// edges and corners of a cube) leads to the inside point farthest from the wall. Moving away from the
    /// nearest wall point alone would cross the opposite wall of a crease thinner than `2 clearance`; the
    /// climb instead leaves the crease along it, towards where it widens. `None` if `p` is not clear after
    /// `max_moves` moves or no move gets farther from the wall.
    pub fn clear_of_wall(&self, p: &Vec3, clearance: f64, step_m: f64, max_moves: usize) -> Option<Vec3> {
        let directions: Vec<Vec3> = (-1..=1)
            .flat_map(|x| (-1..=1).flat_map(move |y| (-1..=1).map(move |z| Vec3::new(x as f64, y as f64, z as f64))))
            .filter_map(|d| d.try_normalize(0.0))
            .collect();
        let mut p = *p;
        let mut distance = self.distance_to_wall(&p);
        for _ in 0..max_moves {
            if distance >= clearance {
                return Some(p);
            }
            let mut candidates: Vec<(f64, Vec3)> = directions
                .iter()
                .map(|d| p + d * step_m)
                .map(|q| (self.distance_to_wall(&q), q))
                .filter(|(d, _)| *d > distance)
                .collect();
            candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
            let (d, q) = candidates.into_iter().find(|(_, q)| self.contains(q))?;
            (p, distance) = (q, d);
        }
        (distance >= clearance).then_some(p)
    }

    /// Distance from `p` along unit `dir` to the first wall it meets, m; `max_m` when there is none that near.
    pub fn ray_distance(&self, p: &Vec3, dir: &Vec3, max_m: f64) -> f64 {
        let ray = Ray::new(Vector::new(p.x as f32, p.y as f32, p.z as f32), Vector::new(dir.x as f32, dir.y as f32, dir.z as f32));
        let hit = self.mesh.bvh().cast_ray(&ray, max_m as f32, |tri, best| self.mesh.triangle(tri).cast_local_ray(&ray, best, false));
        hit.map_or(max_m, |(_, t)| (t as f64).min(max_m))
    }

    /// Whether the segment from `c` to vertex `v` crosses no triangle other than those touching `v`.
    pub fn line_of_sight(&self, c: &Vec3, v: u32) -> bool {
        let target = self.vertices[v as usize];
        let d = target - c;
        let len = d.norm();
        if len == 0.0 {
            return true;
        }
        let dir = d / len;
        let ray = Ray::new(Vector::new(c.x as f32, c.y as f32, c.z as f32), Vector::new(dir.x as f32, dir.y as f32, dir.z as f32));
        let touching = &self.adjacency[self.adjacency_start[v as usize] as usize..self.adjacency_start[v as usize + 1] as usize];
        // Any hit blocks the view, not only the nearest: a hit reported at −∞ stops the best-first search.
        let hit = self.mesh.bvh().cast_ray(&ray, len as f32, |tri, best| {
            if touching.contains(&tri) {
                return None;
            }
            self.mesh.triangle(tri).cast_local_ray(&ray, best, false).map(|_| f32::NEG_INFINITY)
        });
        hit.is_none()
    }
}

/// Index of cell `c` in a grid of `dims` cells (x-major), or None outside it.
fn grid_index(dims: [i32; 3], c: [i32; 3]) -> Option<usize> {
    (0..3).all(|a| (0..dims[a]).contains(&c[a])).then(|| ((c[0] * dims[1] + c[1]) * dims[2] + c[2]) as usize)
}

/// Compressed rows of `(row, item)` entries: row r's items, in the order given, are
/// `items[start[r]..start[r + 1]]`. Returns `(start, items)`.
fn compressed_rows(rows: usize, entries: impl Iterator<Item = (usize, u32)> + Clone) -> (Vec<u32>, Vec<u32>) {
    let mut start = vec![0u32; rows + 1];
    for (r, _) in entries.clone() {
        start[r + 1] += 1;
    }
    for r in 0..rows {
        start[r + 1] += start[r];
    }
    let mut fill = start.clone();
    let mut items = vec![0u32; start[rows] as usize];
    for (r, item) in entries {
        items[fill[r] as usize] = item;
        fill[r] += 1;
    }
    (start, items)
}

fn cell_of(v: &Vec3, origin: &Vec3, cell: f64) -> [i32; 3] {
    let r = (v - origin) / cell;
    [r.x.floor() as i32, r.y.floor() as i32, r.z.floor() as i32]
}

/// The per-episode coverage state.
#[derive(Clone)]
pub struct Coverage {
    geometry: Arc<CoverageGeometry>,
    camera: CameraModel,
    cos_half_fov: f64,
    seen: Vec<bool>,
    seen_count: usize,
    newly_seen: Vec<u32>,
    /// Per grid cell, its unseen vertices in mesh order: `unseen[cell_start[i]..cell_start[i] + unseen_len[i]]`.
    unseen: Vec<u32>,
    unseen_len: Vec<u32>,
}

impl Coverage {
    /// Fresh (nothing seen) coverage for `geometry` and `camera`. The grid of `geometry` must have been
    /// built for at least this camera's range.
    pub fn new(geometry: Arc<CoverageGeometry>, camera: CameraModel) -> Coverage {
        assert!(camera.range_m <= geometry.range + 1e-12, "coverage grid built for a shorter range");
        let n = geometry.len();
        let mut coverage = Coverage {
            camera,
            cos_half_fov: (camera.fov_rad / 2.0).cos(),
            seen: vec![false; n],
            seen_count: 0,
            newly_seen: Vec::new(),
            unseen: Vec::new(),
            unseen_len: Vec::new(),
            geometry,
        };
        coverage.reset();
        coverage
    }

    /// Forgets everything seen.
    pub fn reset(&mut self) {
        self.seen.iter_mut().for_each(|s| *s = false);
        self.seen_count = 0;
        self.newly_seen.clear();
        let g = &*self.geometry;
        self.unseen.clone_from(&g.cell_vertices);
        self.unseen_len.clear();
        self.unseen_len.extend(g.cell_start.windows(2).map(|w| w[1] - w[0]));
    }

    /// Marks what the camera at optical centre `c` with unit optical axis `axis` sees now; returns how many
    /// vertices became seen.
    pub fn observe(&mut self, c: &Vec3, axis: &Vec3) -> usize {
        let g = &*self.geometry;
        let range2 = self.camera.range_m * self.camera.range_m;
        let base = cell_of(c, &g.origin, g.cell);
        let mut newly = 0;
        self.newly_seen.clear();
        for dx in -REACH_CELLS..=REACH_CELLS {
            for dy in -REACH_CELLS..=REACH_CELLS {
                for dz in -REACH_CELLS..=REACH_CELLS {
                    let cell = [base[0] + dx, base[1] + dy, base[2] + dz];
                    let Some(i) = grid_index(g.dims, cell) else { continue };
                    let len = self.unseen_len[i] as usize;
                    if len == 0 || !g.cell_may_be_seen(cell, c, axis, &self.camera) {
                        continue;
                    }
                    // Test the cell's unseen vertices and keep, in order, those still unseen.
                    let start = g.cell_start[i] as usize;
                    let mut kept = start;
                    for r in start..start + len {
                        let v = self.unseen[r];
                        let d = g.vertices[v as usize] - c;
                        let d2 = d.norm_squared();
                        // angle(d, axis) <= fov/2  <=>  d·a >= |d| cos(fov/2)
                        let visible = d2 <= range2 && d.dot(axis) >= d2.sqrt() * self.cos_half_fov && g.line_of_sight(c, v);
                        if visible {
                            self.seen[v as usize] = true;
                            self.newly_seen.push(v);
                            newly += 1;
                        } else {
                            self.unseen[kept] = v;
                            kept += 1;
                        }
                    }
                    self.unseen_len[i] = (kept - start) as u32;
                }
            }
        }
        self.seen_count += newly;
        newly
    }

    /// Seen flags, indexed like the mesh's vertices.
    pub fn seen(&self) -> &[bool] {
        &self.seen
    }

    /// The vertices the last `observe` marked seen (for incremental per-region counts).
    pub fn newly_seen(&self) -> &[u32] {
        &self.newly_seen
    }

    /// Number of vertices seen.
    pub fn seen_count(&self) -> usize {
        self.seen_count
    }

    /// Number of vertices.
    pub fn total(&self) -> usize {
        self.seen.len()
    }

    /// Coverage in percent: 100 · seen / total.
    pub fn percent(&self) -> f64 {
        percent(self.seen_count, self.seen.len())
    }

    /// The camera cone used.
    pub fn camera(&self) -> CameraModel {
        self.camera
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A closed box (12 triangles) from `lo` to `hi`, plus extra closed parts given as meshes.
    fn cube(lo: Vec3, hi: Vec3) -> TriMesh {
        let v = |x: bool, y: bool, z: bool| Vec3::new(if x { hi.x } else { lo.x }, if y { hi.y } else { lo.y }, if z { hi.z } else { lo.z });
        let vertices = vec![v(false, false, false), v(true, false, false), v(true, true, false), v(false, true, false), v(false, false, true), v(true, false, true), v(true, true, true), v(false, true, true)];
        let triangles = vec![[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5], [0, 4, 7], [0, 7, 3]];
        TriMesh { vertices, triangles }.validated().unwrap()
    }

    fn merge(a: TriMesh, b: TriMesh) -> TriMesh {
        let off = a.vertices.len() as u32;
        let mut m = a;
        m.vertices.extend(b.vertices);
        m.triangles.extend(b.triangles.into_iter().map(|t| t.map(|i| i + off)));
        m
    }

    const CAM: CameraModel = CameraModel { fov_rad: std::f64::consts::FRAC_PI_2, range_m: 0.025 };

    /// A wedge: a prism whose cross-section in (x, z) narrows from `2 h` high at x = `l` to nothing at x = 0,
    /// `2 w` long in y.
    fn wedge(l: f64, h: f64, w: f64) -> TriMesh {
        let vertices = vec![
            Vec3::new(0.0, -w, 0.0),
            Vec3::new(l, -w, h),
            Vec3::new(l, -w, -h),
            Vec3::new(0.0, w, 0.0),
            Vec3::new(l, w, h),
            Vec3::new(l, w, -h),
        ];
        let triangles = vec![[0, 2, 1], [3, 4, 5], [0, 1, 4], [0, 4, 3], [0, 3, 5], [0, 5, 2], [1, 2, 5], [1, 5, 4]];
        TriMesh { vertices, triangles }.validated().unwrap()
    }

    #[test]
    fn clear_of_wall_leaves_a_crease_along_it_towards_where_it_widens() {
        let (l, h) = (0.06, 0.015);
        let g = CoverageGeometry::new(&wedge(l, h, 0.03), CAM.range_m);
        // 8 mm from the apex the wedge is 4 mm high: a point there is 1.9 mm from both walls.
        let p = Vec3::new(0.008, 0.0, 0.0);
        let half_angle = (h / l).atan();
        assert!(g.contains(&p));
        assert!((g.distance_to_wall(&p) - 0.008 * half_angle.sin()).abs() < 1e-6);
        let clearance = 0.006;
        let q = g.clear_of_wall(&p, clearance, 5e-4, 64).expect("the wedge widens to 30 mm");
        assert!(g.contains(&q));
        assert!(g.distance_to_wall(&q) >= clearance);
        // Out along the crease, not through a wall: 6 mm clear of both walls is 6 mm / sin(half angle) from the apex.
        assert!(q.x >= clearance / half_angle.sin() - 1e-6, "{q:?}");
        assert!(q.z.abs() < 0.002 && q.y.abs() < 0.002, "{q:?}");
        // Straight away from the nearest wall point (the floor's inward normal) by the missing clearance would
        // cross the roof.
        let straight_up = p + Vec3::new(half_angle.sin(), 0.0, half_angle.cos()) * (clearance - g.distance_to_wall(&p));
        assert!(!g.contains(&straight_up));
        // Not clear within the moves allowed: none.
        assert_eq!(g.clear_of_wall(&p, clearance, 5e-4, 4), None);
        // Already clear: left where it is.
        let deep = Vec3::new(0.045, 0.0, 0.0);
        assert_eq!(g.clear_of_wall(&deep, clearance, 5e-4, 64), Some(deep));
    }

    #[test]
    fn vertex_in_cone_and_range_is_seen_and_one_outside_range_is_not() {
        // A 40 mm box; the camera at the centre looking +x sees the +x face corners? They are 20√3 ≈ 34.6 mm
        // away: out of range. A smaller box with corners 17.3 mm away is seen.
        let small = cube(Vec3::repeat(-0.01), Vec3::repeat(0.01));
        let g = CoverageGeometry::new(&small, CAM.range_m);
        let mut cov = Coverage::new(g, CAM);
        // Corner (0.01, 0.01, 0.01): angle to +x is 54.7° > 45°: not in a 90° cone. Use a 120° cone.
        let wide = CameraModel { fov_rad: 120f64.to_radians(), range_m: 0.025 };
        let mut cov_wide = Coverage::new(CoverageGeometry::new(&small, 0.025), wide);
        assert_eq!(cov.observe(&Vec3::zeros(), &Vec3::x()), 0);
        assert_eq!(cov_wide.observe(&Vec3::zeros(), &Vec3::x()), 4, "the four +x corners");
        let big = cube(Vec3::repeat(-0.02), Vec3::repeat(0.02));
        let mut far = Coverage::new(CoverageGeometry::new(&big, 0.025), wide);
        assert_eq!(far.observe(&Vec3::zeros(), &Vec3::x()), 0, "corners 34.6 mm away are beyond the 25 mm range");
    }

    #[test]
    fn vertex_just_inside_the_cone_is_seen_just_outside_is_not() {
        // Camera at the origin of a box, looking at a corner direction, with the cone half angle just above
        // and just below the corner's angle.
        let m = cube(Vec3::new(-0.01, -0.01, -0.01), Vec3::new(0.01, 0.01, 0.01));
        let axis = Vec3::new(1.0, 1.0, 0.0).normalize();
        let corner = Vec3::new(0.01, 0.01, 0.01);
        let angle = corner.angle(&axis);
        let mut inside = Coverage::new(CoverageGeometry::new(&m, 0.025), CameraModel { fov_rad: 2.0 * angle + 1e-6, range_m: 0.025 });
        inside.observe(&Vec3::zeros(), &axis);
        assert!(inside.seen()[6], "corner (+,+,+) just inside the cone");
        let mut outside = Coverage::new(CoverageGeometry::new(&m, 0.025), CameraModel { fov_rad: 2.0 * angle - 1e-6, range_m: 0.025 });
        outside.observe(&Vec3::zeros(), &axis);
        assert!(!outside.seen()[6], "corner (+,+,+) just outside the cone");
    }

    #[test]
    fn vertex_just_inside_the_range_is_seen_just_outside_is_not() {
        let m = cube(Vec3::repeat(-0.01), Vec3::repeat(0.01));
        let corner = Vec3::repeat(0.01);
        let axis = corner.normalize();
        let r = corner.norm();
        let mut yes = Coverage::new(CoverageGeometry::new(&m, 0.025), CameraModel { fov_rad: 0.2, range_m: r + 1e-9 });
        yes.observe(&Vec3::zeros(), &axis);
        assert!(yes.seen()[6]);
        let mut no = Coverage::new(CoverageGeometry::new(&m, 0.025), CameraModel { fov_rad: 0.2, range_m: r - 1e-9 });
        no.observe(&Vec3::zeros(), &axis);
        assert!(!no.seen()[6]);
    }

    #[test]
    fn vertex_behind_a_wall_is_not_seen() {
        // Outer box; inside it a small closed box between the camera and the outer +x face.
        let outer = cube(Vec3::new(-0.01, -0.01, -0.01), Vec3::new(0.01, 0.01, 0.01));
        let wall = cube(Vec3::new(0.004, -0.002, -0.002), Vec3::new(0.005, 0.002, 0.002));
        let m = merge(outer, wall);
        let cam = CameraModel { fov_rad: 170f64.to_radians(), range_m: 0.025 };
        let mut cov = Coverage::new(CoverageGeometry::new(&m, 0.025), cam);
        // Camera on the axis at x = 0, looking +x: the outer corners at x=+0.01 are visible around the small
        // box; the small box's far face (x = 0.005) is hidden behind its near face.
        cov.observe(&Vec3::zeros(), &Vec3::x());
        for i in [1usize, 2, 5, 6] {
            assert!(cov.seen()[i], "outer +x corner {i} is seen past the small box");
        }
        // Small box vertices: 8..16; near face x = 0.004 = indices 8, 11, 12, 15; far face 9, 10, 13, 14.
        for i in [8usize, 11, 12, 15] {
            assert!(cov.seen()[i], "near-face vertex {i} is seen");
        }
        for i in [9usize, 10, 13, 14] {
            assert!(!cov.seen()[i], "far-face vertex {i} is behind the near face");
        }
        // A vertex directly behind the small box: camera moved so that the outer corner (+,+,+) is hidden.
        let mut hidden = Coverage::new(CoverageGeometry::new(&m, 0.025), cam);
        let c = Vec3::new(0.0045, 0.0, 0.0) - (Vec3::repeat(0.01) - Vec3::new(0.0045, 0.0, 0.0)) * 0.2;
        // c lies on the line from the small box's centre back away from corner 6; the box blocks it.
        let axis = (Vec3::repeat(0.01) - c).normalize();
        hidden.observe(&c, &axis);
        assert!(!hidden.seen()[6], "corner 6 is occluded by the small box");
    }

    /// The grid, the cell culling and the unseen lists only skip work: the seen set after every step is
    /// exactly that of testing every vertex, for the default and a wide camera.
    #[test]
    fn observe_matches_testing_every_vertex() {
        let m = crate::stomach::procedural(None);
        for cam in [crate::camera::CameraPreset::Vrcaps.model(), crate::camera::CameraPreset::Pillcam.model()] {
            let g = CoverageGeometry::new(&m, cam.range_m);
            let mut cov = Coverage::new(Arc::clone(&g), cam);
            let mut reference = vec![false; g.len()];
            let (range2, cos_half_fov) = (cam.range_m * cam.range_m, (cam.fov_rad / 2.0).cos());
            let pose = |k: usize| {
                let t = k as f64 * 0.37;
                let c = Vec3::new(-0.03 + 0.0008 * k as f64, 0.006 * (0.5 * t).sin(), 0.004 * (0.3 * t).cos());
                (c, Vec3::new(t.cos() * (0.7 * t).cos(), t.sin() * (0.7 * t).cos(), (0.7 * t).sin()).normalize())
            };
            let mut per_step = Vec::new();
            for k in 0..80 {
                let (c, axis) = pose(k);
                let newly = cov.observe(&c, &axis);
                per_step.push(newly);
                let mut reference_newly = 0;
                for v in 0..g.len() {
                    let d = g.vertices[v] - c;
                    let d2 = d.norm_squared();
                    if !reference[v] && d2 <= range2 && d.dot(&axis) >= d2.sqrt() * cos_half_fov && g.line_of_sight(&c, v as u32) {
                        reference[v] = true;
                        reference_newly += 1;
                    }
                }
                assert_eq!(newly, reference_newly, "step {k}");
                assert_eq!(cov.seen(), &reference[..], "step {k}");
                assert_eq!(cov.newly_seen().len(), newly);
            }
            assert!(cov.seen_count() > 1000, "the walk sees a good part of the stomach ({})", cov.seen_count());
            // A reset forgets the unseen lists' compaction too: the same walk sees the same again.
            cov.reset();
            assert_eq!(cov.seen_count(), 0);
            let again: Vec<usize> = (0..80).map(&pose).map(|(c, axis)| cov.observe(&c, &axis)).collect();
            assert_eq!(again, per_step);
        }
    }

    #[test]
    fn coverage_never_decreases() {
        let m = crate::stomach::procedural(None);
        let g = CoverageGeometry::new(&m, 0.025);
        let mut cov = Coverage::new(g, crate::camera::CameraPreset::Vrcaps.model());
        let mut last = 0;
        for k in 0..50 {
            let t = k as f64 * 0.3;
            let c = Vec3::new(-0.02 + 0.002 * k as f64, 0.0, 0.0);
            let axis = Vec3::new(t.cos(), t.sin(), 0.3 * (2.0 * t).sin()).normalize();
            cov.observe(&c, &axis);
            assert!(cov.seen_count() >= last);
            last = cov.seen_count();
        }
        assert!(last > 0);
    }
}

/// Coverage in percent of `seen` vertices out of `total`; the one expression, so a node that gets the
/// counts (`/coverage`) computes the environment's value bit for bit.
pub fn percent(seen: usize, total: usize) -> f64 {
    100.0 * seen as f64 / total as f64
}
