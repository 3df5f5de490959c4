//! Wavefront OBJ, read line by line straight into the mesh's shared-index arrays: each
//! distinct corner (position, UV, normal) becomes one vertex, faces are split into fans, and
//! nothing of the file is kept but the numbers. A mesh of n triangles takes about 40·n bytes
//! while it is read (a general OBJ library keeps every face as it was written first, several
//! times that), and every error names its line.
//!
//! Read: `v x y z [w]` (a fourth number divides, three more are a colour and are ignored),
//! `vt u v`, `vn x y z`, `f` with `v`, `v/vt`, `v//vn` or `v/vt/vn` corners (negative
//! indices count back from the last), `mtllib` and `usemtl`. Numbers are read as `f32`, as
//! OBJ files are written. Everything else (`o`, `g`, `s`, `l`, `p`, comments) is skipped.

use std::collections::HashMap;
use std::io::BufRead;

/// A mesh read from an OBJ file, before materials are attached.
#[derive(Debug, Default)]
pub struct ObjMesh {
    /// Positions, one per distinct corner.
    pub positions: Vec<[f64; 3]>,
    /// Normals, one per position, or empty when some corner has none.
    pub normals: Vec<[f64; 3]>,
    /// UVs, one per position, or empty when some corner has none.
    pub uvs: Vec<[f64; 2]>,
    /// Triangles as indices into the positions.
    pub triangles: Vec<[u32; 3]>,
    /// Per triangle, the index of its `usemtl` material among the MTL files' materials, or
    /// `u16::MAX` when it has none (or names none that was read).
    pub materials: Vec<u16>,
}

/// What went wrong, and on which line (1-based; 0 for a read error).
#[derive(Debug, PartialEq, Eq)]
pub struct ObjError {
    /// The line.
    pub line: usize,
    /// What was wrong.
    pub message: String,
}

const NONE: u32 = u32::MAX;

/// How much a text holds, from a first pass: the arrays are allocated once, at their size.
#[derive(Clone, Copy, Debug, Default)]
pub struct Counts {
    /// `v` lines.
    pub positions: u64,
    /// Triangles the faces make.
    pub triangles: u64,
}

/// Reads an OBJ text. `load_mtl` is called with the name of every `mtllib` line and returns
/// the names of the materials it holds, in order (`None` when it cannot be read); `usemtl`
/// then picks among all of them by name.
pub fn read(
    reader: impl BufRead,
    counts: Counts,
    load_mtl: &mut dyn FnMut(&str) -> Option<Vec<String>>,
) -> Result<ObjMesh, ObjError> {
    // Capacities are hints: a wrong count (the text changed between passes) costs only
    // reallocation.
    let hint = |n: u64| n.min(1 << 32) as usize;
    let mut raw_positions: Vec<[f32; 3]> = Vec::with_capacity(hint(counts.positions));
    let mut raw_uvs: Vec<[f32; 2]> = Vec::new();
    let mut raw_normals: Vec<[f32; 3]> = Vec::new();
    // Corners with a position only map through `by_position`; the others through `by_corner`.
    let mut by_position: Vec<u32> = Vec::with_capacity(hint(counts.positions));
    let mut by_corner: HashMap<[u32; 3], u32> = HashMap::new();
    let mut mesh = ObjMesh {
        positions: Vec::with_capacity(hint(counts.positions)),
        triangles: Vec::with_capacity(hint(counts.triangles)),
        materials: Vec::with_capacity(hint(counts.triangles)),
        ..ObjMesh::default()
    };
    let (mut all_uv, mut all_normal) = (true, true);
    let mut material_index: HashMap<String, u16> = HashMap::new();
    let mut material_count = 0usize;
    let mut current = u16::MAX;
    let mut corners: Vec<u32> = Vec::new();
    for (n, line) in reader.split(b'\n').enumerate() {
        let number = n + 1;
        let fail = |message: String| ObjError {
            line: number,
            message,
        };
        let line = line.map_err(|e| ObjError {
            line: 0,
            message: format!("cannot read the file: {e}"),
        })?;
        let line = String::from_utf8_lossy(&line);
        let line = line.trim();
        let mut words = line.split_whitespace();
        let floats = |words: &mut std::str::SplitWhitespace<'_>, what: &str, k: usize| {
            let mut v = [0f32; 3];
            for slot in v.iter_mut().take(k) {
                let w = words
                    .next()
                    .ok_or_else(|| fail(format!("{what} needs {k} numbers")))?;
                *slot = w
                    .parse::<f32>()
                    .map_err(|_| fail(format!("`{w}` is not a number")))?;
                if !slot.is_finite() {
                    return Err(fail(format!("`{w}` is not a finite number")));
                }
            }
            Ok(v)
        };
        match words.next() {
            Some("v") => {
                let mut p = floats(&mut words, "a vertex", 3)?;
                // One more number is w; three more are a colour, which is ignored.
                if let (Some(w), None) = (words.next(), words.next()) {
                    let w: f32 = w
                        .parse()
                        .map_err(|_| fail(format!("`{w}` is not a number")))?;
                    if w == 0.0 || !w.is_finite() {
                        return Err(fail("a vertex's w must be a finite non-zero number".into()));
                    }
                    p = p.map(|c| c / w);
                }
                raw_positions.push(p);
                by_position.push(NONE);
            }
            Some("vt") => {
                let t = floats(&mut words, "a texture coordinate", 2)?;
                raw_uvs.push([t[0], t[1]]);
            }
            Some("vn") => raw_normals.push(floats(&mut words, "a normal", 3)?),
            Some("f") => {
                corners.clear();
                for w in words {
                    let mut idx = [NONE; 3];
                    let counts = [raw_positions.len(), raw_uvs.len(), raw_normals.len()];
                    for (k, part) in w.split('/').enumerate() {
                        if k > 2 {
                            return Err(fail(format!("`{w}` has more than three indices")));
                        }
                        if part.is_empty() {
                            continue;
                        }
                        let i: i64 = part
                            .parse()
                            .map_err(|_| fail(format!("`{w}` is not a face corner")))?;
                        let count = counts[k] as i64;
                        let at = if i < 0 { count + i } else { i - 1 };
                        if !(0..count).contains(&at) {
                            let what = ["vertex", "texture coordinate", "normal"][k];
                            return Err(fail(format!(
                                "{what} index {i} is out of bounds ({count} read so far)"
                            )));
                        }
                        idx[k] = at as u32;
                    }
                    if idx[0] == NONE {
                        return Err(fail(format!("`{w}` has no vertex index")));
                    }
                    all_uv &= idx[1] != NONE;
                    all_normal &= idx[2] != NONE;
                    let slot = if idx[1] == NONE && idx[2] == NONE {
                        &mut by_position[idx[0] as usize]
                    } else {
                        by_corner.entry(idx).or_insert(NONE)
                    };
                    if *slot == NONE {
                        let next = mesh.positions.len();
                        if next >= NONE as usize {
                            return Err(fail("more vertices than 32-bit indices hold".into()));
                        }
                        *slot = next as u32;
                        let p = raw_positions[idx[0] as usize];
                        mesh.positions.push(p.map(f64::from));
                        if all_uv {
                            let t = raw_uvs[idx[1] as usize];
                            mesh.uvs.push([t[0] as f64, t[1] as f64]);
                        }
                        if all_normal {
                            let v = raw_normals[idx[2] as usize];
                            mesh.normals.push(v.map(f64::from));
                        }
                    }
                    corners.push(*slot);
                }
                // A fan around the first corner; points and lines make no triangles.
                for k in 2..corners.len() {
                    mesh.triangles
                        .push([corners[0], corners[k - 1], corners[k]]);
                    mesh.materials.push(current);
                }
            }
            Some("mtllib") => {
                let name = line
                    .split_once(char::is_whitespace)
                    .map_or("", |x| x.1.trim());
                if let Some(found) = load_mtl(name) {
                    for m in found {
                        material_index
                            .entry(m)
                            .or_insert(material_count.min(u16::MAX as usize - 1) as u16);
                        material_count += 1;
                    }
                }
            }
            Some("usemtl") => {
                let name = line
                    .split_once(char::is_whitespace)
                    .map_or("", |x| x.1.trim());
                current = material_index.get(name).copied().unwrap_or(u16::MAX);
            }
            _ => {}
        }
    }
    // An attribute some corner lacks is dropped for all, so the arrays stay parallel.
    if !all_uv {
        mesh.uvs = Vec::new();
    }
    if !all_normal {
        mesh.normals = Vec::new();
    }
    Ok(mesh)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(text: &str) -> Result<ObjMesh, ObjError> {
        read(text.as_bytes(), Counts::default(), &mut |_| None)
    }

    /// Corners are shared by position, split by their UV and normal, and polygons are fans.
    #[test]
    fn corners_polygons_and_negative_indices() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\nf -4 -2 -1\n").unwrap();
        assert_eq!(m.triangles, vec![[0, 1, 2], [0, 2, 3], [0, 2, 3]]);
        assert_eq!(m.positions.len(), 4);
        assert!(m.normals.is_empty() && m.uvs.is_empty());
        let m = parse(
            "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvn 0 0 1\nvn 0 0 -1\n\
             f 1/1/1 2/2/1 3/1/1\nf 1/1/2 3/1/2 2/2/2\n",
        )
        .unwrap();
        assert_eq!(m.positions.len(), 6, "a new normal makes a new vertex");
        assert_eq!(m.normals.len(), 6);
        assert_eq!(m.uvs[1], [1.0, 0.0]);
        let m = parse("v 2 4 6 2\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        assert_eq!(m.positions[0], [1.0, 2.0, 3.0], "w divides");
    }

    /// Errors name their line.
    #[test]
    fn errors_name_the_line() {
        let e = parse("v 0 0 0\nv 1 0 0\nf 1 2 3\n").unwrap_err();
        assert_eq!(e.line, 3);
        assert!(
            e.message.contains("vertex index 3 is out of bounds"),
            "{e:?}"
        );
        assert_eq!(parse("v 0 0\n").unwrap_err().line, 1);
        assert_eq!(parse("\n\nv 0 nan 0\n").unwrap_err().line, 3);
        assert!(parse("v 1 1 1 0\n").is_err());
        assert!(parse("v 0 0 0\nf 1/1/1/1\n").is_err());
    }

    /// A corner without a normal drops normals for the whole mesh.
    #[test]
    fn a_missing_attribute_is_dropped_for_all() {
        let m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nvn 0 0 1\nf 1//1 2//1 3\n").unwrap();
        assert!(m.normals.is_empty());
        assert_eq!(m.triangles.len(), 1);
    }
}
