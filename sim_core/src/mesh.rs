//! Closed triangle meshes: validation, OBJ/STL/PLY loading and OBJ export.
//!
//! Vertex order is preserved from file to memory to export, because the vertex index is the coverage
//! index. That is why OBJ and PLY are read by the small readers below (general-purpose loaders re-index
//! vertices); STL has no shared vertices, so `stl_io` merges them and its order is the first-seen order.

use crate::Vec3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// A triangle mesh in metres, counter-clockwise triangles seen from outside.
#[derive(Clone, Debug, PartialEq)]
pub struct TriMesh {
    /// Vertex positions, m.
    pub vertices: Vec<Vec3>,
    /// Triangles as vertex indices.
    pub triangles: Vec<[u32; 3]>,
}

/// Why a mesh was refused.
#[derive(Debug, thiserror::Error)]
pub enum MeshError {
    /// No vertices or no triangles.
    #[error("mesh is empty ({vertices} vertices, {triangles} triangles)")]
    Empty {
        /// Vertex count.
        vertices: usize,
        /// Triangle count.
        triangles: usize,
    },
    /// A vertex coordinate is NaN or infinite.
    #[error("vertex {0} has a non-finite coordinate")]
    NonFiniteVertex(usize),
    /// A triangle refers to a vertex that does not exist.
    #[error("triangle {triangle} refers to vertex {vertex}, but there are only {count} vertices")]
    BadIndex {
        /// Triangle index.
        triangle: usize,
        /// The bad vertex index.
        vertex: u32,
        /// Vertex count.
        count: usize,
    },
    /// A triangle has (nearly) zero area.
    #[error("triangle {0} is degenerate (zero area or repeated vertex)")]
    Degenerate(usize),
    /// An edge is not shared by exactly two triangles.
    #[error("mesh is not closed: edge ({0}, {1}) belongs to {2} triangle(s), a closed mesh needs exactly 2")]
    NotClosed(u32, u32, usize),
    /// Two triangles sharing an edge disagree on orientation.
    #[error("mesh is not consistently oriented at edge ({0}, {1})")]
    Inconsistent(u32, u32),
    /// A vertex is used by no triangle (its coverage could never be decided sensibly).
    #[error("vertex {0} belongs to no triangle")]
    Unreferenced(usize),
    /// The stomach scale is not a positive number.
    #[error("stomach scale must be a positive number, got {0}")]
    Scale(f64),
    /// The file could not be read.
    #[error("cannot read {}: {error}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// Why (not the `source`: the message already includes it).
        error: std::io::Error,
    },
    /// The file could not be parsed.
    #[error("{}: {error}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// Why.
        error: MeshFormatError,
    },
    /// The file parsed, but its mesh was refused.
    #[error("{}: {error}", path.display())]
    Invalid {
        /// The file.
        path: PathBuf,
        /// Why the mesh was refused.
        error: Box<MeshError>,
    },
}

/// Why a mesh file could not be parsed.
#[derive(Debug, thiserror::Error)]
pub enum MeshFormatError {
    /// The extension is not .obj, .stl or .ply.
    #[error("unknown mesh format '.{0}' (use .obj, .stl or .ply)")]
    UnknownExtension(String),
    /// An OBJ face index that is not a number or points before the first vertex.
    #[error("bad face index '{0}'")]
    FaceIndex(String),
    /// An OBJ vertex coordinate that is not a number.
    #[error("line {0}: bad vertex")]
    Vertex(usize),
    /// An OBJ vertex with fewer than 3 coordinates.
    #[error("line {0}: a vertex needs 3 coordinates")]
    VertexCoordinates(usize),
    /// A problem on an OBJ line.
    #[error("line {line}: {error}")]
    Line {
        /// 1-based line number.
        line: usize,
        /// The problem.
        error: Box<MeshFormatError>,
    },
    /// An OBJ face with fewer than 3 vertices.
    #[error("line {0}: a face needs at least 3 vertices")]
    FaceVertices(usize),
    /// `stl_io` refused the file.
    #[error("bad STL: {0}")]
    Stl(std::io::Error),
    /// A PLY header without `end_header`.
    #[error("PLY without end_header")]
    PlyNoEndHeader,
    /// A PLY header that is not UTF-8.
    #[error("PLY header is not text")]
    PlyHeaderNotText,
    /// A PLY element count that is not a number.
    #[error("bad element count")]
    PlyElementCount,
    /// A PLY property before any element.
    #[error("property before element")]
    PlyPropertyBeforeElement,
    /// A PLY format other than ascii or binary_little_endian.
    #[error("unsupported PLY format '{0}'")]
    PlyFormat(String),
    /// An ascii PLY body that is not UTF-8.
    #[error("PLY body is not text")]
    PlyBodyNotText,
    /// A PLY face with fewer than 3 vertices.
    #[error("a PLY face needs at least 3 vertices")]
    PlyFaceVertices,
    /// The PLY body has fewer values than the header announces.
    #[error("PLY body ends early")]
    PlyBodyEndsEarly,
    /// An ascii PLY value that is not a number.
    #[error("bad PLY number '{0}'")]
    PlyNumber(String),
    /// A PLY property type this reader does not know.
    #[error("unsupported PLY type '{0}'")]
    PlyType(String),
}

impl TriMesh {
    /// Checks the mesh is non-empty, finite, non-degenerate, closed, manifold and consistently oriented,
    /// and flips it if it faces inwards, so that it encloses a positive volume.
    pub fn validated(mut self) -> Result<TriMesh, MeshError> {
        if self.vertices.is_empty() || self.triangles.is_empty() {
            return Err(MeshError::Empty { vertices: self.vertices.len(), triangles: self.triangles.len() });
        }
        if let Some(i) = self.vertices.iter().position(|v| !v.iter().all(|c| c.is_finite())) {
            return Err(MeshError::NonFiniteVertex(i));
        }
        let n = self.vertices.len();
        let scale = self.bounding_box_diagonal();
        let mut used = vec![false; n];
        // Directed edge -> count; a closed, consistently oriented mesh has each directed edge once and its
        // reverse once.
        let mut directed: HashMap<(u32, u32), usize> = HashMap::with_capacity(self.triangles.len() * 3);
        for (t, tri) in self.triangles.iter().enumerate() {
            for &v in tri {
                if v as usize >= n {
                    return Err(MeshError::BadIndex { triangle: t, vertex: v, count: n });
                }
                used[v as usize] = true;
            }
            let [a, b, c] = tri.map(|i| self.vertices[i as usize]);
            if tri[0] == tri[1] || tri[1] == tri[2] || tri[0] == tri[2] || (b - a).cross(&(c - a)).norm() <= 1e-12 * scale * scale
            {
                return Err(MeshError::Degenerate(t));
            }
            for k in 0..3 {
                *directed.entry((tri[k], tri[(k + 1) % 3])).or_default() += 1;
            }
        }
        for (&(a, b), &count) in &directed {
            let reverse = directed.get(&(b, a)).copied().unwrap_or(0);
            if count > 1 {
                // Two triangles run the same way along an edge: either non-manifold or mis-oriented.
                return Err(if reverse == 0 { MeshError::Inconsistent(a, b) } else { MeshError::NotClosed(a.min(b), a.max(b), count + reverse) });
            }
            if reverse == 0 {
                return Err(MeshError::NotClosed(a.min(b), a.max(b), 1));
            }
        }
        if let Some(i) = used.iter().position(|u| !u) {
            return Err(MeshError::Unreferenced(i));
        }
        if self.signed_volume() < 0.0 {
            for tri in &mut self.triangles {
                tri.swap(1, 2);
            }
        }
        Ok(self)
    }

    /// Enclosed volume, m³ (positive when triangles face outwards).
    pub fn signed_volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                a.dot(&b.cross(&c)) / 6.0
            })
            .sum()
    }

    /// Axis-aligned bounds (min, max), m.
    pub fn bounds(&self) -> (Vec3, Vec3) {
        let mut lo = Vec3::repeat(f64::INFINITY);
        let mut hi = Vec3::repeat(f64::NEG_INFINITY);
        for v in &self.vertices {
            lo = lo.inf(v);
            hi = hi.sup(v);
        }
        (lo, hi)
    }

    fn bounding_box_diagonal(&self) -> f64 {
        let (lo, hi) = self.bounds();
        (hi - lo).norm().max(f64::MIN_POSITIVE)
    }

    /// Multiplies every coordinate by `s`.
    pub fn scaled(mut self, s: f64) -> TriMesh {
        for v in &mut self.vertices {
            *v *= s;
        }
        self
    }

    /// Writes a Wavefront OBJ (metres, vertex order kept, 1-based faces).
    pub fn write_obj(&self, w: &mut impl std::io::Write) -> std::io::Result<()> {
        writeln!(w, "# magscan stomach mesh, metres; vertex order = coverage index order")?;
        writeln!(w, "# {} vertices, {} triangles", self.vertices.len(), self.triangles.len())?;
        for v in &self.vertices {
            writeln!(w, "v {:.9} {:.9} {:.9}", v.x, v.y, v.z)?;
        }
        for t in &self.triangles {
            writeln!(w, "f {} {} {}", t[0] + 1, t[1] + 1, t[2] + 1)?;
        }
        Ok(())
    }

    /// Loads an OBJ, STL or PLY file (by extension), scales it by `scale` and validates it.
    pub fn load(path: &Path, scale: f64) -> Result<TriMesh, MeshError> {
        check_scale(scale)?;
        let ext = path.extension().and_then(|e| e.to_str()).map(str::to_ascii_lowercase).unwrap_or_default();
        let bytes = std::fs::read(path).map_err(|error| MeshError::Read { path: path.to_path_buf(), error })?;
        let mesh = match ext.as_str() {
            "obj" => parse_obj(&String::from_utf8_lossy(&bytes)),
            "stl" => parse_stl(&bytes),
            "ply" => parse_ply(&bytes),
            _ => Err(MeshFormatError::UnknownExtension(ext.clone())),
        }
        .map_err(|error| MeshError::Format { path: path.to_path_buf(), error })?;
        mesh.scaled(scale).validated().map_err(|e| MeshError::Invalid { path: path.to_path_buf(), error: Box::new(e) })
    }
}

fn parse_index(tok: &str, n: usize) -> Result<u32, MeshFormatError> {
    let first = tok.split('/').next().unwrap_or("");
    let i: i64 = first.parse().map_err(|_| MeshFormatError::FaceIndex(tok.to_string()))?;
    let idx = if i < 0 { n as i64 + i } else { i - 1 };
    if idx < 0 {
        return Err(MeshFormatError::FaceIndex(tok.to_string()));
    }
    Ok(idx as u32)
}

fn parse_obj(text: &str) -> Result<TriMesh, MeshFormatError> {
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (line_no, line) in text.lines().enumerate() {
        let mut it = line.split_whitespace();
        match it.next() {
            Some("v") => {
                let c: Vec<f64> = it.take(3).map(|t| t.parse::<f64>()).collect::<Result<_, _>>().map_err(|_| MeshFormatError::Vertex(line_no + 1))?;
                if c.len() != 3 {
                    return Err(MeshFormatError::VertexCoordinates(line_no + 1));
                }
                vertices.push(Vec3::new(c[0], c[1], c[2]));
            }
            Some("f") => {
                let idx: Vec<u32> = it.map(|t| parse_index(t, vertices.len())).collect::<Result<_, _>>().map_err(|e| MeshFormatError::Line { line: line_no + 1, error: Box::new(e) })?;
                if idx.len() < 3 {
                    return Err(MeshFormatError::FaceVertices(line_no + 1));
                }
                for k in 1..idx.len() - 1 {
                    triangles.push([idx[0], idx[k], idx[k + 1]]);
                }
            }
            _ => {}
        }
    }
    Ok(TriMesh { vertices, triangles })
}

fn parse_stl(bytes: &[u8]) -> Result<TriMesh, MeshFormatError> {
    let mut cursor = std::io::Cursor::new(bytes);
    let indexed = stl_io::read_stl(&mut cursor).map_err(MeshFormatError::Stl)?;
    let vertices = indexed.vertices.iter().map(|v| Vec3::new(v[0] as f64, v[1] as f64, v[2] as f64)).collect();
    let triangles = indexed.faces.iter().map(|f| f.vertices.map(|i| i as u32)).collect();
    Ok(TriMesh { vertices, triangles })
}

/// PLY reader for the common cases: ascii or binary_little_endian, vertex x/y/z of float/double (other
/// vertex properties skipped), faces as a list of int/uint indices with a uchar/int count.
fn parse_ply(bytes: &[u8]) -> Result<TriMesh, MeshFormatError> {
    let header_end = bytes.windows(10).position(|w| w == b"end_header").ok_or(MeshFormatError::PlyNoEndHeader)?;
    let header = std::str::from_utf8(&bytes[..header_end]).map_err(|_| MeshFormatError::PlyHeaderNotText)?;
    let mut body_start = header_end + 10;
    while body_start < bytes.len() && (bytes[body_start] == b'\r' || bytes[body_start] == b'\n') {
        body_start += 1;
        if bytes[body_start - 1] == b'\n' {
            break;
        }
    }
    let mut format = "";
    // (element name, count, properties: (name, type, list count type))
    let mut elements: Vec<(String, usize, Vec<(String, String, Option<String>)>)> = Vec::new();
    for line in header.lines() {
        let t: Vec<&str> = line.split_whitespace().collect();
        match t.as_slice() {
            ["format", f, ..] => format = f,
            ["element", name, count] => elements.push((name.to_string(), count.parse().map_err(|_| MeshFormatError::PlyElementCount)?, vec![])),
            ["property", "list", ct, it, name] => {
                elements.last_mut().ok_or(MeshFormatError::PlyPropertyBeforeElement)?.2.push((name.to_string(), it.to_string(), Some(ct.to_string())))
            }
            ["property", ty, name] => elements.last_mut().ok_or(MeshFormatError::PlyPropertyBeforeElement)?.2.push((name.to_string(), ty.to_string(), None)),
            _ => {}
        }
    }
    let ascii = match format {
        "ascii" => true,
        "binary_little_endian" => false,
        other => return Err(MeshFormatError::PlyFormat(other.to_string())),
    };
    let mut reader = PlyReader { bytes: &bytes[body_start..], pos: 0, ascii, tokens: Vec::new() };
    if ascii {
        reader.tokens = std::str::from_utf8(reader.bytes).map_err(|_| MeshFormatError::PlyBodyNotText)?.split_whitespace().map(str::to_string).collect();
    }
    let mut vertices = Vec::new();
    let mut triangles = Vec::new();
    for (name, count, props) in &elements {
        for _ in 0..*count {
            let mut xyz = [0.0; 3];
            let mut face: Vec<u32> = Vec::new();
            for (pname, ty, list) in props {
                if let Some(ct) = list {
                    let k = reader.read(ct)? as usize;
                    for _ in 0..k {
                        let v = reader.read(ty)?;
                        face.push(v as u32);
                    }
                } else {
                    let v = reader.read(ty)?;
                    match pname.as_str() {
                        "x" => xyz[0] = v,
                        "y" => xyz[1] = v,
                        "z" => xyz[2] = v,
                        _ => {}
                    }
                }
            }
            if name == "vertex" {
                vertices.push(Vec3::new(xyz[0], xyz[1], xyz[2]));
            } else if name == "face" {
                if face.len() < 3 {
                    return Err(MeshFormatError::PlyFaceVertices);
                }
                for k in 1..face.len() - 1 {
                    triangles.push([face[0], face[k], face[k + 1]]);
                }
            }
        }
    }
    Ok(TriMesh { vertices, triangles })
}

struct PlyReader<'a> {
    bytes: &'a [u8],
    pos: usize,
    ascii: bool,
    tokens: Vec<String>,
}

impl PlyReader<'_> {
    fn read(&mut self, ty: &str) -> Result<f64, MeshFormatError> {
        if self.ascii {
            let tok = self.tokens.get(self.pos).ok_or(MeshFormatError::PlyBodyEndsEarly)?;
            self.pos += 1;
            return tok.parse().map_err(|_| MeshFormatError::PlyNumber(tok.clone()));
        }
        let size = match ty {
            "char" | "uchar" | "int8" | "uint8" => 1,
            "short" | "ushort" | "int16" | "uint16" => 2,
            "int" | "uint" | "float" | "int32" | "uint32" | "float32" => 4,
            "double" | "float64" => 8,
            other => return Err(MeshFormatError::PlyType(other.to_string())),
        };
        let b = self.bytes.get(self.pos..self.pos + size).ok_or(MeshFormatError::PlyBodyEndsEarly)?;
        self.pos += size;
        Ok(match ty {
            "char" | "int8" => b[0] as i8 as f64,
            "uchar" | "uint8" => b[0] as f64,
            "short" | "int16" => i16::from_le_bytes([b[0], b[1]]) as f64,
            "ushort" | "uint16" => u16::from_le_bytes([b[0], b[1]]) as f64,
            "int" | "int32" => i32::from_le_bytes(b.try_into().unwrap()) as f64,
            "uint" | "uint32" => u32::from_le_bytes(b.try_into().unwrap()) as f64,
            "float" | "float32" => f32::from_le_bytes(b.try_into().unwrap()) as f64,
            _ => f64::from_le_bytes(b.try_into().unwrap()),
        })
    }
}

/// A mesh scale factor must be finite and positive: anything else is a one-line error, not a degenerate mesh.
pub fn check_scale(scale: f64) -> Result<(), MeshError> {
    if scale.is_finite() && scale > 0.0 {
        Ok(())
    } else {
        Err(MeshError::Scale(scale))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A unit tetrahedron, outward-facing.
    pub(crate) fn tetra() -> TriMesh {
        TriMesh {
            vertices: vec![Vec3::zeros(), Vec3::x(), Vec3::y(), Vec3::z()],
            triangles: vec![[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]],
        }
    }

    #[test]
    fn tetra_is_valid_and_positive() {
        let m = tetra().validated().unwrap();
        assert!((m.signed_volume() - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn inward_mesh_is_flipped() {
        let mut m = tetra();
        for t in &mut m.triangles {
            t.swap(1, 2);
        }
        assert!(m.validated().unwrap().signed_volume() > 0.0);
    }

    #[test]
    fn open_mesh_is_refused() {
        let mut m = tetra();
        m.triangles.pop();
        assert!(matches!(m.validated(), Err(MeshError::NotClosed(..))));
    }

    #[test]
    fn nan_vertex_is_refused() {
        let mut m = tetra();
        m.vertices[2].y = f64::NAN;
        assert!(matches!(m.validated(), Err(MeshError::NonFiniteVertex(2))));
    }

    #[test]
    fn degenerate_triangle_is_refused() {
        let mut m = tetra();
        m.vertices[3] = Vec3::new(0.5, 0.5, 0.0); // flattens the tetrahedron
        assert!(matches!(m.validated(), Err(MeshError::Degenerate(_))));
    }

    #[test]
    fn empty_mesh_is_refused() {
        let m = TriMesh { vertices: vec![], triangles: vec![] };
        assert!(matches!(m.validated(), Err(MeshError::Empty { .. })));
    }

    #[test]
    fn mis_oriented_triangle_is_refused() {
        let mut m = tetra();
        m.triangles[3].swap(1, 2);
        assert!(matches!(m.validated(), Err(MeshError::Inconsistent(..))));
    }

    #[test]
    fn obj_round_trip_keeps_vertex_order() {
        let m = tetra();
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.obj");
        let mut f = std::fs::File::create(&p).unwrap();
        m.write_obj(&mut f).unwrap();
        drop(f);
        let back = TriMesh::load(&p, 1.0).unwrap();
        assert_eq!(back.vertices, m.vertices);
        assert_eq!(back.triangles, m.triangles);
        let scaled = TriMesh::load(&p, 0.001).unwrap();
        assert!((scaled.vertices[1].x - 0.001).abs() < 1e-15);
    }

    #[test]
    fn stl_and_ply_load() {
        let m = tetra();
        let dir = tempfile::tempdir().unwrap();
        // STL via stl_io
        let tris: Vec<stl_io::Triangle> = m
            .triangles
            .iter()
            .map(|t| {
                let v = t.map(|i| {
                    let p = m.vertices[i as usize];
                    stl_io::Vertex::new([p.x as f32, p.y as f32, p.z as f32])
                });
                stl_io::Triangle { normal: stl_io::Normal::new([0.0, 0.0, 0.0]), vertices: v }
            })
            .collect();
        let stl = dir.path().join("t.stl");
        let mut f = std::fs::File::create(&stl).unwrap();
        stl_io::write_stl(&mut f, tris.iter()).unwrap();
        drop(f);
        let s = TriMesh::load(&stl, 1.0).unwrap();
        assert_eq!(s.vertices.len(), 4);
        assert_eq!(s.triangles.len(), 4);
        // ASCII PLY
        let ply = dir.path().join("t.ply");
        let mut text = String::from("ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\nelement face 4\nproperty list uchar int vertex_indices\nend_header\n");
        for v in &m.vertices {
            text += &format!("{} {} {}\n", v.x, v.y, v.z);
        }
        for t in &m.triangles {
            text += &format!("3 {} {} {}\n", t[0], t[1], t[2]);
        }
        std::fs::write(&ply, text).unwrap();
        let p = TriMesh::load(&ply, 1.0).unwrap();
        assert_eq!(p.vertices, m.vertices);
    }

    #[test]
    fn broken_files_give_one_line_errors() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("bad.obj");
        std::fs::write(&p, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let e = TriMesh::load(&p, 1.0).unwrap_err().to_string();
        assert!(e.contains("not closed") && !e.contains('\n'), "{e}");
        let e = TriMesh::load(&dir.path().join("missing.obj"), 1.0).unwrap_err().to_string();
        assert!(e.contains("cannot read"), "{e}");
        let q = dir.path().join("x.gltf");
        std::fs::write(&q, "").unwrap();
        assert!(TriMesh::load(&q, 1.0).unwrap_err().to_string().contains("unknown mesh format"));
    }
}
