//! Stanford PLY meshes (Greg Turk's format, "The PLY Polygon File Format", 1994, as kept at
//! paulbourke.net/dataformats/ply/): `ascii 1.0`, `binary_little_endian 1.0` and
//! `binary_big_endian 1.0`; `{"shape": "mesh", "file": "bunny.ply", "material": "clay"}`.
//!
//! The header is parsed by `ply-rs-bw`; the payload is read here, straight into the mesh, so that
//! a 10M-triangle binary file loads in a fraction of a second (ply-rs-bw builds a map per element)
//! and every error says where: `file:line:column` in ASCII, the byte offset in binary, with the
//! element, its index and the property. Vertex properties read: `x y z`, `nx ny nz`, texture
//! coordinates `u v` | `s t` | `texture_u texture_v` | `texture_s texture_t`; faces: the list
//! `vertex_indices` | `vertex_index` (any integer types), polygons fan-triangulated
//! (0, k, k+1). Other elements and properties are skipped.

use crate::error::{Result, SceneError};
use crate::mesh_io::check_mesh;
use lumos_core::math::vec3;
use lumos_core::shape::Mesh;
use ply_rs_bw::parser::Parser;
use ply_rs_bw::ply::{DefaultElement, ElementDef, Encoding, PropertyType, ScalarType};
use rayon::prelude::*;
use std::path::Path;

/// A PLY scalar type.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn new(t: &ScalarType) -> Scalar {
        match t {
            ScalarType::Char => Scalar::I8,
            ScalarType::UChar => Scalar::U8,
            ScalarType::Short => Scalar::I16,
            ScalarType::UShort => Scalar::U16,
            ScalarType::Int => Scalar::I32,
            ScalarType::UInt => Scalar::U32,
            ScalarType::Float => Scalar::F32,
            ScalarType::Double => Scalar::F64,
        }
    }

    fn size(self) -> usize {
        match self {
            Scalar::I8 | Scalar::U8 => 1,
            Scalar::I16 | Scalar::U16 => 2,
            Scalar::I32 | Scalar::U32 | Scalar::F32 => 4,
            Scalar::F64 => 8,
        }
    }

    fn is_integer(self) -> bool {
        !matches!(self, Scalar::F32 | Scalar::F64)
    }

    /// The value in `b` (exactly `size()` bytes). f64 holds every PLY scalar exactly.
    #[inline(always)]
    fn decode(self, b: &[u8], big: bool) -> f64 {
        macro_rules! num {
            ($t:ty, $n:literal) => {{
                let a: [u8; $n] = b.try_into().expect("the caller passes size() bytes");
                (if big {
                    <$t>::from_be_bytes(a)
                } else {
                    <$t>::from_le_bytes(a)
                }) as f64
            }};
        }
        match self {
            Scalar::I8 => b[0] as i8 as f64,
            Scalar::U8 => b[0] as f64,
            Scalar::I16 => num!(i16, 2),
            Scalar::U16 => num!(u16, 2),
            Scalar::I32 => num!(i32, 4),
            Scalar::U32 => num!(u32, 4),
            Scalar::F32 => num!(f32, 4),
            Scalar::F64 => num!(f64, 8),
        }
    }
}

/// What a property is used for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Role {
    Skip,
    Position(usize),
    Normal(usize),
    Uv(usize),
    Indices,
}

/// A property as read: scalar, or list (count type, item type).
#[derive(Clone, Debug)]
struct Prop {
    name: String,
    count: Option<Scalar>,
    item: Scalar,
    role: Role,
}

/// Why a value could not be read.
enum Fault {
    /// The record or the file ended.
    End,
    /// A token that is not a number of the expected kind (ASCII).
    NotANumber(String),
}

/// Where values come from: ASCII lines or binary bytes.
trait Source {
    /// Moves to the next record (ASCII: the next non-empty line).
    fn start_record(&mut self) -> std::result::Result<(), Fault>;
    /// The next value.
    fn next(&mut self, s: Scalar) -> std::result::Result<f64, Fault>;
    /// Where the last value (or record) was: `:line:column` or `: byte offset N`.
    fn location(&self) -> String;
    /// What ends when a record is short: "line" or "file".
    fn unit(&self) -> &'static str;
}

struct Binary<'a> {
    data: &'a [u8],
    /// Offset of `data` in the file.
    base: usize,
    pos: usize,
    last: usize,
    big: bool,
}

impl Source for Binary<'_> {
    fn start_record(&mut self) -> std::result::Result<(), Fault> {
        self.last = self.pos;
        if self.pos < self.data.len() {
            Ok(())
        } else {
            Err(Fault::End)
        }
    }

    #[inline(always)]
    fn next(&mut self, s: Scalar) -> std::result::Result<f64, Fault> {
        let n = s.size();
        self.last = self.pos;
        let b = self.data.get(self.pos..self.pos + n).ok_or(Fault::End)?;
        self.pos += n;
        Ok(s.decode(b, self.big))
    }

    fn location(&self) -> String {
        format!(": byte offset {}", self.base + self.last)
    }

    fn unit(&self) -> &'static str {
        "file"
    }
}

struct Ascii<'a> {
    lines: std::str::Lines<'a>,
    line: &'a str,
    /// 1-based number of `line` in the file.
    line_no: usize,
    pos: usize,
    column: usize,
}

impl Source for Ascii<'_> {
    fn start_record(&mut self) -> std::result::Result<(), Fault> {
        loop {
            self.line = self.lines.next().ok_or(Fault::End)?;
            self.line_no += 1;
            (self.pos, self.column) = (0, 1);
            if !self.line.trim().is_empty() {
                return Ok(());
            }
        }
    }

    fn next(&mut self, s: Scalar) -> std::result::Result<f64, Fault> {
        let rest = &self.line[self.pos..];
        let start = self.pos + (rest.len() - rest.trim_start().len());
        let token = self.line[start..]
            .split_ascii_whitespace()
            .next()
            .ok_or(Fault::End)?;
        self.column = start + 1;
        self.pos = start + token.len();
        // f32 properties parse as f32: rounding through f64 could land on a neighbouring f32.
        let value = match s {
            Scalar::F32 => token.parse::<f32>().ok().map(f64::from),
            Scalar::F64 => token.parse::<f64>().ok(),
            _ => token.parse::<i64>().ok().map(|v| v as f64),
        };
        value.ok_or_else(|| Fault::NotANumber(token.to_string()))
    }

    fn location(&self) -> String {
        format!(":{}:{}", self.line_no, self.column)
    }

    fn unit(&self) -> &'static str {
        "line"
    }
}

fn roles(el: &ElementDef) -> std::result::Result<Vec<Prop>, String> {
    let is_vertex = el.name == "vertex";
    let is_face = el.name == "face";
    el.properties
        .iter()
        .map(|(name, p)| {
            let (count, item) = match &p.data_type {
                PropertyType::Scalar(s) => (None, Scalar::new(s)),
                PropertyType::List(c, s) => (Some(Scalar::new(c)), Scalar::new(s)),
            };
            let role = match name.as_str() {
                _ if !(is_vertex || is_face) => Role::Skip,
                "x" | "y" | "z" if is_vertex => Role::Position((name.as_bytes()[0] - b'x') as usize),
                "nx" | "ny" | "nz" if is_vertex => Role::Normal((name.as_bytes()[1] - b'x') as usize),
                "u" | "s" | "texture_u" | "texture_s" if is_vertex => Role::Uv(0),
                "v" | "t" | "texture_v" | "texture_t" if is_vertex => Role::Uv(1),
                "vertex_indices" | "vertex_index" if is_face => Role::Indices,
                _ => Role::Skip,
            };
            match (role, count) {
                (Role::Position(_) | Role::Normal(_) | Role::Uv(_), Some(_)) => Err(format!("element `{}`: property `{name}` is a list; expected a number", el.name)),
                (Role::Indices, None) => Err(format!("element `face`: property `{name}` is a number; expected a list of vertex indices")),
                (Role::Indices, _) if !item.is_integer() => Err(format!("element `face`: property `{name}` lists floats; expected integers")),
                _ => Ok(Prop { name: name.clone(), count, item, role }),
            }
        })
        .collect()
}

/// The mesh being read.
#[derive(Default)]
struct Reader {
    mesh: Mesh,
    has_normals: bool,
    has_uvs: bool,
    vertex_count: usize,
    polygon: Vec<u32>,
}

impl Reader {
    /// Reads the records `first..` of element `el` from `src`, one value at a time.
    fn element<S: Source>(
        &mut self,
        src: &mut S,
        el: &ElementDef,
        props: &[Prop],
        file: &str,
        first: usize,
    ) -> std::result::Result<(), String> {
        let at = |src: &S, i: usize, p: Option<&Prop>, what: String| {
            let prop = p.map_or(String::new(), |p| format!(", property `{}`", p.name));
            format!(
                "{file}{}: element `{}` {i}{prop}: {what}",
                src.location(),
                el.name
            )
        };
        let fault = |src: &S, i: usize, p: &Prop, f: Fault| match f {
            Fault::End => at(
                src,
                i,
                Some(p),
                match src.unit() {
                    "file" => format!(
                        "the file ends (truncated: the header declares {} `{}` elements)",
                        el.count, el.name
                    ),
                    _ => format!("the line ends (expected {} properties)", props.len()),
                },
            ),
            Fault::NotANumber(t) => at(
                src,
                i,
                Some(p),
                format!(
                    "expected {}, found `{t}`",
                    if p.item.is_integer() || p.count.is_some() {
                        "an integer"
                    } else {
                        "a number"
                    }
                ),
            ),
        };
        let vertex = el.name == "vertex";
        for i in first..el.count {
            src.start_record().map_err(|_| {
                at(
                    src,
                    i,
                    None,
                    format!(
                        "the file ends (truncated: the header declares {} `{}` elements)",
                        el.count, el.name
                    ),
                )
            })?;
            let (mut p3, mut n3, mut uv) = ([0f32; 3], [0f32; 3], [0f32; 2]);
            for p in props {
                let Some(count_type) = p.count else {
                    let v = src.next(p.item).map_err(|f| fault(src, i, p, f))?;
                    match p.role {
                        Role::Position(k) => {
                            p3[k] = finite(v).ok_or_else(|| {
                                at(src, i, Some(p), format!("`{v}` is not a finite coordinate"))
                            })?
                        }
                        Role::Normal(k) => n3[k] = v as f32,
                        Role::Uv(k) => uv[k] = v as f32,
                        _ => {}
                    }
                    continue;
                };
                let n = src.next(count_type).map_err(|f| fault(src, i, p, f))?;
                // A float count type can hold NaN or a fraction: a length is a whole number >= 0.
                if !(n >= 0.0 && n.fract() == 0.0) {
                    return Err(at(src, i, Some(p), format!("expected a list length (a whole number >= 0), found {n}")));
                }
                if p.role != Role::Indices {
                    for _ in 0..n as usize {
                        src.next(p.item).map_err(|f| fault(src, i, p, f))?;
                    }
                    continue;
                }
                if n < 3.0 {
                    return Err(at(
                        src,
                        i,
                        Some(p),
                        format!("a face needs at least 3 vertices, found {n}"),
                    ));
                }
                self.polygon.clear();
                for _ in 0..n as usize {
                    let k = src.next(p.item).map_err(|f| fault(src, i, p, f))?;
                    if !(k >= 0.0 && (k as usize) < self.vertex_count) {
                        return Err(at(src, i, Some(p), format!("vertex index {k} is out of range (the header declares {} vertices)", self.vertex_count)));
                    }
                    self.polygon.push(k as u32);
                }
                let first = self.polygon[0];
                self.mesh
                    .indices
                    .extend(self.polygon.windows(2).skip(1).map(|w| [first, w[0], w[1]]));
            }
            if vertex {
                self.mesh.positions.push(vec3(p3[0], p3[1], p3[2]));
                if self.has_normals {
                    self.mesh.normals.push(vec3(n3[0], n3[1], n3[2]));
                }
                if self.has_uvs {
                    self.mesh.uvs.push(uv);
                }
            }
        }
        Ok(())
    }
}

impl Reader {
    /// Binary fast paths, decoding in parallel: records of scalars only (fixed size: vertices),
    /// and faces whose one property is the index list, while every face is a triangle (then the
    /// records have a fixed size too: by induction, record k starts at k·stride). Returns how many
    /// records were read, stopping before the first that is truncated or has a bad value.
    fn binary_fast(&mut self, src: &mut Binary, el: &ElementDef, props: &[Prop]) -> usize {
        let big = src.big;
        let rest = &src.data[src.pos..];
        let count = el.count;
        let (done, stride) = if props.iter().all(|p| p.count.is_none()) {
            let stride: usize = props.iter().map(|p| p.item.size()).sum();
            let n = rest
                .len()
                .checked_div(stride)
                .map_or(0, |room| count.min(room));
            if el.name == "vertex" && n > 0 {
                let records = &rest[..n * stride];
                let mut offset = 0;
                let mut at = [None; 8];
                for p in props {
                    let slot = match p.role {
                        Role::Position(k) => Some(k),
                        Role::Normal(k) => Some(3 + k),
                        Role::Uv(k) => Some(6 + k),
                        _ => None,
                    };
                    if let Some(slot) = slot {
                        at[slot] = Some((offset, p.item));
                    }
                    offset += p.item.size();
                }
                let value = |r: &[u8], slot: usize| match at[slot] {
                    // The common layout without going through f64.
                    Some((o, Scalar::F32)) => {
                        let b = [r[o], r[o + 1], r[o + 2], r[o + 3]];
                        if big {
                            f32::from_be_bytes(b)
                        } else {
                            f32::from_le_bytes(b)
                        }
                    }
                    Some((o, t)) => t.decode(&r[o..o + t.size()], big) as f32,
                    None => 0.0,
                };
                let chunks = || records.par_chunks_exact(stride);
                let mut positions = Vec::new();
                chunks()
                    .map(|r| vec3(value(r, 0), value(r, 1), value(r, 2)))
                    .collect_into_vec(&mut positions);
                // Stop before the first non-finite position: the slow path names it.
                let n = positions
                    .par_iter()
                    .position_first(|p| !p.is_finite())
                    .unwrap_or(n);
                positions.truncate(n);
                self.mesh.positions.append(&mut positions);
                if self.has_normals {
                    self.mesh.normals.par_extend(
                        chunks()
                            .take(n)
                            .map(|r| vec3(value(r, 3), value(r, 4), value(r, 5))),
                    );
                }
                if self.has_uvs {
                    self.mesh
                        .uvs
                        .par_extend(chunks().take(n).map(|r| [value(r, 6), value(r, 7)]));
                }
                (n, stride)
            } else {
                (n, stride)
            }
        } else if let [p @ Prop {
            count: Some(ct),
            role: Role::Indices,
            ..
        }] = props
        {
            let (cs, is) = (ct.size(), p.item.size());
            let stride = cs + 3 * is;
            let records = &rest[..count.min(rest.len() / stride) * stride];
            let nv = self.vertex_count;
            // A triangle, or a marker (u32::MAX, which no vertex index reaches) where the record
            // is not a triangle of valid indices.
            const BAD: [u32; 3] = [u32::MAX; 3];
            let index = |b: &[u8]| -> u32 {
                let k = match (p.item, big) {
                    // The common layouts without going through f64.
                    (Scalar::I32 | Scalar::U32, false) => {
                        u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as i64
                            - if p.item == Scalar::I32 && b[3] & 0x80 != 0 {
                                1 << 32
                            } else {
                                0
                            }
                    }
                    (Scalar::I32 | Scalar::U32, true) => {
                        u32::from_be_bytes([b[0], b[1], b[2], b[3]]) as i64
                            - if p.item == Scalar::I32 && b[0] & 0x80 != 0 {
                                1 << 32
                            } else {
                                0
                            }
                    }
                    _ => p.item.decode(b, big) as i64,
                };
                if k >= 0 && (k as usize) < nv {
                    k as u32
                } else {
                    u32::MAX
                }
            };
            let triangle = |r: &[u8]| -> [u32; 3] {
                let three = if cs == 1 {
                    r[0] == 3
                } else {
                    ct.decode(&r[..cs], big) == 3.0
                };
                if !three {
                    return BAD;
                }
                let t = [
                    index(&r[cs..cs + is]),
                    index(&r[cs + is..cs + 2 * is]),
                    index(&r[cs + 2 * is..cs + 3 * is]),
                ];
                if t.contains(&u32::MAX) {
                    BAD
                } else {
                    t
                }
            };
            let start = self.mesh.indices.len();
            self.mesh
                .indices
                .par_extend(records.par_chunks_exact(stride).map(triangle));
            let n = self.mesh.indices[start..]
                .par_iter()
                .position_first(|t| *t == BAD)
                .unwrap_or(self.mesh.indices.len() - start);
            self.mesh.indices.truncate(start + n);
            (n, stride)
        } else {
            (0, 0)
        };
        src.pos += done * stride;
        src.last = src.pos;
        done
    }
}

fn finite(v: f64) -> Option<f32> {
    let x = v as f32;
    x.is_finite().then_some(x)
}

/// Turns ply-rs-bw's "Line N: message\n\tString: ...\n\tError: ..." into `file:N: message (...)`.
fn header_error(file: &str, e: &std::io::Error) -> String {
    let text = e.to_string();
    let flat = text
        .split('\n')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .collect::<Vec<_>>()
        .join("; ");
    match flat.strip_prefix("Line ").and_then(|r| r.split_once(": ")) {
        Some((n, rest)) if n.parse::<usize>().is_ok() => {
            format!("{file}:{n}: invalid PLY header: {rest}")
        }
        _ => format!("{file}: invalid PLY header: {flat}"),
    }
}

/// Loads a PLY file; `json_path` names the key in the scene for error messages.
pub fn load(file: &Path, json_path: &str) -> Result<Mesh> {
    let name = file.display().to_string();
    let fail = |m: String| SceneError::at(json_path, m);
    let data = std::fs::read(file).map_err(|e| fail(format!("cannot read `{name}`: {e}")))?;
    if !data.starts_with(b"ply") {
        return Err(fail(format!(
            "{name}:1: not a PLY file (expected the first line `ply`)"
        )));
    }

    if !data
        .windows(11)
        .any(|w| w == b"end_header\n" || w == b"end_header\r")
    {
        return Err(fail(format!("{name}: the header has no `end_header` line")));
    }

    // ply-rs-bw panics on a run of digits in a `format` or `element` line too long for a u64
    // (it parses a version or a count from the digits before it checks what follows them):
    // refused here first.
    for (i, line) in data.split(|&b| b == b'\n').take_while(|l| !l.starts_with(b"end_header")).enumerate() {
        if !(line.starts_with(b"format") || line.starts_with(b"element")) {
            continue;
        }
        for run in line.split(|b| !b.is_ascii_digit()).filter(|r| !r.is_empty()) {
            if std::str::from_utf8(run).ok().and_then(|t| t.parse::<u64>().ok()).is_none() {
                return Err(fail(format!("{name}:{}: invalid PLY header: `{}` is too large a number", i + 1, String::from_utf8_lossy(run))));
            }
        }
    }

    // The header, through ply-rs-bw.
    let mut rest: &[u8] = &data;
    let header = Parser::<DefaultElement>::new()
        .read_header(&mut rest)
        .map_err(|e| fail(header_error(&name, &e)))?;
    let header_len = data.len() - rest.len();
    let find = |n: &str| header.elements.get(n);
    let vertex = find("vertex")
        .ok_or_else(|| fail(format!("{name}: the header has no `vertex` element")))?;
    if vertex.count > u32::MAX as usize {
        return Err(fail(format!(
            "{name}: {} vertices; lumos meshes hold at most 2³² − 1",
            vertex.count
        )));
    }
    if find("face").is_none() {
        return Err(fail(format!(
            "{name}: the header has no `face` element (a point cloud is not a mesh)"
        )));
    }
    let mut plans = Vec::new();
    for (_, el) in &header.elements {
        plans.push(roles(el).map_err(|e| fail(format!("{name}: {e}")))?);
    }
    let vertex_props = &plans[header
        .elements
        .keys()
        .position(|k| k == "vertex")
        .expect("found above")];
    let has = |r: Role| vertex_props.iter().any(|p| p.role == r);
    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
        if !has(Role::Position(k)) {
            return Err(fail(format!(
                "{name}: element `vertex` has no property `{axis}`"
            )));
        }
    }
    let face_props = &plans[header
        .elements
        .keys()
        .position(|k| k == "face")
        .expect("found above")];
    if !face_props.iter().any(|p| p.role == Role::Indices) {
        return Err(fail(format!(
            "{name}: element `face` has no list `vertex_indices` (or `vertex_index`)"
        )));
    }

    // The payload, element by element, capacity bounded by what the file can hold.
    let payload = &data[header_len..];
    let mut reader = Reader {
        has_normals: (0..3).all(|k| has(Role::Normal(k))),
        has_uvs: (0..2).all(|k| has(Role::Uv(k))),
        vertex_count: vertex.count,
        ..Reader::default()
    };
    let room = |min_bytes: usize| vertex.count.min(payload.len() / min_bytes.max(1));
    let room_for = |what: &str, e: lumos_core::alloc::OutOfMemory| fail(format!("{name}: {} vertices' {what}: {e}", vertex.count));
    lumos_core::alloc::try_reserve(&mut reader.mesh.positions, room(12)).map_err(|e| room_for("positions", e))?;
    if reader.has_normals {
        lumos_core::alloc::try_reserve(&mut reader.mesh.normals, room(24)).map_err(|e| room_for("normals", e))?;
    }
    if reader.has_uvs {
        lumos_core::alloc::try_reserve(&mut reader.mesh.uvs, room(20)).map_err(|e| room_for("texture coordinates", e))?;
    }
    let elements = header.elements.values().zip(&plans);
    match header.encoding {
        Encoding::Ascii => {
            let text = std::str::from_utf8(payload).map_err(|e| {
                fail(format!(
                    "{name}: the ASCII payload is not text (byte offset {})",
                    header_len + e.valid_up_to()
                ))
            })?;
            let header_lines = data[..header_len].iter().filter(|&&b| b == b'\n').count();
            let mut src = Ascii {
                lines: text.lines(),
                line: "",
                line_no: header_lines,
                pos: 0,
                column: 1,
            };
            for (el, props) in elements {
                reader
                    .element(&mut src, el, props, &name, 0)
                    .map_err(fail)?;
            }
        }
        Encoding::BinaryLittleEndian | Encoding::BinaryBigEndian => {
            let mut src = Binary {
                data: payload,
                base: header_len,
                pos: 0,
                last: 0,
                big: header.encoding == Encoding::BinaryBigEndian,
            };
            for (el, props) in elements {
                // The fast path reads what it can; the rest, from the first record that needs a
                // message (truncation, a bad value), goes value by value.
                let done = reader.binary_fast(&mut src, el, props);
                reader
                    .element(&mut src, el, props, &name, done)
                    .map_err(fail)?;
            }
        }
    }
    let mesh = reader.mesh;
    if mesh.indices.is_empty() {
        return Err(fail(format!("`{name}` contains no triangles")));
    }
    // Coordinates and indices were checked as they were read (both paths); no second pass.
    debug_assert!(check_mesh(&mesh, file, &|t| format!("triangle {t}")).is_ok());
    Ok(mesh)
}
