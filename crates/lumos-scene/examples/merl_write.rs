//! Writes MERL BRDF files (the format of the MERL/MIT BRDF database, docs/measured-brdf.md):
//!
//! ```text
//! cargo run --release -p lumos-scene --example merl_write -- DIR
//! cargo run --release -p lumos-scene --example merl_write -- FILE.binary '{"type": "pbr", "roughness": 0.3}'
//! ```
//! With a directory: every `tabulate`d material of the built-in `measured` scene as
//! `DIR/<material>.binary` (34 MB each), and `DIR/measured.json`, the scene reading them
//! (`lumos render DIR/measured.json` renders what `lumos render measured` does, bit for bit).
//! With a file and a material: that material's BRDF tabulated into the file.

use lumos_scene::merl;
use std::path::PathBuf;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let fail = |m: String| -> ! {
        eprintln!("merl_write: {m}");
        std::process::exit(2)
    };
    match args.as_slice() {
        [dir] => {
            let dir = PathBuf::from(dir);
            std::fs::create_dir_all(&dir).unwrap_or_else(|e| fail(format!("{}: {e}", dir.display())));
            let scene: serde_json::Value = serde_json::from_str(lumos_scene::builtin::get("measured").expect("the built-in measured scene")).expect("built-in scenes are JSON");
            let with_files = merl::write_tabulated(&scene, &dir).unwrap_or_else(|e| fail(e.to_string()));
            let text = serde_json::to_string_pretty(&with_files).expect("a JSON value") + "\n";
            std::fs::write(dir.join("measured.json"), text).unwrap_or_else(|e| fail(format!("{}: {e}", dir.display())));
            eprintln!("{}: measured.json and its MERL files", dir.display());
        }
        [file, material] => {
            let file = PathBuf::from(file);
            let dir = match file.parent() {
                Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
                _ => PathBuf::from("."),
            };
            let name = file.file_stem().map_or("table".into(), |s| s.to_string_lossy().into_owned());
            let inner: serde_json::Value = serde_json::from_str(material).unwrap_or_else(|e| fail(format!("the material is not JSON: {e}")));
            let scene = serde_json::json!({"materials": {name.clone(): {"type": "measured", "tabulate": inner}}});
            merl::write_tabulated(&scene, &dir).unwrap_or_else(|e| fail(e.to_string()));
            let written = dir.join(format!("{}.binary", name.replace(' ', "-")));
            if written != file {
                std::fs::rename(&written, &file).unwrap_or_else(|e| fail(format!("{}: {e}", file.display())));
            }
            eprintln!("{}: written", file.display());
        }
        _ => fail("usage: merl_write DIR | merl_write FILE.binary MATERIAL_JSON".into()),
    }
}
