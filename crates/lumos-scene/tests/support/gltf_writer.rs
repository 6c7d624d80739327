//! A small glTF 2.0 writer for tests: accessors over one binary buffer, written either as
//! `.gltf` + `.bin` or as one `.glb`.

#![allow(dead_code)]

use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// A glTF document under construction.
pub struct GltfWriter {
    /// The JSON root (without `buffers`, which `write_*` adds).
    pub root: Value,
    /// The binary buffer.
    pub bin: Vec<u8>,
}

impl Default for GltfWriter {
    fn default() -> Self {
        Self::new()
    }
}

impl GltfWriter {
    /// An empty asset with one scene.
    pub fn new() -> GltfWriter {
        GltfWriter { root: json!({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": []}], "nodes": [], "meshes": [], "accessors": [], "bufferViews": []}), bin: Vec::new() }
    }

    fn push(&mut self, key: &str, value: Value) -> usize {
        let array = self.root.as_object_mut().unwrap().entry(key).or_insert_with(|| json!([])).as_array_mut().unwrap();
        array.push(value);
        array.len() - 1
    }

    fn view(&mut self, bytes: &[u8]) -> usize {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len();
        self.bin.extend_from_slice(bytes);
        self.push("bufferViews", json!({"buffer": 0, "byteOffset": offset, "byteLength": bytes.len()}))
    }

    /// An accessor of f32 elements (`kind` = "VEC3", "VEC2", ...), with min/max for positions.
    pub fn floats(&mut self, data: &[f32], kind: &str) -> usize {
        let width = match kind {
            "SCALAR" => 1,
            "VEC2" => 2,
            "VEC3" => 3,
            _ => 4,
        };
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        let mut accessor = json!({"bufferView": view, "componentType": 5126, "count": data.len() / width, "type": kind});
        if kind == "VEC3" {
            let min: Vec<f32> = (0..3).map(|a| data.iter().skip(a).step_by(3).copied().fold(f32::INFINITY, f32::min)).collect();
            let max: Vec<f32> = (0..3).map(|a| data.iter().skip(a).step_by(3).copied().fold(f32::NEG_INFINITY, f32::max)).collect();
            accessor["min"] = json!(min);
            accessor["max"] = json!(max);
        }
        self.push("accessors", accessor)
    }

    /// An accessor of u32 indices.
    pub fn indices(&mut self, data: &[u32]) -> usize {
        let bytes: Vec<u8> = data.iter().flat_map(|x| x.to_le_bytes()).collect();
        let view = self.view(&bytes);
        self.push("accessors", json!({"bufferView": view, "componentType": 5125, "count": data.len(), "type": "SCALAR"}))
    }

    /// A mesh of one triangle primitive; returns the mesh index.
    pub fn mesh(&mut self, positions: &[f32], normals: Option<&[f32]>, uvs: Option<&[f32]>, indices: &[u32], material: Option<usize>) -> usize {
        let mut attributes = json!({"POSITION": self.floats(positions, "VEC3")});
        if let Some(n) = normals {
            attributes["NORMAL"] = json!(self.floats(n, "VEC3"));
        }
        if let Some(t) = uvs {
            attributes["TEXCOORD_0"] = json!(self.floats(t, "VEC2"));
        }
        let mut primitive = json!({"attributes": attributes, "indices": self.indices(indices)});
        if let Some(m) = material {
            primitive["material"] = json!(m);
        }
        self.push("meshes", json!({"primitives": [primitive]}))
    }

    /// A node; `root` puts it in the scene's node list.
    pub fn node(&mut self, node: Value, root: bool) -> usize {
        let i = self.push("nodes", node);
        if root {
            self.root["scenes"][0]["nodes"].as_array_mut().unwrap().push(json!(i));
        }
        i
    }

    /// Appends `value` to the top-level array `key` (materials, cameras, textures, ...).
    pub fn add(&mut self, key: &str, value: Value) -> usize {
        self.push(key, value)
    }

    /// Adds a `KHR_lights_punctual` light; returns its index.
    pub fn light(&mut self, light: Value) -> usize {
        let ext = self.root.as_object_mut().unwrap().entry("extensions").or_insert_with(|| json!({}));
        let lights = ext.as_object_mut().unwrap().entry("KHR_lights_punctual").or_insert_with(|| json!({"lights": []}));
        let array = lights["lights"].as_array_mut().unwrap();
        array.push(light);
        let used = self.root.as_object_mut().unwrap().entry("extensionsUsed").or_insert_with(|| json!([]));
        if !used.as_array().unwrap().iter().any(|v| v == "KHR_lights_punctual") {
            used.as_array_mut().unwrap().push(json!("KHR_lights_punctual"));
        }
        self.root["extensions"]["KHR_lights_punctual"]["lights"].as_array().unwrap().len() - 1
    }

    /// Writes `dir/name.gltf` and `dir/name.bin`.
    pub fn write_gltf(&self, dir: &Path, name: &str) -> PathBuf {
        let mut root = self.root.clone();
        root["buffers"] = json!([{"uri": format!("{name}.bin"), "byteLength": self.bin.len()}]);
        std::fs::write(dir.join(format!("{name}.bin")), &self.bin).unwrap();
        let path = dir.join(format!("{name}.gltf"));
        std::fs::write(&path, serde_json::to_string_pretty(&root).unwrap()).unwrap();
        path
    }

    /// Writes `dir/name.glb` (JSON chunk padded with spaces, binary chunk with zeros).
    pub fn write_glb(&self, dir: &Path, name: &str) -> PathBuf {
        let mut root = self.root.clone();
        root["buffers"] = json!([{"byteLength": self.bin.len()}]);
        let mut json_chunk = serde_json::to_vec(&root).unwrap();
        while !json_chunk.len().is_multiple_of(4) {
            json_chunk.push(b' ');
        }
        let mut bin = self.bin.clone();
        while !bin.len().is_multiple_of(4) {
            bin.push(0);
        }
        let total = 12 + 8 + json_chunk.len() + 8 + bin.len();
        let mut out = Vec::with_capacity(total);
        out.extend_from_slice(b"glTF");
        out.extend_from_slice(&2u32.to_le_bytes());
        out.extend_from_slice(&(total as u32).to_le_bytes());
        out.extend_from_slice(&(json_chunk.len() as u32).to_le_bytes());
        out.extend_from_slice(b"JSON");
        out.extend_from_slice(&json_chunk);
        out.extend_from_slice(&(bin.len() as u32).to_le_bytes());
        out.extend_from_slice(b"BIN\0");
        out.extend_from_slice(&bin);
        let path = dir.join(format!("{name}.glb"));
        std::fs::write(&path, out).unwrap();
        path
    }
}
