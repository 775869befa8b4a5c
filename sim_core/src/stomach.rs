//! The built-in procedural J-shaped stomach and the `--stomach` selector.
//!
//! The stomach is a tube swept along a J-shaped centreline in the horizontal (x-y) plane, with elliptical
//! cross-sections: half-width w(s) in the plane, half-thickness h(s) vertically, closed by a dome at the
//! fundus and a narrow cap at the pylorus. Patient supine: y = head-foot (fundus at +y), x = left-right
//! (patient's left at −x), z = front-back (anterior up). Rings are spaced evenly along the meridian length,
//! so vertices are spread evenly over the wall. 170 rings × 146 vertices + 2 poles = 24,822 vertices, as in
//! the paper. The result is scaled to the VR-Caps box (105 × 140 × 45 mm) and centred at the origin.
//!
//! `family:[FORM:]SEED` is the wider distribution to train and judge generalisation on ([`FamilyShape`]):
//! the same sweep from J, bean or cascade centrelines (a cascade's fundus folded back, posteriorly), with
//! larger seeded variations and local folds, scaled to a volume from an empty (250 ml) to a water-distended
//! (1000 ml) stomach, and tilted as a patient may lie.
//!
//! `freeform:SEED` is a second, generic distribution ([`FreeformShape`]) that is not a swept tube: an
//! ellipsoid of drawn proportions whose slices are tapered, waved, bumped, made out of round and shifted (a
//! bent axis), with the upper part folded back about a drawn radius in some of them. It widens the shapes a
//! policy trains on beyond one construction; no mesh of the held-out or validation sets is one of them.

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
    /// A stomach of the wider family distribution ([`FamilyShape`]); `form` `None` draws it from the seed.
    Family {
        /// J, bean or cascade; `None`: drawn from the seed.
        form: Option<Form>,
        /// The seed of every other parameter.
        seed: u64,
    },
    /// A stomach of the generic free-form distribution ([`FreeformShape`]).
    Freeform(u64),
    /// A mesh file (OBJ, STL, PLY).
    File(PathBuf),
}

impl std::str::FromStr for StomachSource {
    type Err = ParseError;
    /// Parses `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a file path.
    fn from_str(s: &str) -> Result<Self, ParseError> {
        if s == "builtin" {
            Ok(StomachSource::Builtin(None))
        } else if let Some(rest) = s.strip_prefix("family:") {
            let bad = || ParseError::StomachFamily { spec: s.to_string() };
            let (form, seed) = match rest.split_once(':') {
                Some((f, seed)) => (Some(f.parse::<Form>().map_err(|_| bad())?), seed),
                None => (None, rest),
            };
            Ok(StomachSource::Family { form, seed: seed.parse().map_err(|_| bad())? })
        } else if let Some(seed) = s.strip_prefix("freeform:") {
            seed.parse().map(StomachSource::Freeform).map_err(|_| ParseError::StomachSeed { seed: seed.to_string(), spec: s.to_string() })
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
            StomachSource::Family { form: None, seed } => write!(f, "family:{seed}"),
            StomachSource::Family { form: Some(form), seed } => write!(f, "family:{}:{seed}", form.as_str()),
            StomachSource::Freeform(seed) => write!(f, "freeform:{seed}"),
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
    crate::mesh::check_scale(scale)?;
    let (fine, coarse) = match source {
        StomachSource::Builtin(seed) => (procedural(*seed), procedural_collision(*seed)),
        StomachSource::Family { form, seed } => FamilyShape::from_seed(*form, *seed).meshes(),
        StomachSource::Freeform(seed) => FreeformShape::from_seed(*seed).meshes(),
        StomachSource::File(path) => return Ok((TriMesh::load(path, scale)?, None)),
    };
    Ok((fine.scaled(scale), Some(coarse.scaled(scale))))
}

/// The centreline form of a family stomach.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
pub enum Form {
    /// The built-in J (fundus high, antrum rising to the pylorus).
    J,
    /// A kidney bean: one long gentle curve, no rising antrum.
    Bean,
    /// A J whose fundus is folded back over the body, towards the patient's back (−z).
    Cascade,
}

impl Form {
    /// Every form, in the order the seed draws from.
    pub const ALL: [Form; 3] = [Form::J, Form::Bean, Form::Cascade];

    /// `j`, `bean` or `cascade`.
    pub fn as_str(self) -> &'static str {
        match self {
            Form::J => "j",
            Form::Bean => "bean",
            Form::Cascade => "cascade",
        }
    }
}

impl std::str::FromStr for Form {
    type Err = ();
    fn from_str(s: &str) -> Result<Form, ()> {
        Form::ALL.into_iter().find(|f| f.as_str() == s).ok_or(())
    }
}

/// Bean centreline control points (mm) and half-widths (mm), fundus to pylorus: one long curve.
const BEAN_CONTROL: [([f64; 2], f64); 8] = [
    ([-14.0, 70.0], 30.0),
    ([-22.0, 42.0], 32.0),
    ([-24.0, 12.0], 33.0),
    ([-18.0, -18.0], 33.0),
    ([-6.0, -44.0], 31.0),
    ([10.0, -64.0], 26.0),
    ([24.0, -76.0], 18.0),
    ([34.0, -82.0], 8.0),
];

/// Ranges of the family distribution (each drawn uniformly from the seed unless said otherwise).
pub mod family_ranges {
    /// Control point jitter, ± mm, as the built-in variations' (±10 mm bent the centreline more tightly
    /// than the tube's half-width at a J's bottom, folding the wall over itself).
    pub const POINT_JITTER_MM: f64 = 6.0;
    /// Half-width factor range (the built-in variations: 0.88-1.12).
    pub const WIDTH_FACTOR: (f64, f64) = (0.85, 1.15);
    /// Half-thickness cap, mm, before scaling to the volume: a flat empty stomach to a round full one.
    pub const MAX_HALF_THICKNESS_MM: (f64, f64) = (18.0, 32.0);
    /// Volume, ml, drawn log-uniformly: an empty stomach (≈ 250 ml) to a water-distended one (≈ 1000 ml,
    /// as in magnetically controlled capsule gastroscopy, which has the patient drink about a litre).
    pub const VOLUME_ML: (f64, f64) = (250.0, 1000.0);
    /// Patient tilt about the left-right (x) and the head-foot (y) axis, ± degrees.
    pub const TILT_DEG: f64 = 15.0;
    /// Local folds: Gaussian bumps of the half-width along the stomach (count, ± amplitude fraction,
    /// width as a fraction of the length). The built-in variations: 4 bumps, ±12 %, 0.05-0.15.
    pub const FOLDS: usize = 8;
    /// Fold amplitude, ± fraction of the half-width.
    pub const FOLD_AMPLITUDE: f64 = 0.2;
    /// Fold width range, fraction of the stomach's length (at least ≈ 2 rings of the coarse collision
    /// surface, so it follows the folds the camera sees: narrower folds left mm-sized gaps between them).
    pub const FOLD_WIDTH: (f64, f64) = (0.05, 0.12);
    /// Cascade: the fundus is bent back about an x-parallel axis this far below the first control point,
    /// mm, on a circle of this radius, mm (more than the thickest half-thickness, so the fold never
    /// turns the wall inside out).
    pub const CASCADE_BEND_BELOW_FUNDUS_MM: f64 = 25.0;
    /// Radius of the cascade's bend, mm.
    pub const CASCADE_BEND_RADIUS_MM: f64 = 36.0;
}

/// Rings and segments of a family stomach's collision surface: finer along the stomach than the
/// built-in's [`COLLISION_RESOLUTION`], because a family stomach is up to 1.6 times as long and bends
/// more tightly (with 56 rings the coarse surface's box was up to 1 mm inside the fine one's).
pub const FAMILY_COLLISION_RESOLUTION: (usize, usize) = (72, 44);

/// One stomach of the family distribution: every parameter, drawn from the seed by
/// [`FamilyShape::from_seed`] within [`family_ranges`].
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FamilyShape {
    /// The centreline form.
    pub form: Form,
    /// Centreline control points (mm) and half-widths (mm).
    pub control: Vec<([f64; 2], f64)>,
    /// Folds: (amplitude fraction, position along 0-1, width fraction).
    pub folds: Vec<(f64, f64, f64)>,
    /// Half-thickness cap, mm (before scaling).
    pub max_half_thickness_mm: f64,
    /// Volume of the result, ml.
    pub volume_ml: f64,
    /// Tilt about x, then about y, degrees.
    pub tilt_deg: [f64; 2],
}

impl FamilyShape {
    /// The shape of `family:[FORM:]SEED`.
    pub fn from_seed(form: Option<Form>, seed: u64) -> FamilyShape {
        use family_ranges::*;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let drawn = Form::ALL[rng.random_range(0..Form::ALL.len())];
        let form = form.unwrap_or(drawn);
        let base: &[([f64; 2], f64)] = if form == Form::Bean { &BEAN_CONTROL } else { &CONTROL };
        let control = base
            .iter()
            .map(|&(p, w)| {
                let p = [p[0] + rng.random_range(-POINT_JITTER_MM..POINT_JITTER_MM), p[1] + rng.random_range(-POINT_JITTER_MM..POINT_JITTER_MM)];
                (p, w * rng.random_range(WIDTH_FACTOR.0..WIDTH_FACTOR.1))
            })
            .collect();
        let folds = (0..FOLDS).map(|_| (rng.random_range(-FOLD_AMPLITUDE..FOLD_AMPLITUDE), rng.random_range(0.05..0.95), rng.random_range(FOLD_WIDTH.0..FOLD_WIDTH.1))).collect();
        let max_half_thickness_mm = rng.random_range(MAX_HALF_THICKNESS_MM.0..MAX_HALF_THICKNESS_MM.1);
        let volume_ml = (rng.random_range(VOLUME_ML.0.ln()..VOLUME_ML.1.ln())).exp();
        let tilt_deg = [rng.random_range(-TILT_DEG..TILT_DEG), rng.random_range(-TILT_DEG..TILT_DEG)];
        FamilyShape { form, control, folds, max_half_thickness_mm, volume_ml, tilt_deg }
    }

    /// The surface in millimetres, `rings` × `segments` + 2 poles, before scaling and tilting.
    fn surface_mm(&self, rings: usize, segments: usize) -> TriMesh {
        let mut mesh = swept_surface_mm(&self.control, &self.folds, self.max_half_thickness_mm, rings, segments);
        if self.form == Form::Cascade {
            use family_ranges::{CASCADE_BEND_BELOW_FUNDUS_MM, CASCADE_BEND_RADIUS_MM as r};
            let y0 = self.control[0].0[1] - CASCADE_BEND_BELOW_FUNDUS_MM;
            for v in &mut mesh.vertices {
                // Bend the part above y0 around an x-parallel axis at (y0, -r): arc length is kept on the
                // mid-plane, and z > -r everywhere, so the map keeps the wall's orientation.
                let t = v.y - y0;
                if t > 0.0 {
                    let phi = t / r;
                    let (sn, cs) = phi.sin_cos();
                    let (y, z) = (y0 + (v.z + r) * sn, (v.z + r) * cs - r);
                    v.y = y;
                    v.z = z;
                }
            }
        }
        mesh
    }

    /// The display mesh (the built-in's 24,822 vertices) and the coarse collision surface, in metres:
    /// scaled to `volume_ml`, tilted about the bounding box's centre, and centred at the origin.
    pub fn meshes(&self) -> (TriMesh, TriMesh) {
        let rot = nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), self.tilt_deg[1].to_radians())
            * nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), self.tilt_deg[0].to_radians());
        placed(self.surface_mm(RINGS, SEGMENTS), self.surface_mm(FAMILY_COLLISION_RESOLUTION.0, FAMILY_COLLISION_RESOLUTION.1), self.volume_ml, rot)
    }
}

/// The display and collision surfaces (mm) of one drawn stomach, in metres: scaled uniformly to
/// `volume_ml` (measured on the display surface), rotated by `rot` about the box's centre, then centred
/// at the origin; both with the same transform, so they describe the same stomach.
fn placed(fine: TriMesh, coarse: TriMesh, volume_ml: f64, rot: nalgebra::Rotation3<f64>) -> (TriMesh, TriMesh) {
    // mm³ -> ml is 1e-3; the uniform scale that gives the volume, then mm -> m.
    let s = (volume_ml / (fine.signed_volume() * 1e-3)).cbrt() * 1e-3;
    let (lo, hi) = fine.bounds();
    let mid = (lo + hi) / 2.0;
    let place = |mut m: TriMesh| {
        for v in &mut m.vertices {
            *v = rot * ((*v - mid) * s);
        }
        m
    };
    let (fine, coarse) = (place(fine), place(coarse));
    let (lo, hi) = fine.bounds();
    let centre = (lo + hi) / 2.0;
    let centred = |mut m: TriMesh| {
        for v in &mut m.vertices {
            *v -= centre;
        }
        m.validated().expect("a drawn stomach is closed and consistently oriented by construction")
    };
    (centred(fine), centred(coarse))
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
    swept_surface_mm(&control, &bumps, MAX_HALF_THICKNESS, rings, segments)
}

/// The tube swept along the Catmull-Rom centreline through `control` (points and half-widths, mm), its
/// half-width modulated by the Gaussian `bumps` (amplitude fraction, position along 0-1, width) and its
/// half-thickness capped at `max_half_thickness` (mm), closed by a dome at each end.
fn swept_surface_mm(control: &[([f64; 2], f64)], bumps: &[(f64, f64, f64)], max_half_thickness: f64, rings: usize, segments: usize) -> TriMesh {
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
        (c, tan, w * dome, w.min(max_half_thickness) * dome)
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
    let mut vertices = Vec::with_capacity(rings * segments + 2);
    let pole = |s: f64| {
        let (c, _, _, _) = profile(s);
        Vec3::new(c[0], c[1], 0.0)
    };
    vertices.push(pole(0.0));
    for sample in ring_samples(&meridian, rings) {
        let s = total * sample / fine as f64;
        let (c, tan, w, h) = profile(s);
        let normal = [-tan[1], tan[0]]; // in-plane, left of the direction of travel
        for seg in 0..segments {
            let th = std::f64::consts::TAU * seg as f64 / segments as f64;
            let (sn, cs) = th.sin_cos();
            vertices.push(Vec3::new(c[0] + w * cs * normal[0], c[1] + w * cs * normal[1], h * sn));
        }
    }
    vertices.push(pole(total));
    closed_rings(vertices, rings, segments)
}

/// Where `rings` rings fall evenly along a meridian: for each, the fractional index into `meridian` (its
/// cumulative length at each sample, from 0) at which the length is ring / (rings + 1) of the whole. The
/// swept and the free-form surfaces both space their rings so.
fn ring_samples(meridian: &[f64], rings: usize) -> impl Iterator<Item = f64> + '_ {
    let fine = meridian.len() - 1;
    let length = meridian[fine];
    (0..rings).map(move |ring| {
        let target = length * (ring + 1) as f64 / (rings + 1) as f64;
        let k = meridian.partition_point(|&m| m < target).clamp(1, fine);
        let f = (target - meridian[k - 1]) / (meridian[k] - meridian[k - 1]).max(1e-12);
        (k - 1) as f64 + f
    })
}

/// The closed surface of `vertices`: a pole, `rings` rings of `segments` vertices each, the other pole;
/// triangles facing outwards when the rings turn anticlockwise seen from the first pole.
fn closed_rings(vertices: Vec<Vec3>, rings: usize, segments: usize) -> TriMesh {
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

/// Ranges of the free-form distribution (each drawn uniformly from the seed unless said otherwise). Chosen by
/// hand to span elongated to round shapes, longer than wide and mostly flatter front-to-back than wide, as the
/// family's; the volume is issue 9's range (an empty to a water-distended stomach). Not fitted to any mesh of
/// the held-out or validation sets.
pub mod freeform_ranges {
    /// Half-length of the long axis, mm, before scaling to the volume (only proportions matter).
    pub const HALF_LENGTH_MM: f64 = 80.0;
    /// Left-right semi-axis as a fraction of the half-length.
    pub const WIDTH_RATIO: (f64, f64) = (0.35, 0.75);
    /// Front-back semi-axis as a fraction of the half-length (flatter than wide in most draws).
    pub const THICKNESS_RATIO: (f64, f64) = (0.25, 0.55);
    /// Taper: the slices' scale is exp(taper · t) along t in [-1, 1], ± (one end up to 1.6 times the other's
    /// radius near the middle: a wide fundus and a narrow antrum, or the other way round).
    pub const TAPER: f64 = 0.25;
    /// Mid bulge (+) or waist (-): exp(bulge · (t² - 1/3)), ±.
    pub const BULGE: f64 = 0.3;
    /// A wave along the axis: amplitude (log scale) and half-waves over the length.
    pub const WAVE_AMPLITUDE: (f64, f64) = (0.0, 0.12);
    /// Half-waves of the wave over the length.
    pub const WAVE_HALF_WAVES: (f64, f64) = (1.5, 4.0);
    /// Local folds: Gaussian bumps of the slices' scale (count, ± amplitude fraction, width in t).
    pub const FOLDS: usize = 6;
    /// Fold amplitude, ± fraction.
    pub const FOLD_AMPLITUDE: f64 = 0.15;
    /// Fold width range in t (the axis is 2 long), at least ≈ 2 rings of the collision surface.
    pub const FOLD_WIDTH: (f64, f64) = (0.08, 0.25);
    /// Out of round: cos(m θ + ψ) terms of the slice's radius for m = 2 and 3, ± amplitude at each end of
    /// the axis (linear between), so the slices stay star-shaped (radius ≥ 0.8 of the ellipse's).
    pub const OUT_OF_ROUND: f64 = 0.05;
    /// The axis bent left-right: x shifted by L · (bend (1 - t²) + s-bend t (1 - t²)), ± each; and front-back
    /// by L · front_bend (1 - t²), ±. A shift of each slice within its own plane cannot fold the wall.
    pub const BEND: f64 = 0.5;
    /// S-bend, ± (see [`BEND`]).
    pub const S_BEND: f64 = 0.3;
    /// Front-back bend, ± (see [`BEND`]).
    pub const FRONT_BEND: f64 = 0.15;
    /// Probability that the upper part is folded back (a cascade-like stomach), towards the back or the front.
    pub const FOLD_BACK_PROBABILITY: f64 = 0.4;
    /// Where the fold back starts, t.
    pub const FOLD_BACK_FROM: (f64, f64) = (-0.1, 0.5);
    /// The fold's radius as a multiple of the largest |z| of the wall (more than 1, so the map never turns
    /// the wall inside out), raised if needed so the fold turns by at most 0.9 π (the folded part then stays
    /// above the plane where the fold starts, clear of the rest).
    pub const FOLD_BACK_RADIUS: (f64, f64) = (1.1, 1.8);
    /// Volume, ml, log-uniform, as the family's ([`super::family_ranges::VOLUME_ML`]).
    pub const VOLUME_ML: (f64, f64) = super::family_ranges::VOLUME_ML;
    /// Orientation about x, y and z, ± degrees (a patient's tilt, and the stomach's own lie in the abdomen).
    pub const TILT_DEG: f64 = 20.0;
}

/// One stomach of the free-form distribution: every parameter, drawn from the seed by
/// [`FreeformShape::from_seed`] within [`freeform_ranges`]. The long axis is y (t = -1 .. 1); slice t is an
/// ellipse of semi-axes (width, thickness) · √(1 - t²) · scale(t) · (1 + out of round(θ, t)) about the
/// bent axis.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct FreeformShape {
    /// Left-right and front-back semi-axes, fractions of the half-length.
    pub ratios: [f64; 2],
    /// Taper and bulge of the slices' log scale.
    pub taper_bulge: [f64; 2],
    /// Wave: log amplitude, half-waves, phase (rad).
    pub wave: [f64; 3],
    /// Folds: (amplitude fraction, position t, width in t).
    pub folds: Vec<(f64, f64, f64)>,
    /// Out of round: for m = 2, 3, (amplitude at t = -1, amplitude at t = 1, phase in rad).
    pub out_of_round: [[f64; 3]; 2],
    /// Bend, S-bend, front-back bend (fractions of the half-length).
    pub bends: [f64; 3],
    /// Fold back: (from t, direction +1 towards the back / -1 the front, radius factor), if any.
    pub fold_back: Option<(f64, f64, f64)>,
    /// Volume of the result, ml.
    pub volume_ml: f64,
    /// Rotation about x, then y, then z, degrees.
    pub tilt_deg: [f64; 3],
}

impl FreeformShape {
    /// The shape of `freeform:SEED`.
    pub fn from_seed(seed: u64) -> FreeformShape {
        use freeform_ranges::*;
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        let ratios = [rng.random_range(WIDTH_RATIO.0..WIDTH_RATIO.1), rng.random_range(THICKNESS_RATIO.0..THICKNESS_RATIO.1)];
        let taper_bulge = [rng.random_range(-TAPER..TAPER), rng.random_range(-BULGE..BULGE)];
        let wave = [rng.random_range(WAVE_AMPLITUDE.0..WAVE_AMPLITUDE.1), rng.random_range(WAVE_HALF_WAVES.0..WAVE_HALF_WAVES.1), rng.random_range(0.0..std::f64::consts::TAU)];
        let folds = (0..FOLDS).map(|_| (rng.random_range(-FOLD_AMPLITUDE..FOLD_AMPLITUDE), rng.random_range(-0.9..0.9), rng.random_range(FOLD_WIDTH.0..FOLD_WIDTH.1))).collect();
        let mut term = || [rng.random_range(-OUT_OF_ROUND..OUT_OF_ROUND), rng.random_range(-OUT_OF_ROUND..OUT_OF_ROUND), rng.random_range(0.0..std::f64::consts::TAU)];
        let out_of_round = [term(), term()];
        let bends = [rng.random_range(-BEND..BEND), rng.random_range(-S_BEND..S_BEND), rng.random_range(-FRONT_BEND..FRONT_BEND)];
        let folded = rng.random_bool(FOLD_BACK_PROBABILITY);
        let fold = (rng.random_range(FOLD_BACK_FROM.0..FOLD_BACK_FROM.1), if rng.random_bool(0.5) { 1.0 } else { -1.0 }, rng.random_range(FOLD_BACK_RADIUS.0..FOLD_BACK_RADIUS.1));
        let fold_back = folded.then_some(fold);
        let volume_ml = (rng.random_range(VOLUME_ML.0.ln()..VOLUME_ML.1.ln())).exp();
        let tilt_deg = [rng.random_range(-TILT_DEG..TILT_DEG), rng.random_range(-TILT_DEG..TILT_DEG), rng.random_range(-TILT_DEG..TILT_DEG)];
        FreeformShape { ratios, taper_bulge, wave, folds, out_of_round, bends, fold_back, volume_ml, tilt_deg }
    }

    /// The slices' scale at t (taper, bulge, wave and folds; 1 for a plain ellipsoid).
    fn scale(&self, t: f64) -> f64 {
        let [taper, bulge] = self.taper_bulge;
        let [wave, half_waves, phase] = self.wave;
        let log = taper * t + bulge * (t * t - 1.0 / 3.0) + wave * (half_waves * std::f64::consts::PI * t + phase).sin();
        let folds: f64 = self.folds.iter().map(|&(a, at, w)| a * (-((t - at) / w).powi(2)).exp()).sum();
        log.exp() * (1.0 + folds).max(0.2)
    }

    /// The axis at t (x, z), mm.
    fn axis_mm(&self, t: f64) -> (f64, f64) {
        let l = freeform_ranges::HALF_LENGTH_MM;
        let [bend, s_bend, front] = self.bends;
        let k = 1.0 - t * t;
        (l * (bend * k + s_bend * t * k), l * front * k)
    }

    /// The surface in millimetres, `rings` × `segments` + 2 poles, before scaling and rotation.
    fn surface_mm(&self, rings: usize, segments: usize) -> TriMesh {
        let l = freeform_ranges::HALF_LENGTH_MM;
        let t_at = |u: f64| -(u.cos());
        let radius = |t: f64| (1.0 - t * t).max(0.0).sqrt() * self.scale(t) * l;
        // Rings evenly spaced along the meridian (axis shift and the mean semi-axis), as the swept surface's.
        let fine = 20000;
        let mean_ratio = 0.5 * (self.ratios[0] + self.ratios[1]);
        let point = |u: f64| {
            let t = t_at(u);
            let (x, z) = self.axis_mm(t);
            (l * t, x, z, radius(t) * mean_ratio)
        };
        let mut meridian = vec![0.0; fine + 1];
        let mut prev = point(0.0);
        for k in 1..=fine {
            let cur = point(std::f64::consts::PI * k as f64 / fine as f64);
            meridian[k] = meridian[k - 1] + ((cur.0 - prev.0).powi(2) + (cur.1 - prev.1).powi(2) + (cur.2 - prev.2).powi(2) + (cur.3 - prev.3).powi(2)).sqrt();
            prev = cur;
        }
        let mut vertices = Vec::with_capacity(rings * segments + 2);
        let slice = |t: f64, th: f64| {
            let (x, z) = self.axis_mm(t);
            let r = radius(t);
            let round: f64 = self.out_of_round.iter().zip([2.0, 3.0]).map(|(&[a0, a1, ph], m)| (a0 * (1.0 - t) / 2.0 + a1 * (1.0 + t) / 2.0) * (m * th + ph).cos()).sum();
            let (sn, cs) = th.sin_cos();
            Vec3::new(x + self.ratios[0] * r * (1.0 + round) * cs, l * t, z + self.ratios[1] * r * (1.0 + round) * sn)
        };
        vertices.push(slice(-1.0, 0.0));
        for sample in ring_samples(&meridian, rings) {
            let t = t_at(std::f64::consts::PI * sample / fine as f64);
            for seg in 0..segments {
                // Clockwise seen from the first pole (t = -1, looking along +y), as the swept surface's rings.
                vertices.push(slice(t, -std::f64::consts::TAU * seg as f64 / segments as f64));
            }
        }
        vertices.push(slice(1.0, 0.0));
        if let Some((from, direction, factor)) = self.fold_back {
            let y0 = l * from;
            let z_extent = vertices.iter().map(|v| v.z.abs()).fold(0.0, f64::max);
            let r = (factor * z_extent).max((l - y0) / (0.9 * std::f64::consts::PI));
            for v in &mut vertices {
                let t = v.y - y0;
                if t > 0.0 {
                    // Bend about an x-parallel axis at (y0, -direction · r), arc length kept on the plane z = 0:
                    // direction · z + r > 0 everywhere, so the map keeps the wall's orientation.
                    let phi = t / r;
                    let (sn, cs) = phi.sin_cos();
                    let rho = direction * v.z + r;
                    v.y = y0 + rho * sn;
                    v.z = direction * (rho * cs - r);
                }
            }
        }
        closed_rings(vertices, rings, segments)
    }

    /// The display mesh (24,822 vertices, as the built-in's) and the coarse collision surface, in metres:
    /// scaled to `volume_ml`, rotated about the bounding box's centre, and centred at the origin.
    pub fn meshes(&self) -> (TriMesh, TriMesh) {
        let [ax, ay, az] = self.tilt_deg.map(f64::to_radians);
        let rot = nalgebra::Rotation3::from_axis_angle(&Vec3::z_axis(), az)
            * nalgebra::Rotation3::from_axis_angle(&Vec3::y_axis(), ay)
            * nalgebra::Rotation3::from_axis_angle(&Vec3::x_axis(), ax);
        placed(self.surface_mm(RINGS, SEGMENTS), self.surface_mm(FAMILY_COLLISION_RESOLUTION.0, FAMILY_COLLISION_RESOLUTION.1), self.volume_ml, rot)
    }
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
    fn family_stomachs_are_closed_at_their_drawn_volume_and_span_every_form_volume_and_tilt() {
        use family_ranges::*;
        let mut forms = std::collections::BTreeSet::new();
        let (mut smallest, mut largest, mut most_tilted) = (f64::INFINITY, 0.0f64, 0.0f64);
        for seed in 0..24 {
            let shape = FamilyShape::from_seed(None, seed);
            let (fine, coarse) = shape.meshes();
            assert_eq!(fine.vertices.len(), BUILTIN_VERTICES);
            let ml = fine.signed_volume() * 1e6;
            assert!((ml / shape.volume_ml - 1.0).abs() < 1e-9, "seed {seed}: {ml} ml against {}", shape.volume_ml);
            assert!((VOLUME_ML.0..VOLUME_ML.1).contains(&shape.volume_ml));
            // The coarse collision surface is the same stomach: the same box within 2 mm, and a volume within
            // 3 % (its chords and the domes' few rings cut a little off: about 2 % here).
            assert!((coarse.signed_volume() * 1e6 / ml - 1.0).abs() < 0.03, "seed {seed}: coarse {} ml against {ml}", coarse.signed_volume() * 1e6);
            let ((a, b), (c, d)) = (fine.bounds(), coarse.bounds());
            assert!((a - c).norm() < 2e-3 && (b - d).norm() < 2e-3, "seed {seed} ({:?}): boxes differ by {:?} and {:?} m", shape.form, a - c, b - d);
            assert!(((a + b) / 2.0).norm() < 1e-12, "centred");
            forms.insert(shape.form.as_str());
            smallest = smallest.min(shape.volume_ml);
            largest = largest.max(shape.volume_ml);
            most_tilted = most_tilted.max(shape.tilt_deg[0].abs()).max(shape.tilt_deg[1].abs());
        }
        assert_eq!(forms.len(), 3, "{forms:?}");
        assert!(smallest < 400.0 && largest > 700.0, "{smallest}..{largest} ml");
        assert!(most_tilted > 10.0);
        let again = FamilyShape::from_seed(Some(Form::Bean), 5);
        assert_eq!(again, FamilyShape::from_seed(Some(Form::Bean), 5));
        assert_eq!(again.form, Form::Bean);
    }

    #[test]
    fn freeform_stomachs_are_closed_at_their_drawn_volume_and_vary_in_every_drawn_way() {
        use freeform_ranges::*;
        let (mut smallest, mut largest, mut folded, mut plain, mut most_tilted) = (f64::INFINITY, 0.0f64, 0, 0, 0.0f64);
        for seed in 0..24 {
            let shape = FreeformShape::from_seed(seed);
            // Outward by construction (validated() would flip it, after the scale had been taken from it).
            assert!(shape.surface_mm(RINGS, SEGMENTS).signed_volume() > 0.0, "seed {seed}");
            let (fine, coarse) = shape.meshes();
            assert_eq!(fine.vertices.len(), BUILTIN_VERTICES);
            let ml = fine.signed_volume() * 1e6;
            assert!((ml / shape.volume_ml - 1.0).abs() < 1e-9, "seed {seed}: {ml} ml against {}", shape.volume_ml);
            assert!((coarse.signed_volume() * 1e6 / ml - 1.0).abs() < 0.03, "seed {seed}: coarse {} ml against {ml}", coarse.signed_volume() * 1e6);
            let ((a, b), (c, d)) = (fine.bounds(), coarse.bounds());
            assert!((a - c).norm() < 3e-3 && (b - d).norm() < 3e-3, "seed {seed}: boxes differ by {:?} and {:?} m", a - c, b - d);
            assert!(((a + b) / 2.0).norm() < 1e-12, "centred");
            smallest = smallest.min(shape.volume_ml);
            largest = largest.max(shape.volume_ml);
            if shape.fold_back.is_some() { folded += 1 } else { plain += 1 }
            most_tilted = shape.tilt_deg.iter().fold(most_tilted, |m, t| m.max(t.abs()));
            assert!(shape.tilt_deg.iter().all(|t| t.abs() <= TILT_DEG));
        }
        assert!(smallest < 400.0 && largest > 700.0, "{smallest}..{largest} ml");
        assert!(folded >= 4 && plain >= 4, "{folded} folded, {plain} not");
        assert!(most_tilted > 15.0);
        assert_eq!(FreeformShape::from_seed(5), FreeformShape::from_seed(5));
        assert_ne!(FreeformShape::from_seed(5), FreeformShape::from_seed(6));
    }

    /// The folded part stays above the plane where the fold starts (so it cannot run into the rest), and the
    /// part below is left exactly as it was.
    #[test]
    fn a_freeform_fold_back_keeps_the_folded_part_above_its_start() {
        let folded = (0..100).map(FreeformShape::from_seed).find(|s| s.fold_back.is_some_and(|(_, d, _)| d < 0.0)).unwrap();
        let (from, _, _) = folded.fold_back.unwrap();
        let straight = FreeformShape { fold_back: None, ..folded.clone() };
        let (mf, ms) = (folded.surface_mm(RINGS, SEGMENTS), straight.surface_mm(RINGS, SEGMENTS));
        let y0 = freeform_ranges::HALF_LENGTH_MM * from;
        let mut moved = 0;
        for (f, s) in mf.vertices.iter().zip(&ms.vertices) {
            if s.y <= y0 {
                assert_eq!(f, s);
            } else {
                assert!(f.y > y0 - 1e-9, "{f:?} from {s:?}");
                moved += 1;
            }
        }
        assert!(moved > 1000);
        // The far pole is turned well away from the axis: towards the front (+z) for this direction.
        assert!(mf.vertices.last().unwrap().z > 20.0, "{:?}", mf.vertices.last());
        assert!(mf.validated().is_ok());
    }

    #[test]
    fn a_cascade_s_fundus_is_folded_back_and_a_j_s_is_not() {
        let j = FamilyShape::from_seed(Some(Form::J), 3);
        let cascade = FamilyShape { form: Form::Cascade, ..j.clone() };
        let (mj, mc) = (j.surface_mm(RINGS, SEGMENTS), cascade.surface_mm(RINGS, SEGMENTS));
        // The fundus pole is on the mid-plane of a J and well behind it (posterior, -z) in a cascade, which
        // leaves the rest of the stomach as it is.
        assert_eq!(mj.vertices[0].z, 0.0);
        assert!(mc.vertices[0].z < -20.0, "{}", mc.vertices[0].z);
        assert_eq!(mj.vertices.last(), mc.vertices.last());
        assert!(mc.clone().validated().is_ok());
    }

    #[test]
    fn source_parses() {
        assert_eq!("builtin".parse::<StomachSource>().unwrap(), StomachSource::Builtin(None));
        assert_eq!("builtin:7".parse::<StomachSource>().unwrap(), StomachSource::Builtin(Some(7)));
        assert!("builtin:x".parse::<StomachSource>().is_err());
        assert_eq!("family:7".parse::<StomachSource>().unwrap(), StomachSource::Family { form: None, seed: 7 });
        assert_eq!("family:cascade:2".parse::<StomachSource>().unwrap(), StomachSource::Family { form: Some(Form::Cascade), seed: 2 });
        for bad in ["family:cone:1", "family:x", "family:bean:", "family:"] {
            let e = bad.parse::<StomachSource>().unwrap_err().to_string();
            assert!(e.contains(bad) && e.contains("family:FORM:SEED"), "{e}");
        }
        assert_eq!("freeform:9".parse::<StomachSource>().unwrap(), StomachSource::Freeform(9));
        let e = "freeform:x".parse::<StomachSource>().unwrap_err().to_string();
        assert!(e.contains("'freeform:x'"), "{e}");
        for spec in ["family:7", "family:bean:3", "builtin:4", "builtin", "freeform:12"] {
            assert_eq!(spec.parse::<StomachSource>().unwrap().to_string(), spec);
        }
        assert!(matches!("a.obj".parse::<StomachSource>().unwrap(), StomachSource::File(_)));
    }
}

/// One stomach of a [`StomachSet`]: its source and the scale to apply.
#[derive(Clone, Debug, PartialEq)]
pub struct StomachSetEntry {
    /// `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a mesh file (resolved against the set file's folder).
    pub source: StomachSource,
    /// Scale applied to the mesh (a file in millimetres needs 0.001).
    pub scale: f64,
    /// The entry as written in the set file (row label).
    pub label: String,
}

/// A list of stomachs to evaluate on (`magscan eval --stomach-set FILE`).
///
/// The file has one stomach per line: `builtin`, `builtin:SEED`, `family:[FORM:]SEED`, `freeform:SEED` or a mesh path, optionally followed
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
