//! Mesh files: Wavefront OBJ (tobj) and PLY, ASCII or binary (ply-rs-bw,
//! the maintained fork of ply-rs). Every error names the file and the line
//! (OBJ, ASCII PLY) or the element.

use super::{MeshError, RawMesh};
use glam::Vec3;
use std::io::{BufRead, BufReader, Read};
use std::path::Path;

/// Reads an OBJ or PLY file (by its extension) into one mesh: an OBJ's
/// objects and groups together, polygons as fans of triangles.
pub fn read(path: &Path) -> Result<RawMesh, MeshError> {
    crate::files::check_input(path).map_err(|m| MeshError(format!("the mesh file {m}")))?;
    let extension = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    let file = std::fs::File::open(path)
        .map_err(|e| MeshError(format!("cannot open it ({e}); check the path")))?;
    let reader = BufReader::new(file);
    match extension.as_deref() {
        Some("obj") => read_obj(reader),
        Some("ply") => read_ply(reader),
        _ => Err(MeshError(
            "is not a mesh format read here; give an .obj or a .ply file".into(),
        )),
    }
}

/// A reader that counts the lines consumed, so that an error of tobj's (it
/// says what, not where) can say on which line.
struct CountLines<R> {
    inner: R,
    lines: usize,
    ended_line: bool,
}

impl<R: BufRead> Read for CountLines<R> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        let n = self.inner.read(buf)?;
        self.count(&buf[..n]);
        Ok(n)
    }
}

impl<R: BufRead> CountLines<R> {
    fn count(&mut self, bytes: &[u8]) {
        self.lines += bytes.iter().filter(|&&b| b == b'\n').count();
        if let Some(&last) = bytes.last() {
            self.ended_line = last == b'\n';
        }
    }

    /// The line being read.
    fn line(&self) -> usize {
        self.lines + usize::from(!self.ended_line)
    }
}

impl<R: BufRead> BufRead for CountLines<R> {
    fn fill_buf(&mut self) -> std::io::Result<&[u8]> {
        self.inner.fill_buf()
    }

    fn consume(&mut self, amount: usize) {
        if let Ok(buffered) = self.inner.fill_buf() {
            let consumed = &buffered[..amount.min(buffered.len())];
            self.lines += consumed.iter().filter(|&&b| b == b'\n').count();
            if let Some(&last) = consumed.last() {
                self.ended_line = last == b'\n';
            }
        }
        self.inner.consume(amount);
    }
}

fn read_obj(reader: impl BufRead) -> Result<RawMesh, MeshError> {
    let mut counted = CountLines {
        inner: reader,
        lines: 0,
        ended_line: true,
    };
    let options = tobj::LoadOptions {
        triangulate: true,
        single_index: true,
        ignore_points: true,
        ignore_lines: true,
    };
    // Materials are the scene file's: an OBJ's .mtl is not read.
    let (models, _) = tobj::load_obj_buf(&mut counted, &options, |_| {
        Ok((Vec::new(), Default::default()))
    })
    .map_err(|e| MeshError(format!("line {}: {e}", counted.line())))?;
    let mut raw = RawMesh::default();
    let with_normals = models.iter().all(|m| !m.mesh.normals.is_empty());
    let mut normals = Vec::new();
    for model in &models {
        let mesh = &model.mesh;
        let base = raw.positions.len() as u32;
        raw.positions.extend(
            mesh.positions
                .chunks_exact(3)
                .map(|p| Vec3::new(p[0], p[1], p[2])),
        );
        if with_normals {
            normals.extend(
                mesh.normals
                    .chunks_exact(3)
                    .map(|n| Vec3::new(n[0], n[1], n[2])),
            );
        }
        raw.faces.extend(
            mesh.indices
                .chunks_exact(3)
                .map(|f| [f[0] + base, f[1] + base, f[2] + base]),
        );
    }
    if with_normals && normals.len() == raw.positions.len() {
        raw.normals = Some(normals);
    }
    Ok(raw)
}

fn read_ply(mut reader: impl BufRead) -> Result<RawMesh, MeshError> {
    use ply_rs_bw::parser::Parser;
    use ply_rs_bw::ply::{DefaultElement, Property};
    let ply = Parser::<DefaultElement>::new()
        .read_ply(&mut reader)
        .map_err(|e| {
            // One line: the parser's messages span several.
            let text = e.to_string();
            let lines: Vec<&str> = text
                .lines()
                .map(str::trim)
                .filter(|l| !l.is_empty())
                .collect();
            MeshError(format!(
                "{} (a truncated or malformed PLY file?)",
                lines.join("; ")
            ))
        })?;
    let element = |name: &str| ply.payload.get(name).map_or(&[][..], |v| &v[..]);
    let scalar = |e: &DefaultElement, key: &str| e.get(key).and_then(Property::to_f32_lossy);
    let mut raw = RawMesh::default();
    let vertices = element("vertex");
    let has_normals = vertices
        .first()
        .is_some_and(|v| ["nx", "ny", "nz"].iter().all(|k| scalar(v, k).is_some()));
    let mut normals = Vec::with_capacity(if has_normals { vertices.len() } else { 0 });
    for (i, v) in vertices.iter().enumerate() {
        let coordinate = |key: &str| {
            scalar(v, key).ok_or_else(|| MeshError(format!("vertex {i} has no number `{key}`")))
        };
        raw.positions.push(Vec3::new(
            coordinate("x")?,
            coordinate("y")?,
            coordinate("z")?,
        ));
        if has_normals {
            normals.push(Vec3::new(
                coordinate("nx")?,
                coordinate("ny")?,
                coordinate("nz")?,
            ));
        }
    }
    if has_normals {
        raw.normals = Some(normals);
    }
    for (f, face) in element("face").iter().enumerate() {
        let list = face
            .get("vertex_indices")
            .or_else(|| face.get("vertex_index"))
            .ok_or_else(|| MeshError(format!("face {f} has no `vertex_indices` list")))?;
        let indices: Vec<i64> = match list {
            Property::ListChar(l) => l.iter().map(|&v| v as i64).collect(),
            Property::ListUChar(l) => l.iter().map(|&v| v as i64).collect(),
            Property::ListShort(l) => l.iter().map(|&v| v as i64).collect(),
            Property::ListUShort(l) => l.iter().map(|&v| v as i64).collect(),
            Property::ListInt(l) => l.iter().map(|&v| v as i64).collect(),
            Property::ListUInt(l) => l.iter().map(|&v| v as i64).collect(),
            _ => {
                return Err(MeshError(format!(
                    "face {f}'s `vertex_indices` is not a list of integers"
                )))
            }
        };
        if indices.len() < 3 {
            return Err(MeshError(format!(
                "face {f} has {} vertices; a face needs 3 or more",
                indices.len()
            )));
        }
        if let Some(&v) = indices.iter().find(|&&v| v < 0 || v > u32::MAX as i64) {
            return Err(MeshError(format!(
                "face {f} uses vertex {v}, which cannot be"
            )));
        }
        for k in 1..indices.len() - 1 {
            raw.faces
                .push([indices[0] as u32, indices[k] as u32, indices[k + 1] as u32]);
        }
    }
    Ok(raw)
}
