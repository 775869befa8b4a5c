//! The built-in procedural J-shaped stomach and the `--stomach` selector.
//!
//! The stomach is a tube swept along a J-shaped centreline in the horizontal (x-y) plane, with elliptical
//! cross-sections: half-width w(s) in the plane, half-thickness h(s) vertically, closed by a dome at the
//! fundus and a narrow cap at the pylorus. Patient supine: y = head-foot (fundus at +y), x = left-right
//! (patient's left at −x), z = front-back (anterior up). Rings are spaced evenly along the meridian length,
//! so vertices are spread evenly over the wall. 170 rings × 146 vertices + 2 poles = 24,822 vertices, as in
//! the paper. The result is scaled to the VR-Caps box (105 × 140 × 45 mm) and centred at the origin.

use crate::error::ParseError;
use crate::mesh::{MeshError, TriMesh};
use crate::Vec3;
use rand::{Rng, SeedableRng};
use std::path::PathBuf;

/// Rings along the stomach (without the two poles).
pub const RINGS: usize = 170;
/// Vertices around each ring.
pub const SEGMENTS: usize = 146;
/// Vertex count of the built-in stomach (the paper's 24,822).
pub const BUILTIN_VERTICES: usize = RINGS * SEGMENTS + 2;
/// Bounding box of the built-in stomach, m: left-right, head-foot, front-back (VR-Caps' stomach size).
pub const BUILTIN_SIZE_M: [f64; 3] = [0.105, 0.140, 0.045];

/// Which stomach to build.
#[derive(Clone, Debug, PartialEq)]
pub enum StomachSource {
    /// The procedural stomach; `Some(seed)` gives a seeded shape variation.
    Builtin(Option<u64>),
    /// A mesh file (OBJ, STL, PLY).
    File(PathBuf),
}

impl std::str::FromStr for StomachSource {
    type Err = ParseError;
    /// Parses `builtin`, `builtin:SEED` or a file path.
    fn from_str(s: &str) -> Result<Self, ParseError> {
        if s == "builtin" {
            Ok(StomachSource::Builtin(None))
        } else if let Some(seed) = s.strip_prefix("builtin:") {
            seed.parse().map(|v| StomachSource::Builtin(Some(v))).map_err(|_| ParseError::StomachSeed { seed: seed.to_string(), spec: s.to_string() })
        } else {
            Ok(StomachSource::File(PathBuf::from(s)))
        }
    }
}

impl std::fmt::Display for StomachSource {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            StomachSource::Builtin(None) => write!(f, "builtin"),
            StomachSource::Builtin(Some(s)) => write!(f, "builtin:{s}"),
            StomachSource::File(p) => write!(f, "{}", p.display()),
        }
    }
}

/// Builds the stomach mesh (metres) from its source and scale.
pub fn build(source: &StomachSource, scale: f64) -> Result<TriMesh, MeshError> {
    Ok(build_with_collision(source, scale)?.0)
}

/// The stomach mesh (metres) and the surface the physics collides with: for the built-in stomach a coarse
/// version of the same surface, for a file the file's mesh itself.
pub fn build_with_collision(source: &StomachSource, scale: f64) -> Result<(TriMesh, Option<TriMesh>), MeshError> {
    match source {
        StomachSource::Builtin(seed) => {
            if !(scale.is_finite() && scale > 0.0) {
                return Err(MeshError::Scale(scale));
            }
            Ok((procedural(*seed).scaled(scale), Some(procedural_collision(*seed).scaled(scale))))
        }
        StomachSource::File(path) => Ok((TriMesh::load(path, scale)?, None)),
    }
}

/// Centreline control points (mm, before scaling), fundus to pylorus, and the half-width there (mm).
const CONTROL: [([f64; 2], f64); 8] = [
    ([-22.0, 62.0], 34.0), // fundus
    ([-28.0, 35.0], 33.0),
    ([-24.0, 8.0], 30.0), // body
    ([-12.0, -20.0], 27.0),
    ([10.0, -36.0], 23.0), // angular incisure region
    ([34.0, -30.0], 18.0), // antrum
    ([48.0, -10.0], 12.0),
    ([54.0, 8.0], 6.0), // pylorus
];

/// Half-thickness cap (mm, before scaling) so the stomach is flatter front-to-back than it is wide.
const MAX_HALF_THICKNESS: f64 = 22.5;

/// The procedural stomach; `seed` perturbs the centreline and radii smoothly (±12 % radii, ±6 mm points).
pub fn procedural(seed: Option<u64>) -> TriMesh {
    let fine = procedural_mm(seed, RINGS, SEGMENTS);
    let (mid, size) = box_transform(&fine);
    normalised(fine, mid, size)
}

/// Rings and segments of the coarse collision surface of the built-in stomach (≈ 5 mm triangles).
pub const COLLISION_RESOLUTION: (usize, usize) = (56, 40);

/// A coarse version of the same analytic surface for contact: the physics engine's cost grows with the
/// triangles under the capsule, and the chordal error of 40 segments around a ≤ 35 mm radius is ≤ 0.1 mm.
/// Scaled with the fine mesh's transform, so both describe the same stomach.
pub fn procedural_collision(seed: Option<u64>) -> TriMesh {
    let (mid, size) = box_transform(&procedural_mm(seed, RINGS, SEGMENTS));
    normalised(procedural_mm(seed, COLLISION_RESOLUTION.0, COLLISION_RESOLUTION.1), mid, size)
}

fn box_transform(mesh: &TriMesh) -> (Vec3, Vec3) {
    let (lo, hi) = mesh.bounds();
    ((lo + hi) / 2.0, hi - lo)
}

/// Centres on `mid` and scales `size` to the VR-Caps box (mm -> m happens here).
fn normalised(mut mesh: TriMesh, mid: Vec3, size: Vec3) -> TriMesh {
    for v in &mut mesh.vertices {
        for a in 0..3 {
            v[a] = (v[a] - mid[a]) / size[a] * BUILTIN_SIZE_M[a];
        }
    }
    mesh.validated().expect("the procedural stomach is closed and consistently oriented by construction")
}

/// The procedural surface in millimetres (before fitting to the box), `rings` × `segments` + 2 poles.
fn procedural_mm(seed: Option<u64>, rings: usize, segments: usize) -> TriMesh {
    let mut control = CONTROL;
    let mut bumps = [(0.0f64, 0.5f64, 1.0f64); 4]; // (amplitude fraction, position along, width)
    if let Some(seed) = seed {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for (p, w) in control.iter_mut() {
            p[0] += rng.random_range(-6.0..6.0);
            p[1] += rng.random_range(-6.0..6.0);
            *w *= rng.random_range(0.88..1.12);
        }
        for b in bumps.iter_mut() {
            *b = (rng.random_range(-0.12..0.12), rng.random_range(0.1..0.9), rng.random_range(0.05..0.15));
        }
    }
    // Dense centreline by Catmull-Rom through the control points.
    let samples = 4000;
    let mut centre = Vec::with_capacity(samples + 1);
    let mut width = Vec::with_capacity(samples + 1);
    let n = control.len();
    for k in 0..=samples {
        let u = k as f64 / samples as f64 * (n - 1) as f64;
        let i = (u.floor() as usize).min(n - 2);
        let t = u - i as f64;
        let p = |j: isize| control[j.clamp(0, n as isize - 1) as usize];
        let (p0, p1, p2, p3) = (p(i as isize - 1), p(i as isize), p(i as isize + 1), p(i as isize + 2));
        let cr = |a: f64, b: f64, c: f64, d: f64| 0.5 * (2.0 * b + (-a + c) * t + (2.0 * a - 5.0 * b + 4.0 * c - d) * t * t + (-a + 3.0 * b - 3.0 * c + d) * t * t * t);
        centre.push([cr(p0.0[0], p1.0[0], p2.0[0], p3.0[0]), cr(p0.0[1], p1.0[1], p2.0[1], p3.0[1])]);
        // Width interpolated smoothly (cosine) between control widths.
        let s = 0.5 - 0.5 * (std::f64::consts::PI * t).cos();
        width.push(p1.1 * (1.0 - s) + p2.1 * s);
    }
    // Arc length along the centreline.
    let mut arc = vec![0.0; centre.len()];
    for k in 1..centre.len() {
        arc[k] = arc[k - 1] + ((centre[k][0] - centre[k - 1][0]).powi(2) + (centre[k][1] - centre[k - 1][1]).powi(2)).sqrt();
    }
    let length = *arc.last().unwrap();
    // Extend both ends by their dome: the fundus is a hemisphere-like dome, the pylorus a short cap.
    let cap_start = width[0];
    let cap_end = width[samples];
    let total = length + cap_start + cap_end;
    // Profile as a function of s in [0, total]: position, tangent, half-width, half-thickness.
    let profile = |s: f64| -> ([f64; 2], [f64; 2], f64, f64) {
        let (base, dome) = if s < cap_start {
            (0.0, (1.0 - ((cap_start - s) / cap_start).powi(2)).max(0.0).sqrt())
        } else if s > cap_start + length {
            (length, (1.0 - ((s - cap_start - length) / cap_end).powi(2)).max(0.0).sqrt())
        } else {
            (s - cap_start, 1.0)
        };
        let k = arc.partition_point(|&a| a < base).clamp(1, samples);
        let f = ((base - arc[k - 1]) / (arc[k] - arc[k - 1]).max(1e-12)).clamp(0.0, 1.0);
        let c = [centre[k - 1][0] + f * (centre[k][0] - centre[k - 1][0]), centre[k - 1][1] + f * (centre[k][1] - centre[k - 1][1])];
        let tl = ((centre[k][0] - centre[k - 1][0]).powi(2) + (centre[k][1] - centre[k - 1][1]).powi(2)).sqrt().max(1e-12);
        let tan = [(centre[k][0] - centre[k - 1][0]) / tl, (centre[k][1] - centre[k - 1][1]) / tl];
        // Beyond the ends, continue straight along the end tangent.
        let extra = if s < cap_start { s - cap_start } else if s > cap_start + length { s - cap_start - length } else { 0.0 };
        let c = [c[0] + tan[0] * extra, c[1] + tan[1] * extra];
        let along = s / total;
        let bump: f64 = bumps.iter().map(|&(a, at, wd)| a * (-((along - at) / wd).powi(2)).exp()).sum();
        let w = width[(k - 1) + (f > 0.5) as usize] * (1.0 + bump);
        (c, tan, w * dome, w.min(MAX_HALF_THICKNESS) * dome)
    };
    // Meridian length (mean of the in-plane and vertical radii changes) to space the rings evenly on the wall.
    let fine = 20000;
    let mut meridian = vec![0.0; fine + 1];
    let mut prev = profile(0.0);
    for k in 1..=fine {
        let s = total * k as f64 / fine as f64;
        let cur = profile(s);
        let ds = total / fine as f64;
        let dr = 0.5 * ((cur.2 - prev.2).abs() + (cur.3 - prev.3).abs());
        meridian[k] = meridian[k - 1] + (ds * ds + dr * dr).sqrt();
        prev = cur;
    }
    let mlen = meridian[fine];
    let mut vertices = Vec::with_capacity(rings * segments + 2);
    let pole = |s: f64| {
        let (c, _, _, _) = profile(s);
        Vec3::new(c[0], c[1], 0.0)
    };
    vertices.push(pole(0.0));
    for ring in 0..rings {
        let target = mlen * (ring + 1) as f64 / (rings + 1) as f64;
        let k = meridian.partition_point(|&m| m < target).clamp(1, fine);
        let f = (target - meridian[k - 1]) / (meridian[k] - meridian[k - 1]).max(1e-12);
        let s = total * ((k - 1) as f64 + f) / fine as f64;
        let (c, tan, w, h) = profile(s);
        let normal = [-tan[1], tan[0]]; // in-plane, left of the direction of travel
        for seg in 0..segments {
            let th = std::f64::consts::TAU * seg as f64 / segments as f64;
            let (sn, cs) = th.sin_cos();
            vertices.push(Vec3::new(c[0] + w * cs * normal[0], c[1] + w * cs * normal[1], h * sn));
        }
    }
    vertices.push(pole(total));
    let last = (vertices.len() - 1) as u32;
    let ring = |r: usize, s: usize| (1 + r * segments + s % segments) as u32;
    let mut triangles = Vec::with_capacity(2 * segments * rings);
    for s in 0..segments {
        triangles.push([0, ring(0, s + 1), ring(0, s)]);
    }
    for r in 0..rings - 1 {
        for s in 0..segments {
            triangles.push([ring(r, s), ring(r, s + 1), ring(r + 1, s + 1)]);
            triangles.push([ring(r, s), ring(r + 1, s + 1), ring(r + 1, s)]);
        }
    }
    for s in 0..segments {
        triangles.push([last, ring(rings - 1, s), ring(rings - 1, s + 1)]);
    }
    TriMesh { vertices, triangles }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn builtin_has_the_papers_vertex_count_and_size() {
        let m = procedural(None);
        assert_eq!(m.vertices.len(), 24_822);
        let (lo, hi) = m.bounds();
        let size = hi - lo;
        for a in 0..3 {
            assert!((size[a] - BUILTIN_SIZE_M[a]).abs() < 1e-9, "axis {a}: {}", size[a]);
        }
        assert!(m.signed_volume() > 0.0);
        // Volume of a real stomach of this size: a few hundred millilitres.
        let ml = m.signed_volume() * 1e6;
        assert!((150.0..600.0).contains(&ml), "volume {ml} ml");
    }

    #[test]
    fn fundus_is_wider_than_the_pylorus_and_the_shape_is_a_j() {
        let m = procedural(None);
        // The first and last rings' widths
        let ring_width = |r: usize| {
            let vs = &m.vertices[1 + r * SEGMENTS..1 + (r + 1) * SEGMENTS];
            let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
            for v in vs {
                lo = lo.min(v.x);
                hi = hi.max(v.x);
            }
            hi - lo
        };
        assert!(ring_width(30) > 3.0 * ring_width(RINGS - 3));
        // Fundus (first pole) is high (+y, head side), the pylorus ends up on the other side (+x) above the
        // bottom of the J.
        let fundus = m.vertices[0];
        let pylorus = *m.vertices.last().unwrap();
        let lowest = m.vertices.iter().map(|v| v.y).fold(f64::INFINITY, f64::min);
        assert!(fundus.y > 0.0 && fundus.x < 0.0);
        assert!(pylorus.x > 0.02 && pylorus.y > lowest + 0.04);
    }

    #[test]
    fn seeded_variations_differ_and_repeat() {
        let a = procedural(Some(1));
        let b = procedural(Some(1));
        let c = procedural(Some(2));
        assert_eq!(a, b);
        assert_ne!(a.vertices, c.vertices);
        assert_eq!(c.vertices.len(), BUILTIN_VERTICES);
    }

    #[test]
    fn source_parses() {
        assert_eq!("builtin".parse::<StomachSource>().unwrap(), StomachSource::Builtin(None));
        assert_eq!("builtin:7".parse::<StomachSource>().unwrap(), StomachSource::Builtin(Some(7)));
        assert!("builtin:x".parse::<StomachSource>().is_err());
        assert!(matches!("a.obj".parse::<StomachSource>().unwrap(), StomachSource::File(_)));
    }
}

/// One stomach of a [`StomachSet`]: its source and the scale to apply.
#[derive(Clone, Debug, PartialEq)]
pub struct StomachSetEntry {
    /// `builtin`, `builtin:SEED` or a mesh file (resolved against the set file's folder).
    pub source: StomachSource,
    /// Scale applied to the mesh (a file in millimetres needs 0.001).
    pub scale: f64,
    /// The entry as written in the set file (row label).
    pub label: String,
}

/// A list of stomachs to evaluate on (`magscan eval --stomach-set FILE`).
///
/// The file has one stomach per line: `builtin`, `builtin:SEED` or a mesh path, optionally followed
/// by a scale (`meshes/bean.obj 0.001`). Relative paths are relative to the set file's folder; `#`
/// starts a comment; blank lines are skipped.
#[derive(Clone, Debug, PartialEq)]
pub struct StomachSet {
    /// The stomachs, in file order.
    pub entries: Vec<StomachSetEntry>,
}

/// Why a stomach set file was refused.
#[derive(Debug, thiserror::Error)]
pub enum StomachSetError {
    /// The file could not be read.
    #[error("cannot read stomach set {}: {error}", path.display())]
    Read {
        /// The set file.
        path: PathBuf,
        /// Why (not the `source`: the message already includes it).
        error: std::io::Error,
    },
    /// A problem in the file.
    #[error("stomach set {}: {error}", path.display())]
    InFile {
        /// The set file.
        path: PathBuf,
        /// The problem.
        error: Box<StomachSetError>,
    },
    /// A scale that is not a positive number.
    #[error("line {line}: scale `{scale}` is not a positive number")]
    Scale {
        /// 1-based line number.
        line: usize,
        /// The scale text.
        scale: String,
    },
    /// More than `STOMACH [SCALE]` on a line.
    #[error("line {line}: unexpected `{extra}` (expected `STOMACH [SCALE]`)")]
    Unexpected {
        /// 1-based line number.
        line: usize,
        /// The first extra word.
        extra: String,
    },
    /// A stomach spec that does not parse.
    #[error("line {line}: {error}")]
    Source {
        /// 1-based line number.
        line: usize,
        /// Why.
        error: ParseError,
    },
    /// No stomach in the file.
    #[error("lists no stomach")]
    Empty,
}

impl StomachSet {
    /// Reads and parses a set file; errors are one line naming the file and line.
    pub fn load(path: &std::path::Path) -> Result<StomachSet, StomachSetError> {
        let text = std::fs::read_to_string(path).map_err(|error| StomachSetError::Read { path: path.to_path_buf(), error })?;
        let base = path.parent().map(std::path::Path::to_path_buf).unwrap_or_default();
        Self::parse(&text, &base).map_err(|e| StomachSetError::InFile { path: path.to_path_buf(), error: Box::new(e) })
    }

    /// Parses set-file text; relative mesh paths are joined to `base`.
    pub fn parse(text: &str, base: &std::path::Path) -> Result<StomachSet, StomachSetError> {
        let mut entries = Vec::new();
        for (n, raw) in text.lines().enumerate() {
            let line = raw.split('#').next().unwrap_or("").trim();
            if line.is_empty() {
                continue;
            }
            let mut parts = line.split_whitespace();
            let spec = parts.next().expect("a non-empty line has a first word");
            let scale = match parts.next() {
                None => 1.0,
                Some(s) => match s.parse::<f64>() {
                    Ok(v) if v.is_finite() && v > 0.0 => v,
                    _ => return Err(StomachSetError::Scale { line: n + 1, scale: s.to_string() }),
                },
            };
            if let Some(extra) = parts.next() {
                return Err(StomachSetError::Unexpected { line: n + 1, extra: extra.to_string() });
            }
            let source = match spec.parse::<StomachSource>().map_err(|error| StomachSetError::Source { line: n + 1, error })? {
                StomachSource::File(p) if p.is_relative() => StomachSource::File(base.join(p)),
                other => other,
            };
            entries.push(StomachSetEntry { source, scale, label: spec.to_string() });
        }
        if entries.is_empty() {
            return Err(StomachSetError::Empty);
        }
        Ok(StomachSet { entries })
    }
}

#[cfg(test)]
mod set_tests {
    use super::*;

    #[test]
    fn a_stomach_set_reads_builtins_files_and_scales_and_names_bad_lines() {
        let set = StomachSet::parse("# held out\nbuiltin:3\n\nmeshes/bean.obj 0.001  # mm\n/abs/x.stl\n", std::path::Path::new("/sets")).unwrap();
        assert_eq!(set.entries.len(), 3);
        assert_eq!(set.entries[0].source, StomachSource::Builtin(Some(3)));
        assert_eq!(set.entries[1].source, StomachSource::File(PathBuf::from("/sets/meshes/bean.obj")));
        assert_eq!((set.entries[1].scale, set.entries[1].label.as_str()), (0.001, "meshes/bean.obj"));
        assert_eq!(set.entries[2].source, StomachSource::File(PathBuf::from("/abs/x.stl")));
        for (bad, needle) in [("builtin:x", "line 1"), ("builtin\nb.obj -1", "line 2"), ("a.obj 1 2", "unexpected `2`"), ("# nothing\n", "no stomach")] {
            let e = StomachSet::parse(bad, std::path::Path::new("")).unwrap_err().to_string();
            assert!(e.contains(needle) && !e.contains('\n'), "{bad:?}: {e}");
        }
    }
}
